// When the loop thread runs the next cycle, and what it does when the sample hand-off is full.
//  * RealtimePacer: absolute deadlines t0 + k Ts (sleep, then spin the last `spin_margin`), asks for
//    SCHED_FIFO and mlockall (warnings when refused), counts deadline misses (wholly missed periods are
//    skipped, not run in a burst), measures period, wake-up latency and the drift of loop time from wall
//    time; a full ring drops the sample. After a cycle that ended more than a period late, on_missed_deadline
//    decides the next index: skip (the grid slot of the deadline the next cycle runs for: floor((now - t0) /
//    Ts); the slots in between are skipped and counted) or contiguous (index + 1).
//  * LockstepPacer: back-to-back, optionally no faster than `lockstep_max_speed` x real time and no further
//    ahead of the recorder than its RecordingGate allows; a full ring makes the loop wait (no sample is ever
//    lost). With lockstep_idle = pause it asks its TimeDemandSource before each cycle and stops advancing
//    while nothing needs loop time (after lockstep_idle_tail idle samples), or at once while the source waits
//    for a hand-off.
// The pacers read the clock; the cycle they pace does not.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "xystage_driver/control_law.h"
#include "xystage_driver/loop_config.h"
#include "xystage_driver/loop_timing.h"
#include "xystage_driver/recording_gate.h"

namespace xystage_driver {

/// Where the next cycle runs: what the pacer tells the loop before each cycle.
struct CycleSlot {
  std::uint32_t flags = 0;    ///< or-ed into the sample's flags (kDeadlineMissed after a late cycle)
  std::uint64_t skipped = 0;  ///< grid slots to skip before this cycle (its index = the next one + skipped)
};

/// Whether the loop needs its next sample (the loop's law, its requests, ~advance): what a pausing lockstep
/// pacer asks before each cycle.
class TimeDemandSource {
 public:
  virtual ~TimeDemandSource() = default;
  /// The loop thread only; real-time safe.
  virtual TimeDemand demand(std::uint64_t next_index) noexcept = 0;
};

/// The clock a RealtimePacer reads and sleeps on; the system clock by default, a fake one in tests.
class PacerClock {
 public:
  virtual ~PacerClock() = default;
  /// ns, monotonic. Real-time safe.
  virtual std::int64_t now() const noexcept = 0;
  /// Returns no earlier than `deadline_ns`, with the wake time (ns). Real-time safe.
  virtual std::int64_t sleepUntil(std::int64_t deadline_ns) const noexcept = 0;
};

/// CLOCK_MONOTONIC and a DeadlineSleeper.
class SystemPacerClock final : public PacerClock {
 public:
  explicit SystemPacerClock(std::int64_t spin_margin_ns) : sleeper_(spin_margin_ns) {}
  std::int64_t now() const noexcept override { return monotonicNanoseconds(); }
  std::int64_t sleepUntil(std::int64_t deadline_ns) const noexcept override { return sleeper_.sleepUntil(deadline_ns); }

 private:
  DeadlineSleeper sleeper_;
};

/// Timing of the real-time pacing (zero in the other pacings).
struct TimingStatistics {
  std::uint64_t cycles = 0;
  double period_mean = 0.0;       ///< s, mean measured period between wake-ups
  double period_jitter = 0.0;     ///< s, standard deviation of the period
  double period_error_max = 0.0;  ///< s, largest |period - Ts|
  double latency_mean = 0.0;      ///< s, mean wake-up latency after the deadline
  double latency_p50 = 0.0, latency_p99 = 0.0, latency_p999 = 0.0, latency_max = 0.0;  ///< s
  double period_error_p50 = 0.0, period_error_p99 = 0.0, period_error_p999 = 0.0;      ///< s, |period - Ts|
  double execution_max = 0.0;  ///< s, longest read-update-write of one cycle
  /// s, wall time minus loop time at the latest cycle: (wake - first deadline) - (index - first index) Ts.
  /// Below one period plus the wake-up latency with on_missed_deadline = skip; grows by Ts per skipped slot
  /// with contiguous.
  double drift = 0.0;
  double drift_max = 0.0;  ///< s, largest drift so far
  bool sched_fifo = false;
  bool memory_locked = false;
  // Hardware-timed pacing (ScanPacer) only:
  bool hardware_timed = false;
  std::uint64_t scans_behind = 0;      ///< scans the latest cycle found waiting besides the one it took
  std::uint64_t scans_behind_max = 0;  ///< largest such backlog so far
  std::uint64_t backlog_events = 0;    ///< cycles that found a backlog (each late cycle)
  bool acquisition_failed = false;     ///< the board's acquisition stopped (overflow): paced by the wall clock since
};

class Pacer {
 public:
  virtual ~Pacer() = default;

  // ---- not real-time safe: on the loop thread, before the first cycle ----
  /// Real-time setup of the calling thread; returns the warnings (what was refused).
  virtual std::vector<std::string> setUpThread() { return {}; }
  /// Before the loop starts: a recorder the pacing must not outrun (lockstep only; the others ignore it).
  virtual void followRecording(std::shared_ptr<const RecordingGate> /*gate*/) {}
  /// Before the loop starts: who says whether the loop needs time (lockstep with lockstep_idle = pause only; the
  /// others ignore it). Must outlive the loop thread.
  virtual void followDemand(TimeDemandSource* /*source*/) {}

  // ---- real-time safe: the loop thread only ----
  virtual void begin(std::uint64_t first_index) noexcept = 0;
  /// Wait until the next cycle may run; `index` is the loop's next index. Returns the flags for its sample
  /// and how many indices to skip first (the cycle then runs index + skipped).
  virtual CycleSlot waitForCycle(std::uint64_t index) noexcept = 0;
  virtual void cycleDone() noexcept {}
  /// The sample ring is full: true after waiting a little (try again), false to drop the sample.
  virtual bool waitOnFullRing() noexcept = 0;

  // ---- any thread ----
  virtual std::uint64_t missedDeadlines() const noexcept { return 0; }
  /// Indices skipped to stay on the wall-clock grid (on_missed_deadline = skip).
  virtual std::uint64_t skippedSamples() const noexcept { return 0; }
  virtual TimingStatistics timing() const { return {}; }
  /// True while the loop does not advance because nothing needs loop time (lockstep_idle = pause).
  virtual bool paused() const noexcept { return false; }
};

class ScanSource;
/// The pacer for `config.pacing`; realtime pacing with a `scan_source` (a hardware-timed device) is paced by it.
std::unique_ptr<Pacer> makePacer(const LoopConfig& config, ScanSource* scan_source = nullptr);

/// What the two real-time pacers (wall clock, board clock) share: the loop thread's real-time setup, a full ring
/// that drops the sample, the count of skipped indices, the longest cycle and the period-error histogram.
class RealtimeThreadPacer : public Pacer {
 public:
  std::vector<std::string> setUpThread() override;
  bool waitOnFullRing() noexcept override { return false; }
  std::uint64_t skippedSamples() const noexcept override { return skipped_.load(std::memory_order_relaxed); }

 protected:
  explicit RealtimeThreadPacer(const LoopConfig& config);
  /// A cycle's read-update-write took `execution` s (loop thread).
  void recordExecution(double execution) noexcept;
  /// The shared fields of timing(): period error p50/p99/p999, execution_max, sched_fifo, memory_locked.
  void fillTiming(TimingStatistics& t) const;

  const LoopConfig config_;
  const std::int64_t period_ns_;
  std::atomic<std::uint64_t> skipped_{0};
  DurationHistogram period_error_histogram_;

 private:
  std::atomic<double> execution_max_{0.0};
  RealtimeSetup setup_;  // written before the first cycle, read afterwards
};

class RealtimePacer final : public RealtimeThreadPacer {
 public:
  /// `clock`: nullptr = the system clock (with config.spin_margin); else it must outlive the pacer.
  explicit RealtimePacer(const LoopConfig& config, const PacerClock* clock = nullptr);
  void begin(std::uint64_t first_index) noexcept override;
  CycleSlot waitForCycle(std::uint64_t index) noexcept override;
  void cycleDone() noexcept override;
  std::uint64_t missedDeadlines() const noexcept override { return missed_.load(std::memory_order_relaxed); }
  TimingStatistics timing() const override;

 private:
  const SystemPacerClock system_clock_;
  const PacerClock& clock_;
  // loop thread
  std::int64_t deadline_ = 0, wake_ = 0, last_wake_ = 0;
  std::int64_t first_deadline_ = 0;
  std::uint64_t first_index_ = 0;
  bool late_ = false;               // the previous cycle missed its deadline
  std::uint64_t pending_skip_ = 0;  // slots the next cycle skips (skip policy)
  double period_sum_ = 0.0, period_sq_sum_ = 0.0;
  std::uint64_t period_count_ = 0;
  // any thread
  std::atomic<std::uint64_t> missed_{0};
  std::atomic<double> period_mean_{0.0}, period_jitter_{0.0}, period_error_max_{0.0};
  std::atomic<double> drift_{0.0}, drift_max_{0.0};
  DurationHistogram latency_histogram_;
};

class LockstepPacer final : public Pacer {
 public:
  explicit LockstepPacer(const LoopConfig& config) : config_(config) {}
  void followRecording(std::shared_ptr<const RecordingGate> gate) override { gate_ = std::move(gate); }
  void followDemand(TimeDemandSource* source) override { demand_ = source; }
  void begin(std::uint64_t first_index) noexcept override;
  CycleSlot waitForCycle(std::uint64_t index) noexcept override;  ///< never skips
  bool waitOnFullRing() noexcept override;
  bool paused() const noexcept override { return paused_.load(std::memory_order_acquire); }
  /// Cycles that waited for the recorder (any thread).
  std::uint64_t recorderWaits() const noexcept { return recorder_waits_.load(std::memory_order_relaxed); }
  /// Times the loop paused for want of demand (any thread).
  std::uint64_t pauses() const noexcept { return pauses_.load(std::memory_order_relaxed); }

 private:
  /// lockstep_idle = pause: returns once sample `index` is needed (busy, or still within the idle tail).
  void waitForDemand(std::uint64_t index) noexcept;

  const LoopConfig config_;
  std::shared_ptr<const RecordingGate> gate_;
  TimeDemandSource* demand_ = nullptr;
  std::int64_t start_ns_ = 0;
  std::uint64_t first_index_ = 0;
  std::uint32_t idle_samples_ = 0;  // idle samples run since the last busy one (loop thread)
  std::atomic<bool> paused_{false};
  std::atomic<std::uint64_t> recorder_waits_{0}, pauses_{0};
};

}  // namespace xystage_driver
