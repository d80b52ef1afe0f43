// Hysteresis compensation of a built move: the Prandtl-Ishlinskii inverse in front of the plant, in the feedforward
// path. Off-line like the rest of the builder: the loop plays the compensated array as it plays any feedforward.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "xystage_control/hysteresis/prandtl_ishlinskii.h"
#include "xystage_control/trajectory/trajectory.h"

namespace xystage_control {

/// On each axis with a model, moving and using feedforward (not IDENTIFY, which measures the plant as it is), the
/// feedforward of the trajectory proper (the linear inverse's output: the EFFECTIVE voltage the linear plant should
/// see) is passed through the model's inverse. The inverse's state starts centred at the effective voltage of
/// `from` and is run over the approach's reference (see the .cpp for why). Returns false and sets *why_not when the
/// compensated voltage leaves the range.
bool compensateHysteresis(PreparedTrajectory* move,
                          const std::array<std::optional<hysteresis::HysteresisModel>, 2>& models,
                          const AxisArray& from, const TrajectorySettings& settings, std::string* why_not);

}  // namespace xystage_control
