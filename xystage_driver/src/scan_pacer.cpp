#include "xystage_driver/scan_pacer.h"

#include <cmath>
#include <exception>

#include "xystage_driver/sample.h"

namespace xystage_driver {

ScanPacer::ScanPacer(const LoopConfig& config, ScanSource& source) : RealtimeThreadPacer(config), source_(source) {}

void ScanPacer::begin(std::uint64_t /*first_index*/) noexcept {
  // The board starts scanning now: scans before the loop's first wait would only be a backlog.
  try {
    failed_ = !source_.startScans(&start_error_);
  } catch (const std::exception&) {
    failed_ = true;
  }
  acquisition_failed_.store(failed_, std::memory_order_relaxed);
  last_wake_ = 0;
  fallback_deadline_ = monotonicNanoseconds() + period_ns_;
}

CycleSlot ScanPacer::waitForCycle(std::uint64_t /*index*/) noexcept {
  CycleSlot slot;
  const std::uint64_t scans = failed_ ? 0 : source_.waitForScans();
  if (scans == 0) {
    // No acquisition: the device's read() reports why (kAcquisitionOverrun); the wall clock keeps the loop
    // cycling on its safe output.
    failed_ = true;
    acquisition_failed_.store(true, std::memory_order_relaxed);
    const std::int64_t now = monotonicNanoseconds();
    if (fallback_deadline_ < now) fallback_deadline_ = now;
    wake_ = DeadlineSleeper(0).sleepUntil(fallback_deadline_);
    fallback_deadline_ += period_ns_;
  } else {
    wake_ = monotonicNanoseconds();
    slot.skipped = scans - 1;  // the newest scan runs; the older ones were the board's, not the loop's
    if (slot.skipped > 0) {
      slot.flags = fault::kScanBacklog;
      skipped_.fetch_add(slot.skipped, std::memory_order_relaxed);
      backlog_events_.fetch_add(1, std::memory_order_relaxed);
      if (slot.skipped > scans_behind_max_.load(std::memory_order_relaxed)) {
        scans_behind_max_.store(slot.skipped, std::memory_order_relaxed);
      }
    }
    scans_behind_.store(slot.skipped, std::memory_order_relaxed);
  }
  if (last_wake_ != 0) period_error_histogram_.add(std::abs((wake_ - last_wake_ - period_ns_) * 1e-9));
  last_wake_ = wake_;
  cycles_.fetch_add(1, std::memory_order_relaxed);
  return slot;
}

void ScanPacer::cycleDone() noexcept {
  recordExecution((monotonicNanoseconds() - wake_) * 1e-9);
}

TimingStatistics ScanPacer::timing() const {
  TimingStatistics t;
  t.cycles = cycles_.load(std::memory_order_relaxed);
  t.period_mean = config_.sample_period;  // the board's scan clock
  fillTiming(t);
  t.period_error_max = period_error_histogram_.max();
  t.hardware_timed = true;
  t.scans_behind = scans_behind_.load(std::memory_order_relaxed);
  t.scans_behind_max = scans_behind_max_.load(std::memory_order_relaxed);
  t.backlog_events = backlog_events_.load(std::memory_order_relaxed);
  t.acquisition_failed = acquisition_failed_.load(std::memory_order_relaxed);
  return t;
}

}  // namespace xystage_driver
