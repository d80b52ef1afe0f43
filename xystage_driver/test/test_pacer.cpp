// Tier-1 tests of the pacers on a fake clock: what a late cycle does to the next index (on_missed_deadline skip
// vs contiguous), the miss and skip counts, the flags of the next sample, the drift of loop time from wall
// time; and the sample hand-off's treatment of skipped indices (runs split, a dropped sample's skip kept).
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "loop_test_doubles.h"
#include "xystage_driver/pacer.h"
#include "xystage_driver/sample_drain.h"

using namespace xystage_driver;
using namespace loop_test;

namespace {
constexpr double kPeriod = 5e-5;        // s
constexpr double kDriftTol = 1e-9;      // s: the fake clock counts whole ns; periods are exact in ns
constexpr std::int64_t kStart = 1'000'000'000;  // ns, the fake clock's time at begin()

/// Time stands still until a test (cycle duration) or a sleep (to the deadline) moves it.
class FakeClock final : public PacerClock {
 public:
  std::int64_t now() const noexcept override { return now_; }
  std::int64_t sleepUntil(std::int64_t deadline_ns) const noexcept override {
    if (now_ < deadline_ns) now_ = deadline_ns;
    return now_;
  }
  void advance(double periods) { now_ += std::llround(periods * kPeriod * 1e9); }
  mutable std::int64_t now_ = kStart;
};

LoopConfig realtimeConfig(MissedDeadlinePolicy policy) {
  LoopConfig c;
  c.pacing = Pacing::kRealtime;
  c.sample_period = kPeriod;
  c.on_missed_deadline = policy;
  return c;
}

/// What the loop thread does with a pacer, without a LoopCore: the index it runs and the slot it got.
struct PacedRun {
  PacedRun(RealtimePacer& p, FakeClock& c) : pacer(p), clock(c) { pacer.begin(0); }
  /// One cycle that takes `periods` sample periods of wall time; returns its slot (index in `index`).
  CycleSlot cycle(double periods) {
    const CycleSlot slot = pacer.waitForCycle(next);
    index = next + slot.skipped;
    wake = clock.now();
    clock.advance(periods);
    pacer.cycleDone();
    next = index + 1;
    return slot;
  }
  RealtimePacer& pacer;
  FakeClock& clock;
  std::uint64_t next = 0, index = 0;
  std::int64_t wake = 0;
};

/// ns of the grid deadline of slot k (index 0 runs one period after begin()).
std::int64_t gridDeadline(std::uint64_t k) {
  return kStart + static_cast<std::int64_t>(k + 1) * std::llround(kPeriod * 1e9);
}
}  // namespace

TEST(RealtimePacer, SkipPolicyPutsTheCycleAfterALateOneOnTheWallClockGrid) {
  // Given skip pacing and 10 on-time cycles, When cycle 10 takes 3.5 periods (it ends half a period after slot
  // 13's deadline), Then the next cycle runs at once for slot 13: the index advances by 3, slots 11 and 12 are
  // skipped (2), three deadlines were missed (11, 12 and 13's, met 0.5 Ts late), the sample says so, and loop
  // time trails wall time by the half period of lateness only.
  FakeClock clock;
  RealtimePacer pacer(realtimeConfig(MissedDeadlinePolicy::kSkip), &clock);
  PacedRun run(pacer, clock);
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(run.cycle(0.2).flags, 0u);
    EXPECT_EQ(run.index, static_cast<std::uint64_t>(k));
    EXPECT_EQ(run.wake, gridDeadline(run.index)) << "on-time cycles wake at their deadline";
  }
  run.cycle(3.5);
  ASSERT_EQ(run.index, 10u);

  const CycleSlot after = run.cycle(0.2);
  EXPECT_EQ(after.skipped, 2u);
  EXPECT_EQ(run.index, 13u) << "the grid slot of the wake time";
  EXPECT_EQ(after.flags, fault::kDeadlineMissed);
  EXPECT_EQ(pacer.skippedSamples(), 2u);
  EXPECT_EQ(pacer.missedDeadlines(), 3u);
  EXPECT_EQ(run.wake, gridDeadline(13) + std::llround(0.5 * kPeriod * 1e9)) << "run at once, not waited for";
  EXPECT_NEAR(pacer.timing().drift, 0.5 * kPeriod, kDriftTol);

  // Then the loop is back on its deadlines: the next cycle is slot 14, on time, no flag, no drift.
  const CycleSlot next = run.cycle(0.2);
  EXPECT_EQ(next.skipped, 0u);
  EXPECT_EQ(next.flags, 0u);
  EXPECT_EQ(run.index, 14u);
  EXPECT_EQ(run.wake, gridDeadline(14));
  EXPECT_NEAR(pacer.timing().drift, 0.0, kDriftTol);
}

TEST(RealtimePacer, ContiguousPolicyKeepsTheIndexAndFallsBehindWallTime) {
  // Given the same late cycle with contiguous pacing, Then the next index is 11 (no skip), the same three
  // deadlines are missed, and loop time trails wall time by 2.5 periods, for good (two whole periods lost).
  FakeClock clock;
  RealtimePacer pacer(realtimeConfig(MissedDeadlinePolicy::kContiguous), &clock);
  PacedRun run(pacer, clock);
  for (int k = 0; k < 10; ++k) run.cycle(0.2);
  run.cycle(3.5);
  const CycleSlot after = run.cycle(0.2);
  EXPECT_EQ(after.skipped, 0u);
  EXPECT_EQ(run.index, 11u);
  EXPECT_EQ(after.flags, fault::kDeadlineMissed);
  EXPECT_EQ(pacer.skippedSamples(), 0u);
  EXPECT_EQ(pacer.missedDeadlines(), 3u);
  EXPECT_NEAR(pacer.timing().drift, 2.5 * kPeriod, kDriftTol);
  run.cycle(0.2);
  EXPECT_EQ(run.index, 12u);
  EXPECT_NEAR(pacer.timing().drift, 2.0 * kPeriod, kDriftTol) << "on time again, two periods behind";
}

TEST(RealtimePacer, ACycleLateByLessThanAPeriodSkipsNothingInEitherPolicy) {
  // Given a cycle of 1.5 periods (it ends before the deadline after next), Then the next cycle runs at once for
  // the next index, flagged DEADLINE_MISSED, one deadline missed, nothing skipped.
  for (MissedDeadlinePolicy policy : {MissedDeadlinePolicy::kSkip, MissedDeadlinePolicy::kContiguous}) {
    FakeClock clock;
    RealtimePacer pacer(realtimeConfig(policy), &clock);
    PacedRun run(pacer, clock);
    for (int k = 0; k < 5; ++k) run.cycle(0.2);
    run.cycle(1.5);
    const CycleSlot after = run.cycle(0.2);
    EXPECT_EQ(after.skipped, 0u) << missedDeadlinePolicyName(policy);
    EXPECT_EQ(run.index, 6u) << missedDeadlinePolicyName(policy);
    EXPECT_EQ(after.flags, fault::kDeadlineMissed) << missedDeadlinePolicyName(policy);
    EXPECT_EQ(pacer.missedDeadlines(), 1u) << missedDeadlinePolicyName(policy);
    EXPECT_NEAR(pacer.timing().drift, 0.5 * kPeriod, kDriftTol) << missedDeadlinePolicyName(policy);
  }
}

TEST(RealtimePacer, RepeatedLateCyclesDriftOnlyWithContiguousIndices) {
  // Given 2000 cycles with a 2.5-period cycle every 100 (20 late cycles, each losing one whole period), Then with
  // skip the drift at the end is 0 and 20 slots were skipped; with contiguous it is 20 periods (1 ms).
  for (MissedDeadlinePolicy policy : {MissedDeadlinePolicy::kSkip, MissedDeadlinePolicy::kContiguous}) {
    FakeClock clock;
    RealtimePacer pacer(realtimeConfig(policy), &clock);
    PacedRun run(pacer, clock);
    for (int k = 0; k < 2000; ++k) run.cycle(k % 100 == 50 ? 2.5 : 0.2);
    const bool skip = policy == MissedDeadlinePolicy::kSkip;
    EXPECT_EQ(pacer.missedDeadlines(), 40u) << missedDeadlinePolicyName(policy);
    EXPECT_EQ(pacer.skippedSamples(), skip ? 20u : 0u) << missedDeadlinePolicyName(policy);
    EXPECT_EQ(run.index, skip ? 2019u : 1999u) << missedDeadlinePolicyName(policy);
    EXPECT_NEAR(pacer.timing().drift, skip ? 0.0 : 20 * kPeriod, kDriftTol) << missedDeadlinePolicyName(policy);
  }
}

TEST(LockstepPacer, NeverSkipsAnIndex) {
  LoopConfig c;
  c.pacing = Pacing::kLockstep;
  LockstepPacer pacer(c);
  pacer.begin(0);
  for (std::uint64_t k = 0; k < 1000; ++k) {
    const CycleSlot slot = pacer.waitForCycle(k);
    ASSERT_EQ(slot.skipped, 0u);
    ASSERT_EQ(slot.flags, 0u);
    pacer.cycleDone();
  }
  EXPECT_EQ(pacer.skippedSamples(), 0u);
}

namespace {
Sample sampleAt(std::uint64_t index, std::uint32_t skipped_before = 0) {
  Sample s;
  s.index = index;
  s.skipped_before = skipped_before;
  s.flags = skipped_before > 0 ? fault::kSamplesSkipped : 0u;
  return s;
}
}  // namespace

TEST(SampleDrain, ASkipEndsARunAndIsNotReportedAsALoss) {
  // Given samples 0, 1, then 4 (2 skipped), 5, When drained, Then the observer gets two contiguous runs, no loss,
  // and the second run's first sample names the skip.
  SampleDrain drain(16, 16);
  CollectingObserver observer;
  drain.addObserver(&observer);
  for (const Sample& s : {sampleAt(0), sampleAt(1), sampleAt(4, 2), sampleAt(5)}) ASSERT_TRUE(drain.push(s));
  drain.drainOnce();
  EXPECT_EQ(observer.calls, 2);
  EXPECT_EQ(observer.lost, 0u);
  EXPECT_EQ(observer.skipped, 2u);
  EXPECT_EQ(observer.gaps, 0u) << "every jump is explained by skipped_before";
  ASSERT_EQ(observer.received.size(), 4u);
  EXPECT_TRUE(observer.received[2].flags & fault::kSamplesSkipped);
}

TEST(SampleDrain, ADroppedSampleHandsItsSkipToTheNextSample) {
  // Given sample 3 (1 skipped after 1) dropped on a full ring, When sample 4 is pushed, Then it reports 1 lost
  // and 1 skipped before it (with the flag), and the observer explains the jump 1 -> 4 completely.
  SampleDrain drain(2, 16);
  CollectingObserver observer;
  drain.addObserver(&observer);
  ASSERT_TRUE(drain.push(sampleAt(0)));
  ASSERT_TRUE(drain.push(sampleAt(1)));
  ASSERT_FALSE(drain.push(sampleAt(3, 1)));
  drain.drop(sampleAt(3, 1));
  drain.drainOnce();
  ASSERT_TRUE(drain.push(sampleAt(4)));
  drain.drainOnce();
  ASSERT_EQ(observer.received.size(), 3u);
  EXPECT_EQ(observer.received[2].skipped_before, 1u);
  EXPECT_TRUE(observer.received[2].flags & fault::kSamplesSkipped);
  EXPECT_EQ(observer.lost, 1u);
  EXPECT_EQ(observer.skipped, 1u);
  EXPECT_EQ(observer.gaps, 0u);
  EXPECT_EQ(drain.lost(), 1u);
}

namespace {
/// A demand a test sets; the pacer asks it before every cycle and counts the questions.
class ScriptedDemand final : public TimeDemandSource {
 public:
  TimeDemand demand(std::uint64_t next_index) noexcept override {
    last_index.store(next_index);
    return value.load();
  }
  std::atomic<TimeDemand> value{TimeDemand::kBusy};
  std::atomic<std::uint64_t> last_index{0};
};

LoopConfig pausingConfig(std::uint32_t tail) {
  LoopConfig c;
  c.pacing = Pacing::kLockstep;
  c.sample_period = kPeriod;
  c.lockstep_idle = LockstepIdle::kPause;
  c.lockstep_idle_tail = tail;
  return c;
}

/// Runs cycles on a thread of its own until `stop`; `ran` counts the cycles the pacer let through.
struct PacedThread {
  explicit PacedThread(LockstepPacer& p) : pacer(p) {
    pacer.begin(0);
    thread = std::thread([this] {
      while (!stop.load()) {
        pacer.waitForCycle(ran.load());
        ran.fetch_add(1);
        pacer.cycleDone();
      }
    });
  }
  ~PacedThread() {
    stop.store(true);
    thread.join();
  }
  /// Wait (wall) until the count stops changing for 50 ms; returns it.
  std::uint64_t settled() {
    std::uint64_t before = ran.load();
    for (;;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      const std::uint64_t now = ran.load();
      if (now == before) return now;
      before = now;
    }
  }
  LockstepPacer& pacer;
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> ran{0};
  std::thread thread;
};
}  // namespace

TEST(LockstepPacer, PauseRunsExactlyTheIdleTailAfterTheLastBusySampleThenWaits) {
  // Given lockstep_idle pause with a tail of 7 and a source that is busy for the first 100 cycles, When it turns
  // idle, Then exactly 7 more cycles run and the pacer pauses (paused() true, no cycle for 50 ms); When the source
  // is busy again, Then cycles run from exactly where it paused.
  ScriptedDemand demand;
  LockstepPacer pacer(pausingConfig(7));
  pacer.followDemand(&demand);
  std::atomic<std::uint64_t> busy_until{100};
  class Counting final : public TimeDemandSource {
   public:
    Counting(ScriptedDemand& d, std::atomic<std::uint64_t>& until) : d_(d), until_(until) {}
    TimeDemand demand(std::uint64_t next) noexcept override {
      return next < until_.load() ? TimeDemand::kBusy : d_.demand(next);
    }
    ScriptedDemand& d_;
    std::atomic<std::uint64_t>& until_;
  } counting(demand, busy_until);
  pacer.followDemand(&counting);
  demand.value.store(TimeDemand::kIdle);
  {
    PacedThread run(pacer);
    EXPECT_EQ(run.settled(), 107u);
    EXPECT_TRUE(pacer.paused());
    EXPECT_EQ(pacer.pauses(), 1u);
    EXPECT_EQ(demand.last_index.load(), 107u) << "it waits before sample 107, asking again";
    busy_until.store(150);  // an explicit request for 43 more samples
    EXPECT_EQ(run.settled(), 157u) << "the 43 asked for, then the tail of 7 again";
    EXPECT_EQ(pacer.pauses(), 2u);
    busy_until.store(1000000);  // let the thread end
  }
}

TEST(LockstepPacer, AWaitForAHandoffPausesAtOnceAndTheRunPolicyIgnoresTheDemand) {
  // Given a tail of 1000 idle samples, When the source waits for a hand-off, Then not one cycle runs (the tail is for
  // idleness, not for a sample that must not run yet).
  ScriptedDemand demand;
  demand.value.store(TimeDemand::kWaitForHandoff);
  LockstepPacer waiting(pausingConfig(1000));
  waiting.followDemand(&demand);
  {
    PacedThread run(waiting);
    EXPECT_EQ(run.settled(), 0u);
    EXPECT_TRUE(waiting.paused());
    demand.value.store(TimeDemand::kBusy);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    EXPECT_GT(run.ran.load(), 0u);
    EXPECT_FALSE(waiting.paused());
  }
  // lockstep_idle run: today's free-running loop, whatever the source says.
  LoopConfig run_config = pausingConfig(0);
  run_config.lockstep_idle = LockstepIdle::kRun;
  LockstepPacer running(run_config);
  demand.value.store(TimeDemand::kWaitForHandoff);
  running.followDemand(&demand);
  running.begin(0);
  for (std::uint64_t k = 0; k < 500; ++k) running.waitForCycle(k);
  EXPECT_FALSE(running.paused());
  EXPECT_EQ(running.pauses(), 0u);
}

TEST(LockstepIdle, NamesParseAndABadOneIsRefusedByName) {
  EXPECT_EQ(parseLockstepIdle("pause"), LockstepIdle::kPause);
  EXPECT_EQ(parseLockstepIdle("run"), LockstepIdle::kRun);
  EXPECT_STREQ(lockstepIdleName(LockstepIdle::kRun), "run");
  try {
    parseLockstepIdle("sleep");
    FAIL() << "'sleep' was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'sleep'"), std::string::npos) << e.what();
  }
  LoopConfig c;
  c.lockstep_idle_tail = 200001;
  EXPECT_THROW(c.validate(), std::invalid_argument);
}
