// Gains from an identified plant (xystage_tune): the controller's own rule (gain_design.h:
// crossover, phase margin), optional notches on the plant's lightly damped poles above the crossover, the achieved
// margins of the sampled loop (loop_design.h), and a controller YAML in the schema of config/controller.yaml.
// Not real-time, ROS-free.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "xystage_control/control/gain_design.h"
#include "xystage_control/control/loop_design.h"

namespace xystage_control::identification {

struct TuneOptions {
  GainDesign design;           ///< crossover_frequency, phase_margin (defaults of config/controller.yaml)
  bool notches = false;        ///< place notches on lightly damped poles above the crossover
  double max_damping = 0.3;    ///< a pole pair with zeta below this is "lightly damped"
  double notch_depth = 0.1;    ///< gain at the notch centre (-20 dB)
};

struct AxisTuning {
  PidGains gains;
  LoopMargins margins;
  std::vector<std::string> notes;  ///< notches placed or why none
};

/// Throws std::invalid_argument when the rule finds no gains (the plant alone leaves less than the phase margin).
std::array<AxisTuning, 2> tunePlant(const std::array<xystage_driver::TransferFunction, 2>& plants, double sample_period,
                                    const TuneOptions& options);

/// A controller YAML (config/controller.yaml's schema): gain_design as used, x/y with every key of the gain table
/// (kp, ki explicit: they replace the derived ones), and every other section copied from `base_yaml` (the
/// repository's config/controller.yaml). A non-empty `hysteresis_file` (absolute path) is written as
/// feedforward/hysteresis_file, so that the feedforward inverts the hysteresis model as well as the plant. Throws
/// std::invalid_argument when `base_yaml` cannot be read.
std::string controllerYaml(const std::array<AxisTuning, 2>& tuning, const TuneOptions& options,
                           const std::string& base_yaml, const std::string& plant_source,
                           const std::string& hysteresis_file = "");

}  // namespace xystage_control::identification
