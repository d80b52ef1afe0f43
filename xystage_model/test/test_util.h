// Shared fixtures of the xystage_model tests: material, the paper's design point and small mechanisms.
#pragma once

#include <string>

#include "xystage_model/config.h"
#include "xystage_model/mechanism.h"

namespace xystage_model {
namespace test {
inline Material aluminium7075() {
  Material m;
  m.youngs_modulus = 7.17e10;
  m.poisson_ratio = 0.33;
  m.density = 2810.0;
  m.yield_strength = 5.03e8;
  return m;
}

inline HingeSection paperSection() {
  return {0.012, 0.020, 0.0008};
}

inline ModelParameters paperParameters() {
  ModelParameters p;
  p.section = paperSection();
  p.material = aluminium7075();
  return p;
}

/// A cube-ish block of the plate (depth = hinge width) centred at 'center'.
inline Box block(const Eigen::Vector3d& center, double size_x, double size_y) {
  Box b;
  b.center = center;
  b.size = Eigen::Vector3d(size_x, size_y, 0.0);
  return b;
}

inline std::string configPath(const std::string& file) {
  return std::string(XYSTAGE_CONFIG_DIR) + "/" + file;
}

/// config/stage_geometry.yaml and config/model.yaml as the node's namespace holds them (no master).
inline xystage_params::YamlParams paperFiles() {
  return modelFiles(configPath("stage_geometry.yaml"), configPath("model.yaml"));
}

inline Mechanism paperStage() {
  return loadMechanism(paperFiles().tree(""), "stage_geometry");
}

inline ModelConfig paperConfig() {
  return loadModelConfig(paperFiles().tree(""), "");
}

}  // namespace test
}  // namespace xystage_model
