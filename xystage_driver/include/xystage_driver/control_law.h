// The per-sample control law the driver's loop calls (the controller package implements it).
// Like a ros_control controller, it is attached from the non-real-time side and then called from the
// loop thread only, with the loop's time passed in.
#pragma once

#include "xystage_driver/sample.h"

namespace xystage_driver {

/// Whether a part of the loop needs loop time to pass (lockstep_idle: pause stops a lockstep loop while nothing
/// does; real-time pacing runs on regardless).
enum class TimeDemand : std::uint8_t {
  kIdle,            ///< nothing to do: holding, no move playing or waiting
  kBusy,            ///< the next sample must run (a move plays, a prepared move or new gains wait to be taken)
  kWaitForHandoff,  ///< the next sample must not run before the non-real-time side hands something over (lockstep)
};

class ControlLaw {
 public:
  virtual ~ControlLaw() = default;

  // ---- real-time safe: called on the loop thread only; must not allocate, lock, log or throw ----

  /// Called once on the loop thread before the first update() after attachment, with the last
  /// command written, so that the law can start bumplessly from where the stage is.
  virtual void starting(const Measurement& measurement, const AxisArray& last_command) noexcept = 0;

  /// Compute this sample's output. `period` (s) is the loop time since the previous sample: the nominal
  /// sample period, or (1 + measurement.skipped) times it after the loop skipped grid slots (real-time
  /// pacing, on_missed_deadline = skip). A law whose reference is a function of the index advances it by
  /// the same 1 + skipped samples.
  virtual void update(const Measurement& measurement, double period, ControlOutput& output) noexcept = 0;

  /// Called on the loop thread when the loop enters its safe state or the law is detached.
  virtual void stopping(const Measurement& measurement) noexcept = 0;

  /// Asked on the loop thread before the cycle that would run sample `next_index` (lockstep with
  /// lockstep_idle: pause): does this law need it? A law that does not say is always busy (the loop runs on).
  virtual TimeDemand demand(std::uint64_t next_index) const noexcept {
    (void)next_index;
    return TimeDemand::kBusy;
  }
};

/// Receives full-rate samples on the non-real-time drain thread, in index order, in calls of contiguous
/// indices. Between calls the index jumps by `lost_before` (samples dropped: a loss) plus the first
/// sample's `skipped_before` (slots the real-time loop skipped to stay on the wall-clock grid: intended).
class SampleObserver {
 public:
  virtual ~SampleObserver() = default;
  virtual void onSamples(const Sample* samples, std::size_t count, std::uint64_t lost_before) = 0;
};

}  // namespace xystage_driver
