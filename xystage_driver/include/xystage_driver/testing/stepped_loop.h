// Test-side driver of a LoopCore: no threads at all. runSamples(n) runs n cycles on the calling thread and
// delivers their samples to the observers before it returns, so that tests and batch runs are sample-exact.
// It offers the LoopHost-like calls the tests use with the same rules as SampleLoop, except that
// attachController() does not wait: the law is started by the next cycle (or by the next request served,
// in the order the requests were made). detachController() and resetFault() are served at once, against
// the latest cycle. Every method, the loop and the observers run on the caller's thread.
// Header-only, for tests and harnesses (xystage_control's SimulatedSession); not used by the driver.
#pragma once

#include <cstdint>
#include <string>

#include "xystage_driver/loop_core.h"
#include "xystage_driver/loop_host.h"
#include "xystage_driver/sample_drain.h"

namespace xystage_driver {

class SteppedLoop {
 public:
  /// `config.pacing` is not used. Throws std::invalid_argument for a bad configuration.
  SteppedLoop(Device& device, const LoopConfig& config)
      : core_(device, config), drain_(config.ring_capacity, config.drain_block) {}
  ~SteppedLoop() { stop(); }

  bool start(std::string* why_not) {
    auto fail = [&](const std::string& m) {
      if (why_not) *why_not = m;
      return false;
    };
    if (running_) return fail("the loop is already running");
    if (!core_.device().isOpen()) return fail("the device (" + core_.device().description() + ") is not open");
    core_.prepareStart();
    running_ = true;
    return true;
  }

  /// Runs the stop ramp (when configured), stops the law, delivers every sample. Idempotent.
  void stop() {
    if (!running_) return;
    if (core_.stopRampEnabled()) {
      core_.beginStopRamp();
      while (!core_.stopRampDone()) handOff(core_.cycle());
    }
    core_.releaseLaw();
    core_.refuseRequests();
    while (drain_.drainOnce() > 0) {
    }
    running_ = false;
  }
  bool running() const { return running_; }

  /// Run n cycles, then deliver their samples. Returns the number run (0 when not started).
  std::uint64_t runSamples(std::uint64_t n) {
    if (!running_) return 0;
    for (std::uint64_t i = 0; i < n; ++i) handOff(core_.cycle());
    while (drain_.drainOnce() > 0) {
    }
    return n;
  }

  bool attachController(ControlLaw* law, std::string* why_not) {
    if (!running_) {
      if (why_not) *why_not = "the sample loop is not running";
      return false;
    }
    if (!core_.attachable(law, why_not)) return false;
    LawSlot::Ticket ticket = 0;
    if (!core_.slot().post(LawSlot::Kind::kAttach, law, &ticket)) {
      if (why_not) *why_not = "too many requests waiting for the next cycle";
      return false;
    }
    return true;
  }
  void detachController(ControlLaw* law) {
    if (law == nullptr || core_.slot().claimed() != law) return;
    LawSlot::Ticket ticket = 0;
    if (core_.slot().post(LawSlot::Kind::kDetach, law, &ticket)) core_.serveRequests();
  }
  bool resetFault(std::string* why_not, std::uint32_t* cleared) {
    if (cleared) *cleared = 0;
    if (!running_) {
      if (why_not) *why_not = "the sample loop is not running";
      return false;
    }
    LawSlot::Ticket ticket = 0;
    LawSlot::Reply reply;
    if (!core_.slot().post(LawSlot::Kind::kReset, nullptr, &ticket)) return false;
    core_.serveRequests();
    core_.slot().answered(ticket, &reply);
    return LoopCore::resetOutcome(reply, why_not, cleared);
  }
  bool setVoltageCommand(const AxisArray& voltage, std::string* why_not = nullptr) {
    return core_.setVoltageCommand(voltage, why_not);
  }
  /// Forwarded to the device (wrap it in a FaultInjectingDevice for controller stalls and overruns).
  bool injectFault(const FaultInjection& fault, std::string* why_not) {
    return core_.device().injectFault(fault, why_not);
  }

  void addSampleObserver(SampleObserver* observer) { drain_.addObserver(observer); }
  void removeSampleObserver(SampleObserver* observer) { drain_.removeObserver(observer); }
  double samplePeriod() const { return core_.config().sample_period; }
  LoopStatistics statistics() const {
    LoopStatistics s;
    s.samples = core_.samples();
    s.fault_flags = core_.faultFlags();
    s.sample_period = core_.config().sample_period;
    s.time = s.samples == 0 ? 0.0 : (s.samples - 1) * s.sample_period;
    return s;
  }
  SafetyCounters safetyCounters() const { return core_.safetyCounters(); }
  Sample latestSample() const { return core_.latestSample(); }
  LoopCore& core() { return core_; }

 private:
  void handOff(const Sample& sample) {
    while (!drain_.push(sample)) drain_.drainOnce();  // the caller's thread is also the drain
  }

  LoopCore core_;
  SampleDrain drain_;
  bool running_ = false;
};

}  // namespace xystage_driver
