// How the controller's default gains are derived from the nominal plants (config/controller.yaml
// gain_design, README "Gain derivation"): a PI at a crossover frequency with a phase margin. ROS-free.
#pragma once

#include <array>

#include "xystage_control/control/pid.h"
#include "xystage_driver/linear_plant.h"

namespace xystage_control {

/// How the default gains are derived (config/controller.yaml, README "Gain derivation").
struct GainDesign {
  double crossover_frequency = 100.0;  ///< Hz, |L| = 1
  double phase_margin = 65.0;          ///< deg at the crossover; sets the PI zero
  AntiWindup anti_windup = AntiWindup::kConditionalIntegration;
  double output_min = 0.0;   ///< V
  double output_max = 10.0;  ///< V

  /// Throws xystage_params::ConfigError naming the field: crossover_frequency in (0, 1 / (2 sample_period))
  /// Hz (below the loop's Nyquist frequency; field "sample_period" named too), phase_margin in (0, 90) deg
  /// (a PI has less than 90), output_min < output_max.
  void validate(double sample_period) const;
};

/// Gains of `design` on the nominal plants.
PidParameterSet defaultGainSet(const std::array<xystage_driver::TransferFunction, 2>& nominal, double sample_period,
                               const GainDesign& design = GainDesign{});

}  // namespace xystage_control
