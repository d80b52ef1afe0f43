#include "xystage_driver/sample_loop.h"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace xystage_driver {

std::string describeFaultFlags(std::uint32_t flags) {
  static const std::pair<std::uint32_t, const char*> kNames[] = {
      {fault::kSensorNan, "SENSOR_NAN"},         {fault::kSensorRange, "SENSOR_RANGE"},
      {fault::kSensorStuck, "SENSOR_STUCK"},     {fault::kControllerStalled, "CONTROLLER_STALLED"},
      {fault::kCommandNan, "COMMAND_NAN"},       {fault::kDeviceError, "DEVICE_ERROR"},
      {fault::kSaturatedX, "SATURATED_X"},       {fault::kSaturatedY, "SATURATED_Y"},
      {fault::kSlewLimited, "SLEW_LIMITED"},     {fault::kDeadlineMissed, "DEADLINE_MISSED"},
      {fault::kSafeState, "SAFE_STATE"}};
  std::string out;
  for (const auto& [bit, name] : kNames) {
    if (flags & bit) out += (out.empty() ? "" : "|") + std::string(name);
  }
  return out.empty() ? "NONE" : out;
}

namespace {
constexpr double kRequestTimeout = 2.0;  // s a non-RT caller waits for the loop to acknowledge

bool finite(const AxisArray& a) { return std::isfinite(a[0]) && std::isfinite(a[1]); }

void busyWait(double seconds) noexcept {
  const std::int64_t until = monotonicNanoseconds() + static_cast<std::int64_t>(seconds * 1e9);
  while (monotonicNanoseconds() < until) {
  }
}

void sleepFor(double seconds) {
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
}
}  // namespace

SampleLoop::SampleLoop(Device& device, const LoopConfig& config)
    : device_(device), config_((config.validate(), config)), ring_(config.ring_capacity) {
  last_command_ = config_.initial_voltage;
  for (int a = 0; a < kAxisCount; ++a) {
    openloop_[a].store(config_.initial_voltage[a], std::memory_order_relaxed);
    saturated_[a].store(0, std::memory_order_relaxed);
  }
  for (auto& w : latest_words_) w.store(0, std::memory_order_relaxed);
  drain_entries_.resize(std::max<std::size_t>(config_.drain_block, 1));
  drain_samples_.resize(drain_entries_.size());
}

SampleLoop::~SampleLoop() { stop(); }

bool SampleLoop::start(std::string* why_not, std::vector<std::string>* warnings) {
  auto fail = [&](const std::string& m) {
    if (why_not) *why_not = m;
    return false;
  };
  if (running()) return fail("the loop is already running");
  if (!device_.isOpen()) return fail("the device (" + device_.description() + ") is not open");
  stop_requested_.store(false);
  loop_finished_.store(false);
  ramping_ = false;
  if (config_.pacing == Pacing::kManual) {
    running_.store(true, std::memory_order_release);
    return true;
  }
  {
    std::lock_guard<std::mutex> lock(start_mutex_);
    loop_started_ = false;
  }
  running_.store(true, std::memory_order_release);
  drain_thread_ = std::thread(&SampleLoop::drainThread, this);
  loop_thread_ = std::thread(&SampleLoop::loopThread, this);
  std::unique_lock<std::mutex> lock(start_mutex_);
  start_cv_.wait(lock, [this] { return loop_started_; });
  if (warnings) *warnings = realtime_setup_.warnings;
  return true;
}

void SampleLoop::stop() {
  if (!running() && !loop_thread_.joinable() && !drain_thread_.joinable()) return;
  stop_requested_.store(true, std::memory_order_release);
  if (loop_thread_.joinable()) loop_thread_.join();
  loop_finished_.store(true, std::memory_order_release);
  if (drain_thread_.joinable()) drain_thread_.join();
  if (config_.pacing == Pacing::kManual) {
    if (config_.stop_ramp_time > 0.0 && running()) {
      beginStopRamp();
      while (!stopRampDone()) cycle();
    }
    if (law_) law_->stopping(last_measurement_);
    law_ = nullptr;
    attached_law_.store(nullptr);
    while (drainOnce() > 0) {
    }
  }
  running_.store(false, std::memory_order_release);
}

std::uint64_t SampleLoop::runSamples(std::uint64_t n) {
  if (config_.pacing != Pacing::kManual || !running()) return 0;
  for (std::uint64_t i = 0; i < n; ++i) cycle();
  while (drainOnce() > 0) {
  }
  return n;
}

bool SampleLoop::waitForSamples(std::uint64_t count, double timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  while (samples_.load(std::memory_order_acquire) < count) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    sleepFor(1e-4);
  }
  return true;
}

// ------------------------------------------------------------------------------------------------
// Loop thread

void SampleLoop::loopThread() {
  if (config_.pacing == Pacing::kRealtime) {
    realtime_setup_ = requestRealtime(config_.realtime_priority, config_.priority, config_.lock_memory, config_.cpu);
  }
  {
    std::lock_guard<std::mutex> lock(start_mutex_);
    loop_started_ = true;
  }
  start_cv_.notify_all();

  const std::int64_t period_ns = static_cast<std::int64_t>(std::llround(config_.sample_period * 1e9));
  const std::int64_t start_ns = monotonicNanoseconds() + period_ns;
  const DeadlineSleeper sleeper(static_cast<std::int64_t>(config_.spin_margin * 1e9));
  std::int64_t deadline = start_ns;
  const std::uint64_t first_index = index_;

  for (;;) {
    if (stop_requested_.load(std::memory_order_acquire)) {
      if (config_.stop_ramp_time <= 0.0) break;
      if (!ramping_) beginStopRamp();
      if (stopRampDone()) break;
    }
    if (config_.pacing == Pacing::kRealtime) {
      const std::int64_t wake = sleeper.sleepUntil(deadline);
      const double latency = (wake - deadline) * 1e-9;
      latency_histogram_.add(latency);
      if (last_wake_ns_ != 0) {
        const double period = (wake - last_wake_ns_) * 1e-9;
        const double error = std::abs(period - config_.sample_period);
        period_error_histogram_.add(error);
        period_sum_ += period;
        period_sq_sum_ += period * period;
        ++period_count_;
        const double mean = period_sum_ / period_count_;
        period_mean_.store(mean, std::memory_order_relaxed);
        period_jitter_.store(std::sqrt(std::max(0.0, period_sq_sum_ / period_count_ - mean * mean)),
                             std::memory_order_relaxed);
        if (error > period_error_max_.load(std::memory_order_relaxed)) period_error_max_.store(error, std::memory_order_relaxed);
      }
      last_wake_ns_ = wake;
      cycle();
      const std::int64_t done = monotonicNanoseconds();
      const double execution = (done - wake) * 1e-9;
      if (execution > execution_max_.load(std::memory_order_relaxed)) execution_max_.store(execution, std::memory_order_relaxed);
      deadline += period_ns;
      if (done > deadline) {
        // This cycle ended after the next deadline: a miss. Deadlines that passed entirely are skipped
        // (not run in a burst), each counted as missed; the sample index stays contiguous.
        std::uint64_t missed = 1;
        if (done > deadline + period_ns) {
          const std::int64_t skip = (done - deadline) / period_ns;
          deadline += skip * period_ns;
          missed += static_cast<std::uint64_t>(skip);
        }
        missed_.fetch_add(missed, std::memory_order_relaxed);
        late_ = true;  // flagged on the next sample: this one has already been handed off
      }
    } else {
      if (config_.lockstep_max_speed > 0.0 && ((index_ - first_index) & 63u) == 0) {
        const double sim_elapsed = (index_ - first_index) * config_.sample_period;
        const auto target = start_ns + static_cast<std::int64_t>(sim_elapsed / config_.lockstep_max_speed * 1e9);
        if (monotonicNanoseconds() < target) DeadlineSleeper(0).sleepUntil(target);
      }
      cycle();
    }
  }
  if (law_) law_->stopping(last_measurement_);
  law_ = nullptr;
  attached_law_.store(nullptr, std::memory_order_release);
  // A request that arrived while stopping is answered so that its caller does not wait.
  if (request_.load(std::memory_order_acquire) != kNoRequest) {
    request_ok_.store(false, std::memory_order_relaxed);
    request_.store(kNoRequest, std::memory_order_release);
  }
}

void SampleLoop::beginStopRamp() noexcept {
  if (law_) law_->stopping(last_measurement_);
  law_ = nullptr;
  attached_law_.store(nullptr, std::memory_order_release);
  ramp_from_ = last_command_;
  ramp_samples_ = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(config_.stop_ramp_time / config_.sample_period)));
  ramp_done_ = 0;
  ramping_ = true;
}

std::uint32_t SampleLoop::inputSafety(const DeviceReading& reading) noexcept {
  std::uint32_t flags = reading.status & fault::kDeviceError;
  const SafetyConfig& s = config_.safety;
  for (int a = 0; a < kAxisCount; ++a) {
    const double p = reading.position[a];
    if (!std::isfinite(p)) {
      flags |= fault::kSensorNan;
      stuck_count_[a] = 0;
      continue;
    }
    if (p < s.position_min[a] || p > s.position_max[a]) flags |= fault::kSensorRange;
    if (s.stuck_samples > 0) {
      if (have_last_position_ && p == last_position_[a]) {
        if (stuck_count_[a] == 0) stuck_reference_command_[a] = last_command_[a];
        if (stuck_count_[a] < s.stuck_samples) ++stuck_count_[a];
        if (stuck_count_[a] >= s.stuck_samples &&
            std::abs(last_command_[a] - stuck_reference_command_[a]) > s.stuck_command_change) {
          flags |= fault::kSensorStuck;
        }
      } else {
        stuck_count_[a] = 0;
      }
    }
    last_position_[a] = p;
  }
  have_last_position_ = true;
  return flags;
}

void SampleLoop::enterSafeState(std::uint32_t faults, const Measurement& measurement) noexcept {
  latched_faults_ |= faults;
  if (safe_state_) return;
  safe_state_ = true;
  faults_entered_.fetch_add(1, std::memory_order_relaxed);
  safe_state_flag_.store(true, std::memory_order_release);
  if (law_) law_->stopping(measurement);
}

void SampleLoop::handleRequest(const Measurement& measurement, std::uint32_t live_flags) noexcept {
  const int request = request_.load(std::memory_order_acquire);
  if (request == kNoRequest) return;
  bool ok = false;
  std::uint32_t flags = 0;
  switch (request) {
    case kAttach: {
      ControlLaw* law = request_law_.load(std::memory_order_relaxed);
      if (law_ == nullptr && !safe_state_ && !ramping_ && law != nullptr) {
        law->starting(measurement, last_command_);
        law_ = law;
        attached_law_.store(law, std::memory_order_release);
        ok = true;
      }
      break;
    }
    case kDetach: {
      ControlLaw* law = request_law_.load(std::memory_order_relaxed);
      if (law_ != nullptr && law_ == law) {
        if (!safe_state_) law_->stopping(measurement);
        law_ = nullptr;
        attached_law_.store(nullptr, std::memory_order_release);
        // Hold the last command; follow only open-loop commands given after this point.
        openloop_seen_ = openloop_generation_.load(std::memory_order_acquire);
      }
      ok = true;
      break;
    }
    case kReset: {
      const std::uint32_t persisting = live_flags & fault::kFaultMask;
      if (!safe_state_) {
        ok = true;
      } else if (persisting != 0 || stallActive(measurement.index)) {
        flags = persisting | (stallActive(measurement.index) ? fault::kControllerStalled : 0u);
        ok = false;
      } else {
        flags = latched_faults_;
        latched_faults_ = 0;
        safe_state_ = false;
        safe_state_flag_.store(false, std::memory_order_release);
        for (auto& c : stuck_count_) c = 0;
        if (law_) law_->starting(measurement, last_command_);
        ok = true;
      }
      break;
    }
    default:
      break;
  }
  request_ok_.store(ok, std::memory_order_relaxed);
  request_flags_.store(flags, std::memory_order_relaxed);
  request_.store(kNoRequest, std::memory_order_release);
}

bool SampleLoop::readOpenLoop(AxisArray* command) noexcept {
  const std::uint64_t generation = openloop_generation_.load(std::memory_order_acquire);
  if (generation == openloop_seen_) return false;
  for (int attempt = 0; attempt < 16; ++attempt) {
    const std::uint64_t before = openloop_sequence_.load(std::memory_order_acquire);
    if (before & 1u) continue;
    const AxisArray value{openloop_[0].load(std::memory_order_relaxed), openloop_[1].load(std::memory_order_relaxed)};
    std::atomic_thread_fence(std::memory_order_acquire);
    if (openloop_sequence_.load(std::memory_order_relaxed) == before) {
      *command = value;
      return true;
    }
  }
  return false;  // writer busy for 16 attempts: keep the previous command this sample
}

bool SampleLoop::stallActive(std::uint64_t index) const noexcept {
  if (!stall_injected_.load(std::memory_order_acquire)) return false;
  const std::uint64_t until = stall_until_.load(std::memory_order_relaxed);
  return until == 0 || index < until;
}

std::uint32_t SampleLoop::outputSafety(AxisArray& command) noexcept {
  std::uint32_t flags = 0;
  const SafetyConfig& s = config_.safety;
  const double max_step = s.slew_rate > 0.0 ? s.slew_rate * config_.sample_period : INFINITY;
  for (int a = 0; a < kAxisCount; ++a) {
    double u = command[a];
    if (!std::isfinite(u)) {
      flags |= fault::kCommandNan;
      u = last_command_[a];
    }
    if (u < s.voltage_min[a] || u > s.voltage_max[a]) {
      flags |= a == kAxisX ? fault::kSaturatedX : fault::kSaturatedY;
      saturated_[a].fetch_add(1, std::memory_order_relaxed);
      u = std::clamp(u, s.voltage_min[a], s.voltage_max[a]);
    }
    const double step = u - last_command_[a];
    if (std::abs(step) > max_step) {
      flags |= fault::kSlewLimited;
      u = last_command_[a] + std::copysign(max_step, step);
    }
    command[a] = u;
  }
  if (flags & fault::kSlewLimited) slew_limited_.fetch_add(1, std::memory_order_relaxed);
  return flags;
}

void SampleLoop::cycle() noexcept {
  const std::uint64_t index = index_;
  const double time = index * config_.sample_period;

  DeviceReading reading;
  if (!device_.read(reading)) reading.status |= fault::kDeviceError;
  const std::uint32_t live = inputSafety(reading);

  Measurement measurement;
  measurement.index = index;
  measurement.time = time;
  measurement.position = reading.position;
  handleRequest(measurement, live);
  if (live & fault::kFaultMask) enterSafeState(live & fault::kFaultMask, measurement);
  measurement.flags = live | latched_faults_ | (safe_state_ ? fault::kSafeState : 0u);

  ControlOutput output;
  output.reference = reading.position;
  output.command = last_command_;
  std::uint32_t status = 0;
  if (!safe_state_) {
    if (law_) {
      if (stallActive(index)) {
        output.command = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
      } else {
        // The update-time watchdog only in real-time pacing: elsewhere it would make runs timing-dependent.
        const bool watch = config_.pacing == Pacing::kRealtime && config_.safety.controller_timeout > 0.0;
        const std::int64_t t0 = watch ? monotonicNanoseconds() : 0;
        law_->update(measurement, config_.sample_period, output);
        if (t0 != 0 && (monotonicNanoseconds() - t0) * 1e-9 > config_.safety.controller_timeout) {
          enterSafeState(fault::kControllerStalled, measurement);
        }
      }
      if (!finite(output.command)) enterSafeState(fault::kControllerStalled, measurement);
    } else {
      AxisArray open_loop;
      if (readOpenLoop(&open_loop)) output.command = open_loop;
      if (!finite(output.command)) enterSafeState(fault::kCommandNan, measurement);
    }
  }
  if (safe_state_) {
    output.command = last_command_;  // hold the last safe output
    output.mode = {ControllerMode::kOff, ControllerMode::kOff};
  }
  if (ramping_) {  // stopping: to rest, also from the safe state (the law is detached; nothing else commands)
    ++ramp_done_;
    const double s = std::min(1.0, static_cast<double>(ramp_done_) / static_cast<double>(ramp_samples_));
    for (int a = 0; a < kAxisCount; ++a) {
      output.command[a] = ramp_from_[a] + (config_.rest_voltage[a] - ramp_from_[a]) * s;
    }
    output.mode = {ControllerMode::kOff, ControllerMode::kOff};
  }
  status |= outputSafety(output.command);

  if (!device_.write(output.command)) enterSafeState(fault::kDeviceError, measurement);
  last_command_ = output.command;

  const double overrun = overrun_seconds_.load(std::memory_order_relaxed);
  if (overrun > 0.0) {
    const std::uint64_t until = overrun_until_.load(std::memory_order_relaxed);
    if (until == 0 || index < until) busyWait(overrun);
  }

  Sample sample;
  sample.index = index;
  sample.time = time;
  sample.reference = output.reference;
  sample.position = reading.position;
  sample.command = output.command;
  sample.feedforward = output.feedforward;
  sample.mode = output.mode;
  sample.flags = live | latched_faults_ | status | (safe_state_ ? fault::kSafeState : 0u) |
                 (late_ ? fault::kDeadlineMissed : 0u);
  late_ = false;
  last_measurement_ = measurement;
  last_live_flags_ = live;
  fault_flags_.store(sample.flags, std::memory_order_relaxed);
  publishLatest(sample);
  handOff(sample);
  index_ = index + 1;
  samples_.store(index_, std::memory_order_release);
}

void SampleLoop::handOff(const Sample& sample) noexcept {
  RingEntry entry;
  entry.sample = sample;
  entry.lost_before = pending_lost_;
  while (!ring_.push(entry)) {
    switch (config_.pacing) {
      case Pacing::kRealtime:
        ++pending_lost_;
        lost_.fetch_add(1, std::memory_order_relaxed);
        return;
      case Pacing::kManual:
        drainOnce();  // the caller's thread is also the drain
        break;
      case Pacing::kLockstep:
        // Wait for the drain (it runs until the loop has finished, also while stopping): no loss.
        sleepFor(2e-5);
        break;
    }
  }
  pending_lost_ = 0;
}

void SampleLoop::publishLatest(const Sample& sample) noexcept {
  std::uint64_t words[sizeof(latest_words_) / 8] = {};
  std::memcpy(words, &sample, sizeof(Sample));
  const std::uint64_t seq = latest_sequence_.load(std::memory_order_relaxed);
  latest_sequence_.store(seq + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  for (std::size_t i = 0; i < sizeof(latest_words_) / 8; ++i) latest_words_[i].store(words[i], std::memory_order_relaxed);
  latest_sequence_.store(seq + 2, std::memory_order_release);
}

Sample SampleLoop::latestSample() const {
  std::uint64_t words[sizeof(latest_words_) / 8];
  for (;;) {
    const std::uint64_t before = latest_sequence_.load(std::memory_order_acquire);
    if (before & 1u) continue;
    for (std::size_t i = 0; i < sizeof(latest_words_) / 8; ++i) words[i] = latest_words_[i].load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (latest_sequence_.load(std::memory_order_relaxed) == before) break;
  }
  Sample sample;
  std::memcpy(&sample, words, sizeof(Sample));
  return sample;
}

// ------------------------------------------------------------------------------------------------
// Drain

std::size_t SampleLoop::drainOnce() {
  const std::size_t n = ring_.pop(drain_entries_.data(), drain_entries_.size());
  if (n == 0) return 0;
  std::lock_guard<std::mutex> lock(observers_mutex_);
  std::size_t begin = 0;
  while (begin < n) {
    // A run starts at `begin` (carrying its lost_before) and ends before the next entry that reports
    // a loss, so each observer call is a contiguous run of indices.
    std::size_t end = begin + 1;
    while (end < n && drain_entries_[end].lost_before == 0) ++end;
    for (std::size_t i = begin; i < end; ++i) drain_samples_[i - begin] = drain_entries_[i].sample;
    for (SampleObserver* observer : observers_) {
      observer->onSamples(drain_samples_.data(), end - begin, drain_entries_[begin].lost_before);
    }
    begin = end;
  }
  return n;
}

void SampleLoop::drainThread() {
  for (;;) {
    const bool finished = loop_finished_.load(std::memory_order_acquire);
    const std::size_t n = drainOnce();
    if (n == 0) {
      if (finished) break;
      sleepFor(5e-4);
    }
  }
}

// ------------------------------------------------------------------------------------------------
// Non-RT API

bool SampleLoop::postRequest(Request request, ControlLaw* law, double timeout) {
  request_law_.store(law, std::memory_order_relaxed);
  request_.store(request, std::memory_order_release);
  const bool bounded = std::isfinite(timeout);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(bounded ? timeout : 0.0));
  while (request_.load(std::memory_order_acquire) != kNoRequest) {
    if (!running() || (bounded && std::chrono::steady_clock::now() > deadline)) {
      int expected = request;
      if (request_.compare_exchange_strong(expected, kNoRequest)) return false;  // withdrawn unanswered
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
  if (attached_law_.load(std::memory_order_acquire) != nullptr) return fail("another control law is attached");
  if (safe_state_flag_.load(std::memory_order_acquire)) {
    std::ostringstream m;
    m << "the loop is in its safe state (fault flags 0x" << std::hex << fault_flags_.load() << "); reset the fault first";
    return fail(m.str());
  }
  if (config_.pacing == Pacing::kManual) {
    if (request_.load(std::memory_order_acquire) == kAttach) return fail("another control law is being attached");
    // Installed (and started) by the next runSamples() cycle.
    request_law_.store(law, std::memory_order_relaxed);
    request_.store(kAttach, std::memory_order_release);
    attached_law_.store(law, std::memory_order_release);
    return true;
  }
  if (!postRequest(kAttach, law, kRequestTimeout)) return fail("the sample loop did not answer within 2 s");
  if (!request_ok_.load(std::memory_order_relaxed)) return fail("the loop refused the law (safe state entered meanwhile)");
  return true;
}

void SampleLoop::detachController(ControlLaw* law) {
  std::lock_guard<std::mutex> lock(control_mutex_);
  if (config_.pacing == Pacing::kManual || !running()) {
    // No loop thread runs cycles concurrently: detach directly on the caller's thread.
    if (request_.load(std::memory_order_acquire) == kAttach && request_law_.load() == law) {
      request_.store(kNoRequest, std::memory_order_release);  // never started
    }
    if (law_ == law && law != nullptr) {
      if (!safe_state_) law_->stopping(last_measurement_);
      law_ = nullptr;
      openloop_seen_ = openloop_generation_.load(std::memory_order_acquire);
    }
    if (attached_law_.load() == law) attached_law_.store(nullptr, std::memory_order_release);
    return;
  }
  if (attached_law_.load(std::memory_order_acquire) != law) return;
  // No timeout: the caller may destroy the law when this returns, so wait until the loop has let go of
  // it (normally within one sample) or has stopped (stop() joins the loop thread, which releases the law).
  postRequest(kDetach, law, std::numeric_limits<double>::infinity());
}

bool SampleLoop::resetFault(std::string* why_not, std::uint32_t* cleared) {
  std::lock_guard<std::mutex> lock(control_mutex_);
  if (cleared) *cleared = 0;
  auto explain = [&](std::uint32_t flags) {
    if (!why_not) return;
    std::ostringstream m;
    m << "fault still present (flags 0x" << std::hex << flags << std::dec << ")";
    if (flags & fault::kSensorNan) m << ": sensor reads NaN";
    if (flags & fault::kSensorRange) m << ": sensor reading outside its range";
    if (flags & fault::kSensorStuck) m << ": sensor stuck";
    if (flags & fault::kControllerStalled) m << ": controller stall injected";
    if (flags & fault::kDeviceError) m << ": device error";
    *why_not = m.str();
  };
  if (!running()) {
    if (why_not) *why_not = "the sample loop is not running";
    return false;
  }
  if (config_.pacing == Pacing::kManual) {
    // Evaluate against the latest cycle's live conditions, on the caller's (= loop's) thread.
    request_.store(kReset, std::memory_order_relaxed);
    handleRequest(last_measurement_, last_live_flags_);
  } else if (!postRequest(kReset, nullptr, kRequestTimeout)) {
    if (why_not) *why_not = "the sample loop did not answer within 2 s";
    return false;
  }
  const bool ok = request_ok_.load(std::memory_order_relaxed);
  const std::uint32_t flags = request_flags_.load(std::memory_order_relaxed);
  if (!ok) {
    explain(flags);
    return false;
  }
  if (cleared) *cleared = flags;
  return true;
}

bool SampleLoop::setVoltageCommand(const AxisArray& voltage, std::string* why_not) {
  if (!finite(voltage)) {
    if (why_not) *why_not = "voltage command is not finite";
    return false;
  }
  std::lock_guard<std::mutex> lock(control_mutex_);
  const std::uint64_t seq = openloop_sequence_.load(std::memory_order_relaxed);
  openloop_sequence_.store(seq + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  openloop_[0].store(voltage[0], std::memory_order_relaxed);
  openloop_[1].store(voltage[1], std::memory_order_relaxed);
  openloop_sequence_.store(seq + 2, std::memory_order_release);
  openloop_generation_.fetch_add(1, std::memory_order_acq_rel);
  return true;
}

bool SampleLoop::injectFault(const FaultInjection& fault, std::string* why_not) {
  const double period = config_.sample_period;
  const std::uint64_t now = samples_.load(std::memory_order_acquire);
  const std::uint64_t until = fault.duration_samples == 0 ? 0 : now + fault.duration_samples;
  switch (fault.kind) {
    case FaultKind::kNone: {
      stall_injected_.store(false);
      overrun_seconds_.store(0.0);
      std::string device_reason;
      device_.injectFault(fault, &device_reason);  // hardware refuses: nothing to clear there
      return true;
    }
    case FaultKind::kControllerStall:
      stall_until_.store(until, std::memory_order_relaxed);
      stall_injected_.store(true, std::memory_order_release);
      return true;
    case FaultKind::kLoopOverrun:
      if (!(fault.value >= 0.0) || fault.value > 1000.0 * period) {
        if (why_not) *why_not = "loop overrun must be between 0 s and 1000 sample periods";
        return false;
      }
      overrun_until_.store(until, std::memory_order_relaxed);
      overrun_seconds_.store(fault.value, std::memory_order_release);
      return true;
    default:
      return device_.injectFault(fault, why_not);
  }
}

void SampleLoop::addSampleObserver(SampleObserver* observer) {
  if (observer == nullptr) return;
  std::lock_guard<std::mutex> lock(observers_mutex_);
  if (std::find(observers_.begin(), observers_.end(), observer) == observers_.end()) observers_.push_back(observer);
}

void SampleLoop::removeSampleObserver(SampleObserver* observer) {
  std::lock_guard<std::mutex> lock(observers_mutex_);
  observers_.erase(std::remove(observers_.begin(), observers_.end(), observer), observers_.end());
}

LoopStatistics SampleLoop::statistics() const {
  LoopStatistics s;
  s.samples = samples_.load(std::memory_order_acquire);
  s.missed_deadlines = missed_.load(std::memory_order_relaxed);
  s.lost_samples = lost_.load(std::memory_order_relaxed);
  s.fault_flags = fault_flags_.load(std::memory_order_relaxed);
  s.sample_period = config_.sample_period;
  s.time = s.samples == 0 ? 0.0 : (s.samples - 1) * config_.sample_period;
  return s;
}

TimingStatistics SampleLoop::timing() const {
  TimingStatistics t;
  t.cycles = latency_histogram_.count();
  t.period_mean = period_mean_.load(std::memory_order_relaxed);
  t.period_jitter = period_jitter_.load(std::memory_order_relaxed);
  t.period_error_max = period_error_max_.load(std::memory_order_relaxed);
  t.latency_mean = latency_histogram_.mean();
  t.latency_p50 = latency_histogram_.quantile(0.5);
  t.latency_p99 = latency_histogram_.quantile(0.99);
  t.latency_p999 = latency_histogram_.quantile(0.999);
  t.latency_max = latency_histogram_.max();
  t.period_error_p50 = period_error_histogram_.quantile(0.5);
  t.period_error_p99 = period_error_histogram_.quantile(0.99);
  t.period_error_p999 = period_error_histogram_.quantile(0.999);
  t.execution_max = execution_max_.load(std::memory_order_relaxed);
  t.sched_fifo = realtime_setup_.sched_fifo;
  t.memory_locked = realtime_setup_.memory_locked;
  return t;
}

SafetyCounters SampleLoop::safetyCounters() const {
  SafetyCounters c;
  for (int a = 0; a < kAxisCount; ++a) c.saturated[a] = saturated_[a].load(std::memory_order_relaxed);
  c.slew_limited = slew_limited_.load(std::memory_order_relaxed);
  c.faults = faults_entered_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace xystage_driver
