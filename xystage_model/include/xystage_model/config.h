// Reads the mechanism (config/stage_geometry.yaml) and the material, design point, design checks and
// optimiser settings (config/model.yaml) from YAML trees. Used by the tests, the CLI, the benchmarks
// and (after converting its rosparam tree to YAML) the model node, so every source of configuration
// is checked the same way. ROS-free.
#pragma once

#include <stdexcept>
#include <string>

#include <yaml-cpp/yaml.h>

#include "xystage_model/design.h"
#include "xystage_model/mechanism.h"

namespace xystage_model {
/// A missing or wrong-typed configuration entry; what() names the full key.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& key, const std::string& problem)
      : std::runtime_error(key + ": " + problem), key_(key), problem_(problem) {}
  const std::string& key() const { return key_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string key_;
  std::string problem_;
};

/// Tag given to scalars that were strings at their source (a quoted YAML scalar, or a string rosparam):
/// they are never read as numbers.
extern const char* const kStringTag;

/// Everything in config/model.yaml.
struct ModelConfig {
  ModelParameters parameters;  ///< material, design point (l, b, t), shear terms, no payload
  DesignConfig design;
  OptimizerConfig optimizer;
};

/// 'geometry' is the map under stage_geometry; 'prefix' names it in errors (e.g. "/xystage/model/stage_geometry").
Mechanism loadMechanism(const YAML::Node& geometry, const std::string& prefix);

/// 'root' is the map holding material, design, shear_terms, design_checks and optimization.
ModelConfig loadModelConfig(const YAML::Node& root, const std::string& prefix);

/// Reads a file; throws ConfigError naming the file when it cannot be parsed.
YAML::Node loadYamlFile(const std::string& path);

}  // namespace xystage_model
