// Wall-clock pacing of the real-time loop and its timing statistics. ROS-free; also used by the
// loop_bench floor loop, so that the bare timing loop and the full loop wait in exactly the same way.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace xystage_driver {

/// Monotonic clock in ns (CLOCK_MONOTONIC).
std::int64_t monotonicNanoseconds() noexcept;

/// Sleeps to absolute deadlines: clock_nanosleep(TIMER_ABSTIME) to `spin_margin` before the deadline,
/// then spins on the clock for the rest (the kernel's wake-up is late by tens of us on a VM; the spin
/// absorbs it). spin_margin = 0: sleep only.
class DeadlineSleeper {
 public:
  explicit DeadlineSleeper(std::int64_t spin_margin_ns = 0) : spin_margin_ns_(spin_margin_ns) {}
  /// Returns the wake time (ns, monotonic). Real-time safe.
  std::int64_t sleepUntil(std::int64_t deadline_ns) const noexcept;

 private:
  std::int64_t spin_margin_ns_;
};

/// Histogram of non-negative durations with 0.1 us bins up to 2 ms and an overflow bin; written by one
/// thread, readable from any (relaxed atomics). Real-time safe add().
class DurationHistogram {
 public:
  static constexpr double kBinWidth = 1.0e-7;  // s
  static constexpr int kBins = 20000;

  void add(double seconds) noexcept;
  void clear() noexcept;
  std::uint64_t count() const noexcept { return count_.load(std::memory_order_relaxed); }
  double max() const noexcept { return max_.load(std::memory_order_relaxed); }
  double mean() const noexcept;
  /// Upper edge of the bin holding quantile q in [0, 1] (s); max() for the overflow bin; 0 when empty.
  double quantile(double q) const noexcept;

 private:
  std::array<std::atomic<std::uint64_t>, kBins + 1> bins_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<double> sum_{0.0};
  std::atomic<double> max_{0.0};
};

/// What the process could get of real-time scheduling; filled by requestRealtime().
struct RealtimeSetup {
  bool sched_fifo = false;
  bool memory_locked = false;
  std::vector<std::string> warnings;  ///< one line per thing that could not be had, and why
};

/// Try SCHED_FIFO at `priority` for the calling thread and mlockall() (when lock_memory), prefault
/// `stack_bytes` of stack. Never fails: what was refused is reported in the warnings.
RealtimeSetup requestRealtime(bool sched_fifo, int priority, bool lock_memory, int cpu = -1,
                              std::size_t stack_bytes = 256 * 1024);

}  // namespace xystage_driver
