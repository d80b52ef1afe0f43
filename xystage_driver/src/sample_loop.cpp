#include "xystage_driver/sample_loop.h"

#include <chrono>
#include <cmath>
#include <limits>

namespace xystage_driver {

namespace {
constexpr double kRequestTimeout = 2.0;  // s a non-RT caller waits for the loop to acknowledge

void sleepFor(double seconds) {
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
}
}  // namespace

SampleLoop::SampleLoop(Device& device, const LoopConfig& config)
    : core_(device, config),
      drain_(config.ring_capacity, config.drain_block),
      pacer_(makePacer(config, device.scanSource())) {
  if (config.pacing == Pacing::kRealtime) core_.watchUpdates(&monotonicNanoseconds);
  pacer_->followDemand(this);
}

TimeDemand SampleLoop::demand(std::uint64_t next_index) noexcept {
  if (stop_requested_.load(std::memory_order_acquire)) return TimeDemand::kBusy;  // run to the end (stop ramp)
  if (next_index < run_until_.load(std::memory_order_acquire)) return TimeDemand::kBusy;
  return core_.demand(next_index);
}

void SampleLoop::requestSamples(std::uint64_t samples) {
  const std::uint64_t target = core_.samples() + samples;
  std::uint64_t current = run_until_.load(std::memory_order_acquire);
  while (current < target && !run_until_.compare_exchange_weak(current, target, std::memory_order_acq_rel)) {
  }
}

SampleLoop::~SampleLoop() {
  stop();
}

bool SampleLoop::start(std::string* why_not, std::vector<std::string>* warnings) {
  auto fail = [&](const std::string& m) {
    if (why_not) *why_not = m;
    return false;
  };
  if (running()) return fail("the loop is already running");
  Device& device = core_.device();
  if (!device.isOpen()) return fail("the device (" + device.description() + ") is not open");
  stop_requested_.store(false);
  core_.prepareStart();
  {
    std::lock_guard<std::mutex> lock(start_mutex_);
    loop_started_ = false;
  }
  running_.store(true, std::memory_order_release);
  drain_.startThread();
  loop_thread_ = std::thread(&SampleLoop::loopThread, this);
  std::unique_lock<std::mutex> lock(start_mutex_);
  start_cv_.wait(lock, [this] { return loop_started_; });
  if (warnings) *warnings = setup_warnings_;
  return true;
}

void SampleLoop::stop() {
  if (!running() && !loop_thread_.joinable()) return;
  stop_requested_.store(true, std::memory_order_release);
  if (loop_thread_.joinable()) loop_thread_.join();
  drain_.finishThread();
  running_.store(false, std::memory_order_release);
}

bool SampleLoop::waitForSamples(std::uint64_t count, double timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  while (core_.samples() < count) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    sleepFor(1e-4);
  }
  return true;
}

void SampleLoop::loopThread() {
  setup_warnings_ = pacer_->setUpThread();
  {
    std::lock_guard<std::mutex> lock(start_mutex_);
    loop_started_ = true;
  }
  start_cv_.notify_all();

  pacer_->begin(core_.index());
  for (;;) {
    if (stop_requested_.load(std::memory_order_acquire)) {
      if (!core_.stopRampEnabled()) break;
      if (!core_.stopRampActive()) core_.beginStopRamp();
      if (core_.stopRampDone()) break;
    }
    const CycleSlot slot = pacer_->waitForCycle(core_.index());
    handOff(core_.cycle(slot.flags, slot.skipped));
    pacer_->cycleDone();
  }
  core_.releaseLaw();
  // Requests that arrived while stopping are answered so that their callers do not wait.
  core_.refuseRequests();
}

void SampleLoop::handOff(const Sample& sample) noexcept {
  while (!drain_.push(sample)) {
    if (!pacer_->waitOnFullRing()) {
      drain_.drop(sample);
      return;
    }
  }
}

bool SampleLoop::request(LawSlot::Kind kind, ControlLaw* law, double timeout, LawSlot::Reply* reply,
                         std::uint32_t faults) {
  LawSlot& slot = core_.slot();
  LawSlot::Ticket ticket = 0;
  if (!slot.post(kind, law, &ticket, faults)) return false;
  const bool bounded = std::isfinite(timeout);
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                             std::chrono::duration<double>(bounded ? timeout : 0.0));
  while (!slot.answered(ticket, reply)) {
    if (!running() || (bounded && std::chrono::steady_clock::now() > deadline)) {
      if (slot.withdraw(ticket, LawSlot::Request{kind, law, faults})) return false;  // withdrawn unanswered
    }
    sleepFor(5e-5);
  }
  return true;
}

bool SampleLoop::attachController(ControlLaw* law, std::string* why_not) {
  auto fail = [&](const std::string& m) {
    if (why_not) *why_not = m;
    return false;
  };
  if (law == nullptr) return fail("no control law given");
  std::lock_guard<std::mutex> lock(control_mutex_);
  if (!running()) return fail("the sample loop is not running");
  if (!core_.attachable(law, why_not)) return false;
  LawSlot::Reply reply;
  if (!request(LawSlot::Kind::kAttach, law, kRequestTimeout, &reply)) {
    return fail("the sample loop did not answer within 2 s");
  }
  if (!reply.ok) return fail("the loop refused the law (safe state entered meanwhile)");
  return true;
}

void SampleLoop::detachController(ControlLaw* law) {
  std::lock_guard<std::mutex> lock(control_mutex_);
  if (law == nullptr || core_.slot().claimed() != law) return;
  if (!running()) {
    // No loop thread runs cycles: serve the detach on the caller's thread.
    LawSlot::Ticket ticket = 0;
    if (core_.slot().post(LawSlot::Kind::kDetach, law, &ticket)) core_.serveRequests();
    return;
  }
  // No timeout: the caller may destroy the law when this returns, so wait until the loop has let go of
  // it (normally within one sample) or has stopped (the loop thread releases the law when it ends).
  LawSlot::Reply reply;
  request(LawSlot::Kind::kDetach, law, std::numeric_limits<double>::infinity(), &reply);
}

bool SampleLoop::resetFault(std::string* why_not, std::uint32_t* cleared) {
  std::lock_guard<std::mutex> lock(control_mutex_);
  if (cleared) *cleared = 0;
  if (!running()) {
    if (why_not) *why_not = "the sample loop is not running";
    return false;
  }
  LawSlot::Reply reply;
  if (!request(LawSlot::Kind::kReset, nullptr, kRequestTimeout, &reply)) {
    if (why_not) *why_not = "the sample loop did not answer within 2 s";
    return false;
  }
  return LoopCore::resetOutcome(reply, why_not, cleared);
}

bool SampleLoop::latchFault(std::uint32_t faults, std::string* why_not) {
  std::lock_guard<std::mutex> lock(control_mutex_);
  if (!running()) {
    if (why_not) *why_not = "the sample loop is not running";
    return false;
  }
  LawSlot::Reply reply;
  if (!request(LawSlot::Kind::kLatch, nullptr, kRequestTimeout, &reply, faults)) {
    if (why_not) *why_not = "the sample loop did not answer within 2 s";
    return false;
  }
  return true;
}

bool SampleLoop::setVoltageCommand(const AxisArray& voltage, std::string* why_not) {
  std::lock_guard<std::mutex> lock(control_mutex_);
  return core_.setVoltageCommand(voltage, why_not);
}

LoopStatistics SampleLoop::statistics() const {
  LoopStatistics s;
  s.samples = core_.samples();
  s.missed_deadlines = pacer_->missedDeadlines();
  s.skipped_samples = pacer_->skippedSamples();
  s.lost_samples = drain_.lost();
  s.fault_flags = core_.faultFlags();
  s.sample_period = core_.config().sample_period;
  s.time = s.samples == 0 ? 0.0 : (s.samples - 1) * s.sample_period;
  return s;
}

}  // namespace xystage_driver
