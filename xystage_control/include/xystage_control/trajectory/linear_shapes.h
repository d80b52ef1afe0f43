// STEP, STAIRCASE, SINE, TRIANGLE and CIRCLE: the shapes whose feedforward is the static inverse of each level or
// the inverse of a Fourier series (periodic shapes, Eqs. (40)/(42)). TrajectoryBuilder::build checks the fields
// every shape shares; one builder per shape (step_trajectory.cpp, staircase_trajectory.cpp, sine_trajectory.cpp,
// triangle_trajectory.cpp, circle_trajectory.cpp) samples the trajectory proper; finishLinearShape adds the
// feedforward, checks the travel and the amplifier range and puts the approach in front.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "xystage_control/control/feedforward.h"
#include "xystage_control/trajectory/trajectory.h"

namespace xystage_control {

/// A level or periodic shape's trajectory proper, as its builder leaves it for finishLinearShape.
struct LinearShape {
  /// Shape, mode, moving and dc_gain set by the caller; first_point, reference (moving axes) and, for periodic
  /// shapes, the timing (frequency, settling) filled by the shape's builder.
  std::shared_ptr<PreparedTrajectory> move;
  std::size_t proper = 0;                ///< samples of the trajectory proper
  bool periodic = false;                 ///< feedforward from `series`, else the static inverse of each level
  std::array<PeriodicSignal, 2> series;  ///< m, position as a Fourier series per moving axis (periodic shapes)
  bool approach_is_hold = false;         ///< STEP: the approach only holds where the stage is
};

/// Each builder checks its own fields and fills `shape`; false with *why_not (field, value, limit) otherwise.
bool buildStep(const TrajectoryRequest& r, const TrajectorySettings& s, LinearShape* shape, std::string* why_not);
bool buildStaircase(const TrajectoryRequest& r, const TrajectorySettings& s, LinearShape* shape, std::string* why_not);
bool buildSine(const TrajectoryRequest& r, const TrajectorySettings& s, LinearShape* shape, std::string* why_not);
bool buildTriangle(const TrajectoryRequest& r, const TrajectorySettings& s, LinearShape* shape, std::string* why_not);
bool buildCircle(const TrajectoryRequest& r, const TrajectorySettings& s, LinearShape* shape, std::string* why_not);

/// The timing every periodic shape shares: frequency within max_frequency, its highest inverted harmonic
/// (2 harmonics - 1) within max_harmonic_frequency, the settling cycles (the request's, else enough for
/// min_settling_time), the cycles (more than the settling ones) within max_duration. Sets the move's frequency,
/// settling_cycles and settling_samples, and shape->proper.
bool setUpPeriodic(double frequency, std::int64_t harmonics, const TrajectoryRequest& r, const TrajectorySettings& s,
                   LinearShape* shape, std::string* why_not);

/// The feedforward of the trajectory proper, the travel and amplifier-range checks on the whole of it, then the
/// smooth approach from `from` (a STEP's pre-hold instead) within max_duration. nullptr with *why_not otherwise.
std::shared_ptr<PreparedTrajectory> finishLinearShape(const LinearShape& shape, const TrajectoryRequest& r,
                                                      const TrajectorySettings& s,
                                                      const std::array<InverseModel, 2>& inverse, const AxisArray& from,
                                                      std::string* why_not);

}  // namespace xystage_control
