// Reads the mechanism (config/stage_geometry.yaml) and the material, design point, design checks and
// optimiser settings (config/model.yaml) through the stack's one parameter loader (xystage_params): from the
// master in the model node, from the files (YamlParams, no ROS master) in the CLI tools, benchmarks and
// tests, so every source is checked the same way and every refusal names the full key and its file. This
// file only maps keys to fields; the rules live in the structs' validate() (ModelConfig::validate, the
// Mechanism constructor) and come back through ParamTree::explain naming the keys. ROS-free.
#pragma once

#include <string>

#include "xystage_model/design.h"
#include "xystage_model/mechanism.h"
#include "xystage_params/param_tree.h"
#include "xystage_params/yaml_params.h"

namespace xystage_model {

/// Everything in config/model.yaml.
struct ModelConfig {
  ModelParameters parameters;  ///< material, design point (l, b, t), shear terms, no payload
  DesignConfig design;
  OptimizerConfig optimizer;

  /// Every rule of the file, naming fields ("parameters.material.density", "optimizer.start_points[2].hinge_width").
  void validate() const;
};

/// The namespace `path` of `tree` ("stage_geometry" in the node's): bodies, hinges, inputs, end_effector.
/// Throws xystage_params::ParamError naming the full key (".../stage_geometry/hinges[0]/to") and its file.
Mechanism loadMechanism(const xystage_params::ParamTree& tree, const std::string& path);

/// The namespace `path` of `tree` holding material, design, shear_terms, design_checks and optimization
/// ("" = the root). Throws xystage_params::ParamError naming the full key and its file.
ModelConfig loadModelConfig(const xystage_params::ParamTree& tree, const std::string& path);

/// The two files as launch/model.launch loads them into the node's namespace (model.yaml at its root,
/// stage_geometry.yaml's stage_geometry with its own config_file), read without a master.
xystage_params::YamlParams modelFiles(const std::string& geometry_file, const std::string& model_file);

}  // namespace xystage_model
