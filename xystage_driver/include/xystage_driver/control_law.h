// The per-sample control law the driver's loop calls (the controller package implements it).
// Like a ros_control controller, it is attached from the non-real-time side and then called from the
// loop thread only, with the loop's time passed in.
#pragma once

#include "xystage_driver/sample.h"

namespace xystage_driver {

class ControlLaw {
 public:
  virtual ~ControlLaw() = default;

  // ---- real-time safe: called on the loop thread only; must not allocate, lock, log or throw ----

  /// Called once on the loop thread before the first update() after attachment, with the last
  /// command written, so that the law can start bumplessly from where the stage is.
  virtual void starting(const Measurement& measurement, const AxisArray& last_command) noexcept = 0;

  /// Compute this sample's output. `period` is the loop's nominal sample period in s.
  virtual void update(const Measurement& measurement, double period, ControlOutput& output) noexcept = 0;

  /// Called on the loop thread when the loop enters its safe state or the law is detached.
  virtual void stopping(const Measurement& measurement) noexcept = 0;
};

/// Receives full-rate samples on the non-real-time drain thread, in index order, without gaps
/// other than the ones reported through `lost_before`.
class SampleObserver {
 public:
  virtual ~SampleObserver() = default;
  virtual void onSamples(const Sample* samples, std::size_t count, std::uint64_t lost_before) = 0;
};

}  // namespace xystage_driver
