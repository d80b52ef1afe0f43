#include "xystage_driver/pacer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "xystage_driver/sample.h"
#include "xystage_driver/scan_pacer.h"

namespace xystage_driver {

std::unique_ptr<Pacer> makePacer(const LoopConfig& config, ScanSource* scan_source) {
  if (config.pacing == Pacing::kRealtime && scan_source != nullptr) {
    return std::make_unique<ScanPacer>(config, *scan_source);
  }
  if (config.pacing == Pacing::kRealtime) return std::make_unique<RealtimePacer>(config);
  return std::make_unique<LockstepPacer>(config);
}

// ---- RealtimeThreadPacer ----

RealtimeThreadPacer::RealtimeThreadPacer(const LoopConfig& config)
    : config_(config), period_ns_(static_cast<std::int64_t>(std::llround(config.sample_period * 1e9))) {}

std::vector<std::string> RealtimeThreadPacer::setUpThread() {
  setup_ = requestRealtime(config_.realtime_priority, config_.priority, config_.lock_memory, config_.cpu);
  return setup_.warnings;
}

void RealtimeThreadPacer::recordExecution(double execution) noexcept {
  if (execution > execution_max_.load(std::memory_order_relaxed)) {
    execution_max_.store(execution, std::memory_order_relaxed);
  }
}

void RealtimeThreadPacer::fillTiming(TimingStatistics& t) const {
  t.period_error_p50 = period_error_histogram_.quantile(0.5);
  t.period_error_p99 = period_error_histogram_.quantile(0.99);
  t.period_error_p999 = period_error_histogram_.quantile(0.999);
  t.execution_max = execution_max_.load(std::memory_order_relaxed);
  t.sched_fifo = setup_.sched_fifo;
  t.memory_locked = setup_.memory_locked;
}

// ---- RealtimePacer ----

RealtimePacer::RealtimePacer(const LoopConfig& config, const PacerClock* clock)
    : RealtimeThreadPacer(config),
      system_clock_(static_cast<std::int64_t>(config.spin_margin * 1e9)),
      clock_(clock != nullptr ? *clock : system_clock_) {}

void RealtimePacer::begin(std::uint64_t first_index) noexcept {
  deadline_ = clock_.now() + period_ns_;
  first_deadline_ = deadline_;
  first_index_ = first_index;
  last_wake_ = 0;
  late_ = false;
  pending_skip_ = 0;
}

CycleSlot RealtimePacer::waitForCycle(std::uint64_t index) noexcept {
  wake_ = clock_.sleepUntil(deadline_);
  latency_histogram_.add((wake_ - deadline_) * 1e-9);
  if (last_wake_ != 0) {
    const double period = (wake_ - last_wake_) * 1e-9;
    const double error = std::abs(period - config_.sample_period);
    period_error_histogram_.add(error);
    period_sum_ += period;
    period_sq_sum_ += period * period;
    ++period_count_;
    const double mean = period_sum_ / period_count_;
    period_mean_.store(mean, std::memory_order_relaxed);
    period_jitter_.store(std::sqrt(std::max(0.0, period_sq_sum_ / period_count_ - mean * mean)),
                         std::memory_order_relaxed);
    if (error > period_error_max_.load(std::memory_order_relaxed)) {
      period_error_max_.store(error, std::memory_order_relaxed);
    }
  }
  last_wake_ = wake_;
  CycleSlot slot;
  slot.flags = late_ ? fault::kDeadlineMissed : 0u;  // this sample follows a late cycle
  slot.skipped = pending_skip_;
  if (pending_skip_ > 0) skipped_.fetch_add(pending_skip_, std::memory_order_relaxed);  // counted when run
  late_ = false;
  pending_skip_ = 0;
  // Loop time of this cycle, (index - first) Ts, against the wall time since the first deadline.
  const double drift =
      (wake_ - first_deadline_) * 1e-9 - static_cast<double>(index + slot.skipped - first_index_) * config_.sample_period;
  drift_.store(drift, std::memory_order_relaxed);
  if (drift > drift_max_.load(std::memory_order_relaxed)) drift_max_.store(drift, std::memory_order_relaxed);
  return slot;
}

void RealtimePacer::cycleDone() noexcept {
  const std::int64_t done = clock_.now();
  recordExecution((done - wake_) * 1e-9);
  deadline_ += period_ns_;
  if (done > deadline_) {
    // This cycle ended after the next deadline: a miss. Deadlines that passed entirely are not run in a
    // burst: the next cycle runs for the latest deadline that has passed (at once, late by less than a
    // period), each deadline in between counted as missed. With the skip policy its index is that
    // deadline's grid slot (the skipped slots are counted); with contiguous it is index + 1.
    std::uint64_t missed = 1;
    if (done > deadline_ + period_ns_) {
      const std::int64_t skip = (done - deadline_) / period_ns_;
      deadline_ += skip * period_ns_;
      missed += static_cast<std::uint64_t>(skip);
      if (config_.on_missed_deadline == MissedDeadlinePolicy::kSkip) pending_skip_ = static_cast<std::uint64_t>(skip);
    }
    missed_.fetch_add(missed, std::memory_order_relaxed);
    late_ = true;
  }
}

TimingStatistics RealtimePacer::timing() const {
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
  fillTiming(t);
  t.drift = drift_.load(std::memory_order_relaxed);
  t.drift_max = drift_max_.load(std::memory_order_relaxed);
  return t;
}

// ---- LockstepPacer ----

void LockstepPacer::begin(std::uint64_t first_index) noexcept {
  start_ns_ = monotonicNanoseconds() + static_cast<std::int64_t>(std::llround(config_.sample_period * 1e9));
  first_index_ = first_index;
  idle_samples_ = 0;
}

void LockstepPacer::waitForDemand(std::uint64_t index) noexcept {
  std::int64_t paused_from = 0;
  for (;;) {
    const TimeDemand d = demand_->demand(index);
    if (d == TimeDemand::kBusy) {
      idle_samples_ = 0;
      break;
    }
    if (d == TimeDemand::kIdle && idle_samples_ < config_.lockstep_idle_tail) {
      ++idle_samples_;
      break;
    }
    if (paused_from == 0) {
      paused_from = monotonicNanoseconds();
      paused_.store(true, std::memory_order_release);
      pauses_.fetch_add(1, std::memory_order_relaxed);
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  if (paused_from != 0) {
    paused_.store(false, std::memory_order_release);
    // The speed cap measures from a start that moves with the pause: no burst to make up for it afterwards.
    start_ns_ += monotonicNanoseconds() - paused_from;
  }
}

CycleSlot LockstepPacer::waitForCycle(std::uint64_t index) noexcept {
  if (demand_ != nullptr && config_.lockstep_idle == LockstepIdle::kPause) waitForDemand(index);
  if (gate_ && !gate_->withinLead(index) && !gate_->mayRun(index, monotonicNanoseconds())) {
    recorder_waits_.fetch_add(1, std::memory_order_relaxed);
    const std::int64_t waited_from = monotonicNanoseconds();
    while (!gate_->mayRun(index, monotonicNanoseconds())) {
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    // The speed cap measures from a start that moves with the wait: no burst to make up for it afterwards.
    start_ns_ += monotonicNanoseconds() - waited_from;
  }
  if (config_.lockstep_max_speed > 0.0 && ((index - first_index_) & 63u) == 0) {
    const double sim_elapsed = (index - first_index_) * config_.sample_period;
    const auto target = start_ns_ + static_cast<std::int64_t>(sim_elapsed / config_.lockstep_max_speed * 1e9);
    if (monotonicNanoseconds() < target) DeadlineSleeper(0).sleepUntil(target);
  }
  return {};
}

bool LockstepPacer::waitOnFullRing() noexcept {
  // Wait for the drain (it runs until the loop has finished, also while stopping): no loss.
  std::this_thread::sleep_for(std::chrono::duration<double>(2e-5));
  return true;
}

}  // namespace xystage_driver
