// One cycle of the 20 kHz loop, without threads and without clocks:
//   read(device) -> SafetyFilter input checks -> serve the LawSlot's requests -> ControlLaw::update()
//     (or, with no law attached, hold / follow the open-loop voltage command) -> SafetyFilter output checks
//     -> write(device) -> the Sample (also published as the latest sample).
// A fault latches the safe state: the law is stopped and the output holds its last safe value until a reset
// succeeds, after which an attached law is restarted (starting()) from where the stage is. The stop ramp
// (StopRamp) replaces the output while the loop is stopping.
// The e-stop input (DeviceReading::estop) latches ESTOP in the sample it is read asserted, before the law runs:
// that sample already writes the held command, or the first step of a ramp to rest (safety.estop_action).
// Trigger lines: the law's ControlOutput::triggers go to Device::setTriggerOutputs() before each write() and
// into Sample::triggers; they are all low in the safe state and during a stop ramp.
// The loop's time is index * sample_period. The index advances by one per cycle, or by 1 + skipped when the
// pacer keeps the loop on the wall-clock grid after a late cycle (cycle()'s `skipped`): the law then gets
// period = (1 + skipped) * sample_period and Measurement::skipped, the sample kSamplesSkipped. Whoever runs cycle() (SampleLoop's loop thread, or a test's
// SteppedLoop on its own thread) is "the loop thread" for the methods marked so.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "xystage_driver/device.h"
#include "xystage_driver/handoff/seqlock.h"
#include "xystage_driver/law_slot.h"
#include "xystage_driver/loop_config.h"
#include "xystage_driver/safety_filter.h"
#include "xystage_driver/stop_ramp.h"

namespace xystage_driver {

class LoopCore {
 public:
  /// The device must outlive the core. Throws std::invalid_argument for a bad configuration.
  LoopCore(Device& device, const LoopConfig& config);

  LoopCore(const LoopCore&) = delete;
  LoopCore& operator=(const LoopCore&) = delete;

  // ---- real-time safe: the loop thread only ----

  /// Run sample index() + skipped and return it (valid until the next cycle). `pacing_flags` are or-ed into
  /// the sample's flags (kDeadlineMissed when the previous cycle was late); `skipped` > 0 (grid slots that
  /// passed without a cycle) also sets kSamplesSkipped and Sample::skipped_before.
  const Sample& cycle(std::uint32_t pacing_flags = 0, std::uint64_t skipped = 0) noexcept;
  /// Serve waiting requests against the latest cycle's measurement and live conditions (when no cycle
  /// will come soon: the loop is stepped by its caller, or not running).
  void serveRequests() noexcept;
  /// Answer every waiting request with a refusal (the loop is ending).
  void refuseRequests() noexcept;
  /// Stop the law (stopping()) and start the stop ramp from the last command.
  void beginStopRamp() noexcept;
  bool stopRampEnabled() const noexcept { return ramp_.enabled(); }
  bool stopRampActive() const noexcept { return ramp_.active(); }
  bool stopRampDone() const noexcept { return ramp_.done(); }
  /// stopping() and release the attached law, if any.
  void releaseLaw() noexcept;
  /// Time every update() with `clock` (ns) and latch kControllerStalled when one takes longer than
  /// safety.controller_timeout (real-time pacing only: elsewhere it would make runs timing-dependent).
  void watchUpdates(std::int64_t (*clock)() noexcept) noexcept { update_clock_ = clock; }
  std::uint64_t index() const noexcept { return index_; }
  /// Does the loop need sample `next_index` (lockstep_idle = pause)? Busy while a request waits, the stop ramp runs
  /// or a new open-loop command waits to be followed; with a law attached (and no fault latched), what the law says.
  TimeDemand demand(std::uint64_t next_index) const noexcept;

  // ---- any thread ----

  std::uint64_t samples() const noexcept { return samples_.load(std::memory_order_acquire); }
  std::uint32_t faultFlags() const noexcept { return fault_flags_.load(std::memory_order_relaxed); }
  bool safeState() const noexcept { return safe_flag_.load(std::memory_order_acquire); }
  SafetyCounters safetyCounters() const noexcept { return safety_.counters(); }
  /// A law is attached or its attach is waiting to be served.
  bool lawClaimed() const noexcept { return slot_.claimed() != nullptr; }
  Sample latestSample() const noexcept { return latest_.read(); }
  const LoopConfig& config() const noexcept { return config_; }
  Device& device() noexcept { return device_; }

  // ---- not real-time safe (callers serialise these among themselves) ----

  /// Open-loop voltage command (V), followed while no law is attached. Non-finite values are refused.
  bool setVoltageCommand(const AxisArray& voltage, std::string* why_not);
  /// The checks every attach makes before posting: a law given, no other law claimed, not in the safe state.
  bool attachable(ControlLaw* law, std::string* why_not) const;
  /// The answer of a reset request as resetFault() reports it.
  static bool resetOutcome(const LawSlot::Reply& reply, std::string* why_not, std::uint32_t* cleared);
  LawSlot& slot() noexcept { return slot_; }
  /// Before a (re)start: no ramp, no waiting request (no loop thread may run).
  void prepareStart() noexcept;

 private:
  LawSlot::Reply handle(const LawSlot::Request& request, const Measurement& measurement, std::uint32_t live) noexcept;
  void enterSafeState(std::uint32_t faults, const Measurement& measurement) noexcept;
  bool readOpenLoop(AxisArray* command) noexcept;

  Device& device_;
  const LoopConfig config_;
  SafetyFilter safety_;
  LawSlot slot_;
  StopRamp ramp_;
  StopRamp estop_ramp_;  // safety.estop_action = ramp: from the e-stop to rest, held until a reset
  std::int64_t (*update_clock_)() noexcept = nullptr;

  // loop thread
  std::uint64_t index_ = 0;
  std::uint64_t openloop_seen_ = 0;  // open-loop command version already superseded (detach holds)
  std::uint64_t openloop_read_ = 0;  // open-loop command version the loop looked at last
  Measurement last_measurement_{};
  std::uint32_t last_live_ = 0;
  Sample sample_{};

  // hand-offs
  SeqLock<AxisArray> openloop_;  // ROS thread -> loop
  SeqLock<Sample> latest_;       // loop -> ROS threads
  std::atomic<std::uint64_t> samples_{0};
  std::atomic<std::uint32_t> fault_flags_{0};
  std::atomic<bool> safe_flag_{false};
};

}  // namespace xystage_driver
