// The RASTER shape of the Trajectory action: a rectangle scanned line by line (a rounded triangle on the fast axis,
// a staircase or a ramp on the slow one), built as a sampled path and finished like PATH (path_trajectory.h), with
// per-line metrics over the central part of each trace. raster_trajectory.cpp describes the geometry.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "xystage_control/control/feedforward.h"
#include "xystage_control/trajectory/trajectory.h"

namespace xystage_control {

/// Validates a RASTER request (every refusal names the field and the limit; an amplifier-range refusal names the
/// fastest line rate and the longest line the axis allows) and builds its move from the stage's position `from`.
/// A RASTER request in FEEDFORWARD_FEEDBACK over the rectangle of `size` from `origin` (m), the other raster fields
/// at their defaults: what a C++ caller (a bench, a test, a client node) fills before changing what it needs.
TrajectoryRequest rasterRequest(int fast_axis, double line_rate, std::int64_t lines, const AxisArray& origin,
                                const AxisArray& size, int slow_mode = 0);

std::shared_ptr<PreparedTrajectory> buildRaster(const TrajectorySettings& settings,
                                                const std::array<InverseModel, 2>& inverse, const TrajectoryRequest& r,
                                                const AxisArray& from, std::string* why_not);

}  // namespace xystage_control
