// The rule a gain set meets before the loop gets it, the same at start-up (controller.yaml) and for a set from
// dynamic_reconfigure: on each axis the sampled loop the gains close with the nominal plant has the margins of
// MarginRequirement, unless the lab allows gains short of them (allow_unstable_gains). ROS-free.
#pragma once

#include <string>

#include "xystage_control/control/loop_design.h"
#include "xystage_control/control/pid.h"
#include "xystage_driver/linear_plant.h"

namespace xystage_control {

/// What acceptGains decided for one axis.
struct GainAcceptance {
  PidParameters parameters;  ///< the gains made at the sample period (what the loop gets when accepted)
  LoopMargins margins;       ///< of the sampled loop on the nominal plant
  std::string shortfall;     ///< "" when the margins meet MarginRequirement{}; else what is short
  bool accepted = false;     ///< the margins are met, or they are not and `allow_unstable` was given
};

/// One axis's gains: made into parameters at `sample_period` (throws std::invalid_argument naming the field when a
/// gain is invalid), their loop on `plant` (the nominal discrete plant) checked against MarginRequirement{}. The
/// caller words the warning of an allowed shortfall, or the refusal (which parameter to set, where).
GainAcceptance acceptGains(const PidGains& gains, const xystage_driver::DiscreteStateSpace& plant, double sample_period,
                           bool allow_unstable);

}  // namespace xystage_control
