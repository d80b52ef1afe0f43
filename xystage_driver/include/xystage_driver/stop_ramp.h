// The stop ramp: on stop the output goes linearly from the last command to the rest voltage in a whole
// number of samples (the controller detached), so that a stopped stage is not left energised.
// Real-time safe apart from the constructor; loop thread only.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "xystage_driver/sample.h"

namespace xystage_driver {

class StopRamp {
 public:
  /// `ramp_time` s (0 = no ramp), `rest` V, `sample_period` s.
  StopRamp(double ramp_time, const AxisArray& rest, double sample_period)
      : enabled_(ramp_time > 0.0),
        rest_(rest),
        samples_(std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(ramp_time / sample_period)))) {}

  bool enabled() const noexcept { return enabled_; }
  bool active() const noexcept { return active_; }
  bool done() const noexcept { return done_ >= samples_; }

  void begin(const AxisArray& from) noexcept {
    from_ = from;
    done_ = 0;
    active_ = true;
  }
  void cancel() noexcept { active_ = false; }
  /// The next command of the ramp (call once per sample while active()).
  AxisArray next() noexcept {
    ++done_;
    const double s = std::min(1.0, static_cast<double>(done_) / static_cast<double>(samples_));
    AxisArray u;
    for (int a = 0; a < kAxisCount; ++a) u[a] = from_[a] + (rest_[a] - from_[a]) * s;
    return u;
  }

 private:
  bool enabled_;
  AxisArray rest_;
  std::uint64_t samples_;
  AxisArray from_{};
  std::uint64_t done_ = 0;
  bool active_ = false;
};

}  // namespace xystage_driver
