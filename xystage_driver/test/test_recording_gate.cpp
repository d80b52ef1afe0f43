// RecordingGate (the recorder's back-pressure on a lockstep loop) and the LockstepPacer that obeys it: the loop
// waits while it is max_lead ahead of what the recorder wrote, runs on as the recorder catches up, and is never
// held by a recorder that stalled or went away.
#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "xystage_driver/loop_timing.h"
#include "xystage_driver/pacer.h"
#include "xystage_driver/recording_gate.h"

namespace xystage_driver {
namespace {

constexpr std::int64_t kSecond = 1000000000;

TEST(RecordingGate, WithoutARecorderEverySampleMayRun) {
  const RecordingGate gate(100, kSecond);
  EXPECT_TRUE(gate.mayRun(0, 0));
  EXPECT_TRUE(gate.mayRun(1000000, 0));
}

TEST(RecordingGate, HoldsTheLoopAtMaxLeadPastWhatWasWritten) {
  RecordingGate gate(100, kSecond);
  gate.recorded(400, 0);
  EXPECT_TRUE(gate.mayRun(499, 1));
  EXPECT_FALSE(gate.mayRun(500, 1)) << "index 500 is 100 past written_end 400";
  gate.recorded(450, 2);
  EXPECT_TRUE(gate.mayRun(549, 3));
  EXPECT_FALSE(gate.mayRun(550, 3));
}

TEST(RecordingGate, AnOlderProgressReportDoesNotMoveItBack) {
  RecordingGate gate(100, kSecond);
  gate.recorded(400, 0);
  gate.recorded(300, 1);  // a reordered, older message
  EXPECT_TRUE(gate.mayRun(499, 2));
}

TEST(RecordingGate, OpensWhenTheRecorderStopsMakingProgress) {
  RecordingGate gate(100, kSecond);
  gate.recorded(400, 0);
  gate.recorded(400, kSecond / 2);  // the same value again is not progress
  EXPECT_FALSE(gate.mayRun(500, kSecond));
  EXPECT_TRUE(gate.mayRun(500, kSecond + 1)) << "no progress for more than the stall timeout";
}

TEST(RecordingGate, OpensWhenTheRecorderGoesAwayAndFollowsANewOne) {
  RecordingGate gate(100, kSecond);
  gate.recorded(400, 0);
  gate.recorderGone();
  EXPECT_TRUE(gate.mayRun(100000, 1));
  gate.recorded(200, 10 * kSecond);  // a new recorder, behind the old one's mark: the gate keeps the larger mark
  EXPECT_TRUE(gate.mayRun(499, 10 * kSecond));
  EXPECT_FALSE(gate.mayRun(500, 10 * kSecond));
}

TEST(LockstepPacer, WaitsForTheRecorderThenRunsOn) {
  LoopConfig config;
  config.pacing = Pacing::kLockstep;
  LockstepPacer pacer(config);
  auto gate = std::make_shared<RecordingGate>(100, 60 * kSecond);
  gate->recorded(0, monotonicNanoseconds());
  pacer.followRecording(gate);
  pacer.begin(0);
  for (std::uint64_t k = 0; k < 100; ++k) pacer.waitForCycle(k);  // within the lead: no wait
  EXPECT_EQ(pacer.recorderWaits(), 0u);

  std::atomic<bool> done{false};
  std::thread loop([&] {
    pacer.waitForCycle(100);  // 100 past written_end 0: must wait
    done = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(done.load()) << "the loop ran ahead of the recorder";
  gate->recorded(1, monotonicNanoseconds());  // the recorder wrote sample 0
  loop.join();
  EXPECT_TRUE(done.load());
  EXPECT_EQ(pacer.recorderWaits(), 1u);
}

TEST(LockstepPacer, IsNotHeldByARecorderThatStalled) {
  LoopConfig config;
  config.pacing = Pacing::kLockstep;
  LockstepPacer pacer(config);
  auto gate = std::make_shared<RecordingGate>(10, kSecond / 10);  // 0.1 s stall timeout
  gate->recorded(0, monotonicNanoseconds());
  pacer.followRecording(gate);
  pacer.begin(0);
  const std::int64_t before = monotonicNanoseconds();
  pacer.waitForCycle(10);
  const double waited = (monotonicNanoseconds() - before) * 1e-9;
  EXPECT_GE(waited, 0.09) << "it waited for the stall timeout";
  EXPECT_LT(waited, 30.0) << "and then ran on (a generous bound: a loaded machine only makes it later)";
}

}  // namespace
}  // namespace xystage_driver
