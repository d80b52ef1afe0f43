// The law every loop_bench run attaches: the feedback part of the controller package's per-sample work.
#pragma once

#include <algorithm>
#include <cmath>

#include "xystage_driver/control_law.h"

namespace xystage_driver {

/// PID per axis with a filtered derivative, tracking a 10 Hz circle of 10 um radius around 20 um: the
/// per-sample work of the controller package's law (feedback part).
class BenchPid final : public ControlLaw {
 public:
  void starting(const Measurement& m, const AxisArray& last) noexcept override {
    integral_ = last;
    previous_error_ = {0.0, 0.0};
    derivative_ = {0.0, 0.0};
    t0_ = m.time;
  }
  void update(const Measurement& m, double period, ControlOutput& out) noexcept override {
    const double t = m.time - t0_;
    const AxisArray reference{20e-6 + 10e-6 * std::cos(2 * M_PI * 10 * t), 20e-6 + 10e-6 * std::sin(2 * M_PI * 10 * t)};
    for (int a = 0; a < kAxisCount; ++a) {
      const double e = (reference[a] - m.position[a]) / 3.7e-6;  // in volts of plant input
      integral_[a] += ki_ * period * e;
      const double raw_derivative = (e - previous_error_[a]) / period;
      derivative_[a] += 0.1 * (raw_derivative - derivative_[a]);
      previous_error_[a] = e;
      out.reference[a] = reference[a];
      out.command[a] = std::clamp(kp_ * e + integral_[a] + kd_ * derivative_[a], 0.0, 10.0);
      out.mode[a] = ControllerMode::kFeedback;
    }
  }
  void stopping(const Measurement&) noexcept override {}

 private:
  double kp_ = 0.2, ki_ = 400.0, kd_ = 1e-5, t0_ = 0.0;
  AxisArray integral_{}, previous_error_{}, derivative_{};
};

}  // namespace xystage_driver
