// Tracking and step metrics of Table VI, Fig. 21 and Fig. 27, computed from recorded samples (never from
// the control law's own idea of what it did).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace xystage_control {

/// Running maximum and RMS of an error signal.
struct ErrorAccumulator {
  std::uint64_t count = 0;
  double max_abs = 0.0;
  double sum_squares = 0.0;
  void add(double error) {
    ++count;
    max_abs = std::max(max_abs, std::abs(error));
    sum_squares += error * error;
  }
  double rms() const { return count > 0 ? std::sqrt(sum_squares / count) : 0.0; }
};

/// |distance of (x, y) from the centre| - radius, Fig. 27's contour error.
inline double contourError(double x, double y, double cx, double cy, double radius) {
  return std::hypot(x - cx, y - cy) - radius;
}

/// Fig. 21's figures of a step from `initial` to `target`, from the measured positions sampled every
/// `sample_period` s starting at the step instant. A non-finite field means "not reached in the record".
struct StepFigures {
  double rise_time = 0.0;           ///< s, 10 % -> 90 % of the step height
  double overshoot = 0.0;           ///< fraction of the step height beyond the target (>= 0)
  double settling_time = 0.0;       ///< s, after which the position stays within 2 % of the height
  double steady_state_error = 0.0;  ///< m, mean (target - position) over the last 10 % of the record
  double time_constant = 0.0;       ///< s, first time at 63.2 % of the height
};

StepFigures computeStepFigures(const double* position, std::size_t count, double initial, double target,
                               double sample_period);

}  // namespace xystage_control
