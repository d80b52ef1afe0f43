// The IDENTIFY goal of the Trajectory action: an excitation of identification::generateExcitation
// played sample-exact by the 20 kHz loop on one axis, open loop (u = bias + e, V) or closed loop (r = offset + e,
// m). Built and checked off-line like every other shape; TrajectoryBuilder::build dispatches here.
//
// Open loop needs no change to the control law: both axes are "moving" in FEEDFORWARD, the excited one with
// bias + e as its feedforward, the other with its constant bias, and their references are the static positions
// G(0) u (for display and the metrics; the goal's following-error check is off, see follows_reference). The other
// axis is deliberately not regulated there (the exception to the held-axis rule): its feedback would cancel the
// cross-coupling Gyx / Gxy the run measures.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "xystage_control/control/feedforward.h"
#include "xystage_control/trajectory/excitation.h"
#include "xystage_control/trajectory/trajectory.h"

namespace xystage_control {

/// The excitation an IDENTIFY request asks for (not validated): kind, amplitude, band, period, the played periods
/// (cycles, default 5) and transient periods (settling_cycles, default 1), crest factor and seed; Ts of `settings`.
identification::ExcitationSpec excitationSpec(const TrajectoryRequest& request, const TrajectorySettings& settings);

/// Validates an IDENTIFY request (every refusal names the goal's field and the limit) and builds its move from the
/// stage's position `from` (m): approach, rest (the goal's duration, else settings.min_settling_time), then the
/// excitation's periods. nullptr and *why_not otherwise.
/// Proper samples: rest, then transient + measured periods; settling_samples = rest + transient periods, so the
/// metrics window is the measured periods.
std::shared_ptr<PreparedTrajectory> buildIdentification(const TrajectoryRequest& request, const AxisArray& from,
                                                        const TrajectorySettings& settings,
                                                        const std::array<InverseModel, 2>& inverse,
                                                        std::string* why_not);

}  // namespace xystage_control
