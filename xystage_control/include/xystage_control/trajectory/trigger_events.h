// The trigger lines a move raises, prepared off-line with the move so that the loop only looks them up (exact in
// sample index): LINE_START in the first sample of each RASTER trace (the samples the result's line_first_index
// names), FRAME_START in the first sample of the first trace, and PIXEL_CLOCK, which rises at the start of each of
// raster_pixels equal pixels per trace (in time) and stays high for the first half of the pixel (one rising edge per
// pixel). GOAL_ACTIVE and IN_POSITION depend on the loop's state and are set live by the law
// (trajectory_control_law.h). One byte per sample of the trajectory proper (60 s at 20 kHz: 1.2 MB), only for a
// RASTER; every other move has none.
#pragma once

#include <string>

#include "xystage_control/trajectory/trajectory.h"

namespace xystage_control {

/// m: IN_POSITION tolerance when the goal's in_position_tolerance is 0 (10 x the sensor's 1 nm rms noise).
constexpr double kDefaultInPositionTolerance = 1.0e-8;
/// s: how long the error must stay within the tolerance before IN_POSITION rises, when in_position_dwell is 0 (a
/// step's overshoot crossing the target does not count as in position).
constexpr double kDefaultInPositionDwell = 1.0e-3;
/// Longest in_position_dwell accepted, s.
constexpr double kMaxInPositionDwell = 10.0;
/// Shortest pixel of the PIXEL_CLOCK in samples: one high and one low sample.
constexpr std::size_t kMinPixelSamples = 2;

/// Checks the request's trigger fields against the built `move` (raster_pixels only for a RASTER, with pixels of at
/// least kMinPixelSamples; in_position_tolerance finite and >= 0; in_position_dwell in [0, kMaxInPositionDwell]) and
/// fills move->events, move->in_position_tolerance and move->in_position_dwell_samples (at `sample_period` s). False
/// with a reason naming the field.
bool addTriggerEvents(const TrajectoryRequest& request, double sample_period, PreparedTrajectory* move,
                      std::string* why_not);

}  // namespace xystage_control
