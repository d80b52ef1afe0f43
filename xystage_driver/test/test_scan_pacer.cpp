// ScanPacer against a scripted scan source: a backlog of scans becomes skipped indices flagged SCAN_BACKLOG on the
// board's grid, and a failed acquisition falls back to the wall clock with the failure in the statistics.
#include <deque>
#include <string>

#include <gtest/gtest.h>

#include "xystage_driver/loop_timing.h"
#include "xystage_driver/sample.h"
#include "xystage_driver/scan_pacer.h"

using namespace xystage_driver;

namespace {
class ScriptedScans final : public ScanSource {
 public:
  explicit ScriptedScans(std::deque<std::uint64_t> waits) : waits_(std::move(waits)) {}
  bool startScans(std::string*) override {
    ++starts;
    return true;
  }
  std::uint64_t waitForScans() noexcept override {
    if (waits_.empty()) return 0;
    const std::uint64_t n = waits_.front();
    waits_.pop_front();
    return n;
  }
  int starts = 0;

 private:
  std::deque<std::uint64_t> waits_;
};

LoopConfig config() {
  LoopConfig c;
  c.pacing = Pacing::kRealtime;
  c.realtime_priority = false;
  c.lock_memory = false;
  return c;
}
}  // namespace

TEST(ScanPacer, RealtimePacingWithAScanSourceIsPacedByIt) {
  ScriptedScans scans({1});
  EXPECT_NE(dynamic_cast<ScanPacer*>(makePacer(config(), &scans).get()), nullptr);
  EXPECT_NE(dynamic_cast<RealtimePacer*>(makePacer(config()).get()), nullptr);
  LoopConfig lockstep = config();
  lockstep.pacing = Pacing::kLockstep;
  EXPECT_NE(dynamic_cast<LockstepPacer*>(makePacer(lockstep, &scans).get()), nullptr) << "lockstep ignores a board";
}

TEST(ScanPacer, ABacklogRunsTheNewestScanAndSkipsTheOthersOnTheBoardsGrid) {
  // Given scans waiting at five cycles: 1, 1, 4 (the loop was late by three periods), 1, 2.
  ScriptedScans scans({1, 1, 4, 1, 2});
  ScanPacer pacer(config(), scans);
  pacer.begin(0);
  EXPECT_EQ(scans.starts, 1) << "the board starts scanning when the loop begins";
  std::uint64_t index = 0;
  std::uint32_t flags[5];
  std::uint64_t skipped[5];
  for (int i = 0; i < 5; ++i) {
    const CycleSlot slot = pacer.waitForCycle(index);
    flags[i] = slot.flags, skipped[i] = slot.skipped;
    index += 1 + slot.skipped;  // as LoopCore advances
    pacer.cycleDone();
  }
  // Then the late cycles take the newest scan, the older ones are skipped indices flagged SCAN_BACKLOG.
  EXPECT_EQ(skipped[0] + skipped[1] + skipped[3], 0u);
  EXPECT_EQ(flags[0] | flags[1] | flags[3], 0u);
  EXPECT_EQ(skipped[2], 3u);
  EXPECT_EQ(flags[2], fault::kScanBacklog);
  EXPECT_EQ(skipped[4], 1u);
  EXPECT_EQ(index, 9u) << "one index per scan the board took: the loop's index is the scan number";
  const TimingStatistics t = pacer.timing();
  EXPECT_TRUE(t.hardware_timed);
  EXPECT_EQ(t.backlog_events, 2u);
  EXPECT_EQ(t.scans_behind_max, 3u);
  EXPECT_EQ(t.scans_behind, 1u);
  EXPECT_EQ(pacer.skippedSamples(), 4u);
  EXPECT_EQ(pacer.missedDeadlines(), 2u) << "each late cycle";
  EXPECT_FALSE(t.acquisition_failed);
}

TEST(ScanPacer, AFailedAcquisitionFallsBackToTheWallClockAndSaysSo) {
  ScriptedScans scans({1});
  LoopConfig c = config();
  c.sample_period = 1e-3;
  ScanPacer pacer(c, scans);
  pacer.begin(0);
  pacer.waitForCycle(0);
  EXPECT_FALSE(pacer.timing().acquisition_failed);
  // When the source reports no scan (its acquisition stopped), the cycles go on one period apart.
  const std::int64_t t0 = monotonicNanoseconds();
  for (int i = 0; i < 5; ++i) {
    const CycleSlot slot = pacer.waitForCycle(1 + i);
    EXPECT_EQ(slot.skipped, 0u);
  }
  const double elapsed = (monotonicNanoseconds() - t0) * 1e-9;
  EXPECT_GT(elapsed, 3.5e-3) << "paced, not spinning";
  EXPECT_TRUE(pacer.timing().acquisition_failed);
}
