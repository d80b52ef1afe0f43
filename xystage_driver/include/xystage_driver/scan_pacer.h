// Hardware-timed pacing: the board's acquisition clock runs the loop. The board samples its analog inputs at
// exact scan times k Ts (an analog-input command with a timer scan clock); the loop blocks until the next scan
// is in the buffer, runs the law on it and writes at once. A cycle that comes late finds a backlog of scans:
// the loop takes the newest one and counts the older ones as skipped (the sample's index stays on the board's
// scan grid: Sample::skipped_before, kSamplesSkipped | kScanBacklog), as the wall-clock grid does after a late
// cycle. A buffer overflow is the device's to report (its read() faults with kAcquisitionOverrun); the pacer then
// falls back to the wall clock so that the loop goes on holding its safe output.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "xystage_driver/loop_config.h"
#include "xystage_driver/pacer.h"

namespace xystage_driver {

/// A device's hardware scan clock, as the pacer sees it.
class ScanSource {
 public:
  virtual ~ScanSource() = default;
  /// Starts the acquisition (not real-time safe; on the loop thread, before the first cycle). False with a reason.
  virtual bool startScans(std::string* why_not) = 0;
  /// Blocks until at least one complete scan is buffered and returns how many are (the device's next read()
  /// takes the newest and drops the others); 0 when the acquisition failed (overflow, stopped; the device's
  /// read() says so). Real-time safe.
  virtual std::uint64_t waitForScans() noexcept = 0;
};

class ScanPacer final : public RealtimeThreadPacer {
 public:
  /// `source` must outlive the pacer.
  ScanPacer(const LoopConfig& config, ScanSource& source);
  void begin(std::uint64_t first_index) noexcept override;
  CycleSlot waitForCycle(std::uint64_t index) noexcept override;
  void cycleDone() noexcept override;
  /// The late cycles: those that found more than one scan waiting (the skipped scans are skippedSamples()).
  std::uint64_t missedDeadlines() const noexcept override { return backlog_events_.load(std::memory_order_relaxed); }
  TimingStatistics timing() const override;

 private:
  ScanSource& source_;
  bool started_ = false, failed_ = false;
  std::string start_error_;
  std::int64_t wake_ = 0, last_wake_ = 0, fallback_deadline_ = 0;
  std::atomic<std::uint64_t> backlog_events_{0}, scans_behind_{0}, scans_behind_max_{0};
  std::atomic<std::uint64_t> cycles_{0};
  std::atomic<bool> acquisition_failed_{false};
};

}  // namespace xystage_driver
