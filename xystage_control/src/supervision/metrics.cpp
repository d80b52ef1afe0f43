#include "xystage_control/supervision/metrics.h"

#include <algorithm>

namespace xystage_control {

StepFigures computeStepFigures(const double* position, std::size_t count, double initial, double target,
                               double sample_period) {
  constexpr double kNotReached = std::numeric_limits<double>::quiet_NaN();
  StepFigures f;
  const double height = target - initial;
  if (count == 0 || height == 0.0) return StepFigures{kNotReached, 0.0, kNotReached, 0.0, kNotReached};
  // Progress along the step as a fraction of its height, whatever its sign.
  auto fraction = [&](std::size_t k) { return (position[k] - initial) / height; };
  auto firstReaching = [&](double level) {
    for (std::size_t k = 0; k < count; ++k) {
      if (fraction(k) >= level) return static_cast<double>(k) * sample_period;
    }
    return kNotReached;
  };
  f.rise_time = firstReaching(0.9) - firstReaching(0.1);
  f.time_constant = firstReaching(1.0 - std::exp(-1.0));
  double peak = 0.0;
  for (std::size_t k = 0; k < count; ++k) peak = std::max(peak, fraction(k));
  f.overshoot = std::max(0.0, peak - 1.0);
  std::size_t last_outside = count;  // count = never outside
  for (std::size_t k = count; k-- > 0;) {
    if (std::abs(fraction(k) - 1.0) > 0.02) {
      last_outside = k;
      break;
    }
  }
  if (last_outside == count) {
    f.settling_time = 0.0;
  } else if (last_outside + 1 >= count) {
    f.settling_time = kNotReached;
  } else {
    f.settling_time = static_cast<double>(last_outside + 1) * sample_period;
  }
  const std::size_t tail = std::max<std::size_t>(1, count / 10);
  double sum = 0.0;
  for (std::size_t k = count - tail; k < count; ++k) sum += target - position[k];
  f.steady_state_error = sum / tail;
  return f;
}

}  // namespace xystage_control
