// The stage's sample loop: every sample period it
//   read(device) -> input safety (sensor NaN / range / stuck) -> ControlLaw::update()
//     (or, with no law attached, hold / follow the open-loop voltage command) -> output safety
//     (NaN command, voltage range clamp, slew limit) -> write(device) -> hand the Sample to the drain.
// A fault latches the safe state: the law is stopped and the output holds its last safe value until
// resetFault() succeeds, after which an attached law is restarted (starting()) from where the stage is.
//
// Pacings:
//  * kRealtime: a dedicated thread waits for absolute deadlines t0 + k Ts (sleep, then spin the last
//    `spin_margin`), asks for SCHED_FIFO and mlockall (warnings when refused), counts deadline misses
//    and measures period and wake-up latency. A full hand-off ring counts lost samples.
//  * kLockstep: a dedicated thread runs samples back-to-back, optionally no faster than
//    `lockstep_max_speed` x real time; a full ring makes the loop wait (no sample is ever lost).
//  * kManual: no thread at all. runSamples(n) runs n cycles on the calling thread and delivers their
//    samples to the observers before returning (for tests, and for batch runs driven by a caller).
// In every pacing the loop's time is index * sample_period: nothing in the loop's math reads a clock.
//
// Threads: all non-real-time methods may be called from any thread (they serialise among themselves),
// except in kManual, where the loop, its observers and every method run on the caller's thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "xystage_driver/device.h"
#include "xystage_driver/loop_config.h"
#include "xystage_driver/loop_host.h"
#include "xystage_driver/loop_timing.h"
#include "xystage_driver/spsc_ring.h"

namespace xystage_driver {

/// "SENSOR_NAN|SAFE_STATE"-style names of fault:: bits ("NONE" for 0), for logs and diagnostics.
std::string describeFaultFlags(std::uint32_t flags);

/// Timing of the real-time pacing (zero in the other pacings).
struct TimingStatistics {
  std::uint64_t cycles = 0;
  double period_mean = 0.0;        ///< s, mean measured period between wake-ups
  double period_jitter = 0.0;      ///< s, standard deviation of the period
  double period_error_max = 0.0;   ///< s, largest |period - Ts|
  double latency_mean = 0.0;       ///< s, mean wake-up latency after the deadline
  double latency_p50 = 0.0, latency_p99 = 0.0, latency_p999 = 0.0, latency_max = 0.0;  ///< s
  double period_error_p50 = 0.0, period_error_p99 = 0.0, period_error_p999 = 0.0;       ///< s, |period - Ts|
  double execution_max = 0.0;      ///< s, longest read-update-write of one cycle
  bool sched_fifo = false;
  bool memory_locked = false;
};

/// Counts of per-sample statuses, for diagnostics (readable from any thread).
struct SafetyCounters {
  std::uint64_t saturated[kAxisCount] = {0, 0};
  std::uint64_t slew_limited = 0;
  std::uint64_t faults = 0;        ///< times the safe state was entered
};

class SampleLoop final : public LoopHost {
 public:
  /// The device must outlive the loop and be open before start(). Throws std::invalid_argument for a
  /// bad configuration.
  SampleLoop(Device& device, const LoopConfig& config);
  ~SampleLoop() override;

  SampleLoop(const SampleLoop&) = delete;
  SampleLoop& operator=(const SampleLoop&) = delete;

  // ---- not real-time safe ----

  /// Start the loop (threads for kRealtime/kLockstep, nothing for kManual). Fails with a reason when the
  /// device is not open or the loop already runs; `warnings` receives what real-time setup was refused.
  bool start(std::string* why_not, std::vector<std::string>* warnings = nullptr);
  /// Stop and join the threads; every sample already run is delivered to the observers before return.
  /// An attached law gets stopping(). With stop_ramp_time > 0 the output is ramped to rest_voltage first
  /// (this call then lasts that long in real-time pacing). Idempotent.
  void stop();
  bool running() const { return running_.load(std::memory_order_acquire); }
  const LoopConfig& config() const { return config_; }

  /// kManual only: run n cycles on the calling thread, then deliver their samples to the observers.
  /// Returns the number of cycles run (0 when not started or not in kManual).
  std::uint64_t runSamples(std::uint64_t n);

  /// Threaded pacings: wait until at least `count` samples have been run (or the timeout, s, passes).
  bool waitForSamples(std::uint64_t count, double timeout) const;

  /// Open-loop voltage command (V), followed while no law is attached. Non-finite values are refused.
  bool setVoltageCommand(const AxisArray& voltage, std::string* why_not = nullptr);

  /// Leave the safe state. Refused (with the reason and the flags still present) while a fault
  /// condition persists. On success `cleared` gets the fault bits that were latched.
  bool resetFault(std::string* why_not, std::uint32_t* cleared);

  /// Controller stall / loop overrun are injected here; sensor and amplifier faults are forwarded to
  /// the device (refused by a hardware device). kNone clears the loop's and the device's faults.
  bool injectFault(const FaultInjection& fault, std::string* why_not);

  TimingStatistics timing() const;
  SafetyCounters safetyCounters() const;
  /// The latest sample run (a copy; torn reads are prevented by a sequence counter).
  Sample latestSample() const;

  // LoopHost. In kManual, attachController() installs the law at the next runSamples() cycle (which
  // calls starting()) and returns immediately; detachController() takes effect immediately.
  bool attachController(ControlLaw* law, std::string* why_not) override;
  void detachController(ControlLaw* law) override;
  void addSampleObserver(SampleObserver* observer) override;
  void removeSampleObserver(SampleObserver* observer) override;
  double samplePeriod() const override { return config_.sample_period; }
  LoopStatistics statistics() const override;

 private:
  struct RingEntry {
    Sample sample;
    std::uint64_t lost_before = 0;
  };
  enum Request : int { kNoRequest = 0, kAttach = 1, kDetach = 2, kReset = 3 };

  // Loop-thread side.
  void loopThread();
  void cycle() noexcept;
  std::uint32_t inputSafety(const DeviceReading& reading) noexcept;
  void handleRequest(const Measurement& measurement, std::uint32_t live_flags) noexcept;
  void enterSafeState(std::uint32_t faults, const Measurement& measurement) noexcept;
  std::uint32_t outputSafety(AxisArray& command) noexcept;
  void handOff(const Sample& sample) noexcept;
  void publishLatest(const Sample& sample) noexcept;
  bool readOpenLoop(AxisArray* command) noexcept;
  bool stallActive(std::uint64_t index) const noexcept;
  void beginStopRamp() noexcept;
  bool stopRampDone() const noexcept { return ramp_done_ >= ramp_samples_; }

  // Drain side.
  void drainThread();
  std::size_t drainOnce();
  // Non-RT request handshake; returns false on timeout.
  bool postRequest(Request request, ControlLaw* law, double timeout);

  Device& device_;
  const LoopConfig config_;

  // --- loop-thread state (touched only by the thread running cycles) ---
  std::uint64_t index_ = 0;
  ControlLaw* law_ = nullptr;
  bool safe_state_ = false;
  bool late_ = false;  // the previous cycle missed its deadline
  std::uint32_t latched_faults_ = 0;
  AxisArray last_command_{};
  AxisArray stuck_reference_command_{};
  AxisArray last_position_{};
  std::uint32_t stuck_count_[kAxisCount] = {0, 0};
  bool have_last_position_ = false;
  std::uint64_t openloop_seen_ = 0;
  std::uint64_t pending_lost_ = 0;
  Measurement last_measurement_{};
  std::uint32_t last_live_flags_ = 0;
  std::int64_t last_wake_ns_ = 0;
  bool ramping_ = false;  // stopping: the output goes from ramp_from_ to rest_voltage in ramp_samples_ cycles
  AxisArray ramp_from_{};
  std::uint64_t ramp_samples_ = 0, ramp_done_ = 0;
  double period_sum_ = 0.0, period_sq_sum_ = 0.0;
  std::uint64_t period_count_ = 0;

  // --- hand-offs ---
  SpscRing<RingEntry> ring_;
  std::atomic<bool> running_{false};
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> loop_finished_{false};
  std::atomic<int> request_{kNoRequest};
  std::atomic<ControlLaw*> request_law_{nullptr};
  std::atomic<bool> request_ok_{false};
  std::atomic<std::uint32_t> request_flags_{0};
  std::atomic<ControlLaw*> attached_law_{nullptr};  // mirror of law_ for non-RT checks
  std::mutex control_mutex_;                        // serialises non-RT requests
  // open-loop command: sequence-counted pair of doubles
  std::atomic<std::uint64_t> openloop_sequence_{0};
  std::atomic<std::uint64_t> openloop_generation_{0};
  std::atomic<double> openloop_[kAxisCount];
  // injected loop faults
  std::atomic<bool> stall_injected_{false};
  std::atomic<std::uint64_t> stall_until_{0};
  std::atomic<double> overrun_seconds_{0.0};
  std::atomic<std::uint64_t> overrun_until_{0};
  // statistics
  std::atomic<std::uint64_t> samples_{0};
  std::atomic<std::uint64_t> missed_{0};
  std::atomic<std::uint64_t> lost_{0};
  std::atomic<std::uint32_t> fault_flags_{0};
  std::atomic<bool> safe_state_flag_{false};
  std::atomic<std::uint64_t> saturated_[kAxisCount];
  std::atomic<std::uint64_t> slew_limited_{0};
  std::atomic<std::uint64_t> faults_entered_{0};
  std::atomic<double> period_mean_{0.0}, period_jitter_{0.0}, period_error_max_{0.0}, execution_max_{0.0};
  DurationHistogram latency_histogram_;
  DurationHistogram period_error_histogram_;
  RealtimeSetup realtime_setup_;
  // latest sample (seqlock)
  mutable std::atomic<std::uint64_t> latest_sequence_{0};
  std::atomic<std::uint64_t> latest_words_[sizeof(Sample) / 8 + 1];

  // --- drain ---
  std::mutex observers_mutex_;
  std::vector<SampleObserver*> observers_;
  std::vector<RingEntry> drain_entries_;
  std::vector<Sample> drain_samples_;
  std::thread loop_thread_;
  std::thread drain_thread_;
  std::mutex start_mutex_;
  std::condition_variable start_cv_;
  bool loop_started_ = false;
};

}  // namespace xystage_driver
