// The stage's sample loop as the driver runs it: a LoopCore (one cycle: read -> safety -> law -> safety ->
// write) on a dedicated thread, paced by a Pacer (realtime: absolute deadlines; lockstep: as fast as
// allowed), its samples handed to the observers by a SampleDrain on a second thread. Implements LoopHost.
// Tests that need sample-exact control run a LoopCore directly (testing/stepped_loop.h).
//
// Threads: every non-real-time method may be called from any thread (they serialise among themselves).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "xystage_driver/device.h"
#include "xystage_driver/loop_config.h"
#include "xystage_driver/loop_core.h"
#include "xystage_driver/loop_host.h"
#include "xystage_driver/pacer.h"
#include "xystage_driver/safety_filter.h"
#include "xystage_driver/sample_drain.h"

namespace xystage_driver {

class SampleLoop final : public LoopHost, private TimeDemandSource {
 public:
  /// The device must outlive the loop and be open before start(). Throws std::invalid_argument for a
  /// bad configuration.
  SampleLoop(Device& device, const LoopConfig& config);
  ~SampleLoop() override;

  SampleLoop(const SampleLoop&) = delete;
  SampleLoop& operator=(const SampleLoop&) = delete;

  // ---- not real-time safe ----

  /// Start the loop and drain threads. Fails with a reason when the device is not open or the loop already
  /// runs; `warnings` receives what real-time setup was refused.
  bool start(std::string* why_not, std::vector<std::string>* warnings = nullptr);
  /// Stop and join the threads; every sample already run is delivered to the observers before return.
  /// An attached law gets stopping(). With stop_ramp_time > 0 the output is ramped to rest_voltage first
  /// (this call then lasts that long in real-time pacing). Idempotent.
  void stop();
  bool running() const { return running_.load(std::memory_order_acquire); }
  const LoopConfig& config() const { return core_.config(); }
  /// Before start(): in lockstep the loop runs no further ahead of the recorder than `gate` allows.
  void followRecording(std::shared_ptr<const RecordingGate> gate) { pacer_->followRecording(std::move(gate)); }

  /// Ask for loop time: the loop runs at least `samples` more samples from the next one, also while nothing else
  /// needs them (lockstep_idle = pause: ~advance, an injected fault). Any thread.
  void requestSamples(std::uint64_t samples);
  /// True while a lockstep loop does not advance because nothing needs loop time (lockstep_idle = pause).
  bool paused() const { return pacer_->paused(); }

  /// Wait until at least `count` samples have been run (or the timeout, s, passes).
  bool waitForSamples(std::uint64_t count, double timeout) const;

  /// Open-loop voltage command (V), followed while no law is attached. Non-finite values are refused.
  bool setVoltageCommand(const AxisArray& voltage, std::string* why_not = nullptr);

  /// Leave the safe state. Refused (with the reason and the flags still present) while a fault
  /// condition persists. On success `cleared` gets the fault bits that were latched.
  bool resetFault(std::string* why_not, std::uint32_t* cleared);

  /// Latch `faults` (fault:: bits, e.g. kMasterLost) as if the loop had seen them: the safe state from the next
  /// cycle (the law is stopped, the output held) until resetFault(). Refused when the loop does not run.
  bool latchFault(std::uint32_t faults, std::string* why_not);

  TimingStatistics timing() const { return pacer_->timing(); }
  SafetyCounters safetyCounters() const { return core_.safetyCounters(); }
  /// True while a control law is attached (or its attach is being served); any thread.
  bool controllerAttached() const { return core_.lawClaimed(); }
  /// The latest sample run (a copy).
  Sample latestSample() const { return core_.latestSample(); }

  // LoopHost
  bool attachController(ControlLaw* law, std::string* why_not) override;
  void detachController(ControlLaw* law) override;
  void addSampleObserver(SampleObserver* observer) override { drain_.addObserver(observer); }
  void removeSampleObserver(SampleObserver* observer) override { drain_.removeObserver(observer); }
  double samplePeriod() const override { return core_.config().sample_period; }
  LoopStatistics statistics() const override;

 private:
  void loopThread();
  TimeDemand demand(std::uint64_t next_index) noexcept override;
  void handOff(const Sample& sample) noexcept;
  /// Post a request and wait for its reply; false when unanswered within `timeout` s (withdrawn).
  bool request(LawSlot::Kind kind, ControlLaw* law, double timeout, LawSlot::Reply* reply, std::uint32_t faults = 0);

  LoopCore core_;
  SampleDrain drain_;
  std::unique_ptr<Pacer> pacer_;
  std::atomic<bool> running_{false};
  std::atomic<bool> stop_requested_{false};
  std::atomic<std::uint64_t> run_until_{0};  // requestSamples(): the loop runs every index below this
  std::mutex control_mutex_;  // serialises non-RT requests
  std::vector<std::string> setup_warnings_;

  std::thread loop_thread_;
  std::mutex start_mutex_;
  std::condition_variable start_cv_;
  bool loop_started_ = false;
};

}  // namespace xystage_driver
