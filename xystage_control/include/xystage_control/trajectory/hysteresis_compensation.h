// Hysteresis compensation of a built move: the Prandtl-Ishlinskii inverse in front of the plant, on the whole command
// (feedforward + feedback). The builder attaches the model's operators to the move; the law runs the inverse.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "xystage_control/hysteresis/prandtl_ishlinskii.h"
#include "xystage_control/trajectory/trajectory.h"

namespace xystage_control {

/// On each axis with a model, moving and using feedforward (FEEDFORWARD or FF+FB; not IDENTIFY, which measures the
/// plant as it is, nor FEEDBACK alone), sets move->command_compensation: the loop then passes the feedforward of
/// the whole move, approach included, through the model's inverse (with kWholeCommand the PID's output too; both
/// are then the EFFECTIVE voltage the linear plant should see). The feedforward array is left as it is.
/// Returns false and sets *why_not when the compensated feedforward (the inverse started centred at the effective
/// voltage of `from` and run over the approach's reference) leaves the range.
/// Where the loop applies the inverse: to the feedforward, the PID's output added after it (the default), or to the
/// whole command, feedforward + the PID's output (the PID then acts on the linear plant it was tuned for).
enum class HysteresisPath { kFeedforward, kWholeCommand };

bool compensateHysteresis(PreparedTrajectory* move,
                          const std::array<std::optional<hysteresis::HysteresisModel>, 2>& models,
                          const AxisArray& from, const TrajectorySettings& settings, std::string* why_not,
                          HysteresisPath path = HysteresisPath::kFeedforward);

}  // namespace xystage_control
