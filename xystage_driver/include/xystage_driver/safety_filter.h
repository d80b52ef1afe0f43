// The loop's safety rules, separated from the loop so that they can be tested sample by sample:
//   input:  sensor NaN, sensor outside [position_min, position_max], stuck sensor (stuck_samples identical
//           readings while the command moved by more than stuck_command_change), fault bits the device reports,
//           the e-stop input (DeviceReading::estop -> ESTOP, live while asserted);
//   output: non-finite command (replaced by the last one), clamp to [voltage_min, voltage_max], slew limit;
//   chatter: oscillation_reversals large reversals (swing >= oscillation_swing) of the written command on one
//           axis within oscillation_window = OSCILLATION (an unstable loop); latched only, since holding the
//           output ends the chatter, so a reset is not refused for it and clears the reversal history;
//   latch:  a fault latches the safe state; reset() is refused while a fault condition persists (and says
//           which), and on success clears the latch and reports what was latched.
// ROS-free, no threads, no clocks. One instance belongs to one loop thread; the counters are atomics
// readable from any thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "xystage_driver/device.h"
#include "xystage_driver/loop_config.h"

namespace xystage_driver {

/// "SENSOR_NAN|SAFE_STATE"-style names of fault:: bits ("NONE" for 0), for logs and diagnostics.
std::string describeFaultFlags(std::uint32_t flags);

/// Counts of per-sample statuses, for diagnostics (readable from any thread).
struct SafetyCounters {
  std::uint64_t saturated[kAxisCount] = {0, 0};
  std::uint64_t slew_limited = 0;
  std::uint64_t faults = 0;          ///< times the safe state was entered
  std::uint32_t reversals_peak = 0;  ///< most large reversals seen within one oscillation_window on one axis
};

class SafetyFilter {
 public:
  /// `initial_command` (V) is the command taken as already written before the first sample.
  SafetyFilter(const SafetyConfig& config, double sample_period, const AxisArray& initial_command);

  // ---- real-time safe ----

  /// Input checks of one reading; returns the live condition bits (fault:: bits, device status included).
  std::uint32_t checkInput(const DeviceReading& reading) noexcept;
  /// Output checks of one command, in place: NaN -> last command, clamp, slew limit. The result becomes the
  /// last command. Returns the status bits (kCommandNan, kSaturatedX/Y, kSlewLimited).
  std::uint32_t limitOutput(AxisArray& command) noexcept;
  const AxisArray& lastCommand() const noexcept { return last_command_; }
  /// Oscillation check of the command written at sample `index` (after limitOutput): kOscillation when this
  /// sample's large reversal is the oscillation_reversals-th within oscillation_window on an axis, else 0.
  std::uint32_t checkOscillation(const AxisArray& command, std::uint64_t index) noexcept;

  /// Latch `faults` (fault:: bits). True when this call entered the safe state.
  bool latch(std::uint32_t faults) noexcept;
  bool safe() const noexcept { return safe_; }
  std::uint32_t latched() const noexcept { return latched_; }
  /// Flags to report with a sample: live | latched | kSafeState while safe.
  std::uint32_t flags(std::uint32_t live) const noexcept { return live | latched_ | (safe_ ? fault::kSafeState : 0u); }

  struct ResetResult {
    bool ok = false;
    std::uint32_t flags = 0;  ///< ok: the bits that were latched (0 when not safe); refused: the persisting ones
  };
  /// Leave the safe state unless a fault condition persists in `live`.
  ResetResult reset(std::uint32_t live) noexcept;

  SafetyCounters counters() const noexcept;

  // ---- not real-time safe ----

  /// "fault still present (flags 0x8): controller stall injected"-style reason for a refused reset.
  static std::string explainRefusal(std::uint32_t persisting);

 private:
  const SafetyConfig config_;
  const double max_step_;  // V per sample, infinity when slew_rate == 0
  AxisArray last_command_;
  AxisArray last_position_{};
  AxisArray stuck_reference_command_{};
  std::uint32_t stuck_count_[kAxisCount] = {0, 0};
  bool have_last_position_ = false;
  // Large-reversal tracking per axis: a peak detector with hysteresis oscillation_swing, and the sample
  // indices of the last oscillation_reversals turns (a ring; fixed size, nothing allocated).
  struct ReversalTrack {
    int direction = 0;  // +1 rising, -1 falling, 0 not yet moved by a swing
    double high = 0.0, low = 0.0;
    bool started = false;
    std::uint64_t turns[kMaxOscillationReversals] = {};
    std::uint32_t count = 0, head = 0;
  };
  bool turned(ReversalTrack& track, double u) const noexcept;
  std::uint32_t turnsInWindow(const ReversalTrack& track, std::uint64_t index) const noexcept;
  const std::uint64_t window_samples_;
  ReversalTrack reversal_[kAxisCount];
  bool safe_ = false;
  std::uint32_t latched_ = 0;
  std::atomic<std::uint64_t> saturated_[kAxisCount];
  std::atomic<std::uint64_t> slew_limited_{0};
  std::atomic<std::uint64_t> faults_entered_{0};
  std::atomic<std::uint32_t> reversals_peak_{0};
};

}  // namespace xystage_driver
