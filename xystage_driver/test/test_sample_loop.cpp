// Tier-1 tests of the threaded SampleLoop: lockstep and real-time pacing, the lossless (lockstep) and
// lossy-but-reported (real time) sample hand-off, blocking attach/detach, deadline misses, configuration.
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "loop_test_doubles.h"
#include "xystage_driver/fault_injecting_device.h"
#include "xystage_driver/sample_loop.h"
#include "xystage_driver/simulated_stage.h"

using namespace xystage_driver;
using namespace loop_test;

TEST(SampleLoop, StopRampAlsoLeavesTheSafeStateOutputAtRestInLockstep) {
  ScriptedDevice device;
  device.open(nullptr);
  LoopConfig config;
  config.pacing = Pacing::kLockstep;
  config.initial_voltage = {4.0, 6.0};
  config.stop_ramp_time = 0.005;  // 100 samples
  device.frozen = true;
  device.position[0] = NAN;  // set before the loop thread starts: the safe state from sample 0 holds 4 V / 6 V ...
  SampleLoop loop(device, config);
  loop.requestSamples(2000);  // nothing else asks for loop time (lockstep_idle pause)
  ASSERT_TRUE(loop.start(nullptr));
  ASSERT_TRUE(loop.waitForSamples(2000, 30.0));
  EXPECT_TRUE(loop.statistics().fault_flags & fault::kSafeState);
  loop.stop();
  // ... until the stop ramp takes the output to 0 V: a stopped driver leaves no voltage on the PZTs.
  const std::size_t n = device.written.size();
  ASSERT_GT(n, 100u);
  EXPECT_NEAR(device.written[n - 101][1], 6.0, 1e-12);
  EXPECT_NEAR(device.written[n - 51][1], 3.0, 1e-12);
  EXPECT_NEAR(device.written[n - 1][0], 0.0, 1e-12);
  EXPECT_NEAR(device.written[n - 1][1], 0.0, 1e-12);
}

TEST(SampleLoop, StopRampSteeperThanTheSlewLimitOrOutsideTheVoltageRangeIsRefused) {
  ScriptedDevice device;
  LoopConfig config = LoopConfig{};
  config.stop_ramp_time = 1e-4;  // 10 V in 0.1 ms: 1e5 V/s, above the 2e4 V/s slew limit
  try {
    SampleLoop loop(device, config);
    FAIL() << "a ramp faster than the slew limit was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("slew_rate"), std::string::npos) << e.what();
  }
  config.stop_ramp_time = 0.5;
  config.rest_voltage = {0.0, 12.0};
  EXPECT_THROW(SampleLoop(device, config), std::invalid_argument);
  config.rest_voltage = {0.0, 0.0};
  config.stop_ramp_time = -1.0;
  EXPECT_THROW(SampleLoop(device, config), std::invalid_argument);
}

TEST(SampleLoop, LockstepWaitsForASlowObserverInsteadOfDroppingSamples) {
  SimulatedStage stage(SimulatorConfig{});
  stage.open(nullptr);
  LoopConfig config;
  config.pacing = Pacing::kLockstep;
  config.ring_capacity = 256;
  SampleLoop loop(stage, config);
  CollectingObserver observer;
  observer.sleep_first_call_s = 0.05;
  loop.addSampleObserver(&observer);
  loop.requestSamples(50000);
  ASSERT_TRUE(loop.start(nullptr));
  ASSERT_TRUE(loop.waitForSamples(50000, 30.0));
  loop.stop();
  const std::uint64_t run = loop.statistics().samples;
  EXPECT_EQ(observer.received.size(), run);
  EXPECT_EQ(observer.gaps, 0u);
  EXPECT_EQ(loop.statistics().lost_samples, 0u);
}

TEST(SampleLoop, RealtimeCountsLostSamplesAndTheObserverSeesTheGap) {
  SimulatedStage stage(SimulatorConfig{});
  stage.open(nullptr);
  LoopConfig config;
  config.pacing = Pacing::kRealtime;
  config.ring_capacity = 64;
  config.realtime_priority = false;
  config.lock_memory = false;
  SampleLoop loop(stage, config);
  CollectingObserver observer;
  observer.sleep_first_call_s = 0.1;  // 2000 samples' worth: the 64-sample ring must overflow
  loop.addSampleObserver(&observer);
  ASSERT_TRUE(loop.start(nullptr));
  ASSERT_TRUE(loop.waitForSamples(6000, 30.0));
  loop.stop();
  const LoopStatistics stats = loop.statistics();
  EXPECT_GT(stats.lost_samples, 0u);
  EXPECT_EQ(observer.lost, stats.lost_samples) << "every loss is reported to the observer";
  EXPECT_EQ(observer.gaps, 0u) << "indices are contiguous apart from the reported losses and skips";
  EXPECT_EQ(observer.skipped, stats.skipped_samples) << "every skip is reported to the observer";
  EXPECT_EQ(observer.received.size() + stats.lost_samples + stats.skipped_samples, stats.samples);
  EXPECT_GT(loop.timing().cycles, 0u);
}

TEST(SampleLoop, LockstepOpenLoopRunIsSampleExactAcrossRuns) {
  auto run = [](std::uint64_t seed) {
    const auto stage = seededStage(seed);
    LoopConfig config;
    config.pacing = Pacing::kLockstep;
    config.initial_voltage = {4.0, 6.0};
    SampleLoop loop(*stage, config);
    CollectingObserver observer;
    loop.addSampleObserver(&observer);
    loop.requestSamples(30000);
    loop.start(nullptr);
    loop.waitForSamples(30000, 30.0);
    loop.stop();
    observer.received.resize(30000);
    std::vector<double> trace;
    for (const Sample& s : observer.received) trace.push_back(s.position[kAxisY]);
    return trace;
  };
  EXPECT_EQ(run(21), run(21));
  EXPECT_NE(run(21), run(22));
}

TEST(SampleLoop, ThreadedAttachReturnsAfterStartingAndDetachAfterTheLastUpdate) {
  SimulatedStage stage(SimulatorConfig{});
  stage.open(nullptr);
  LoopConfig config;
  config.pacing = Pacing::kLockstep;
  config.lockstep_max_speed = 2.0;
  SampleLoop loop(stage, config);
  ASSERT_TRUE(loop.start(nullptr));
  RecordingLaw law;
  std::string why;
  ASSERT_TRUE(loop.attachController(&law, &why)) << why;
  EXPECT_EQ(law.starts, 1) << "attach blocks until the loop thread called starting()";
  ASSERT_TRUE(loop.waitForSamples(law.start_index + 2000, 30.0));
  loop.detachController(&law);
  EXPECT_EQ(law.stops, 1);
  const int updates = law.updates;
  EXPECT_GT(updates, 1000);
  const std::uint64_t now = loop.statistics().samples;
  loop.requestSamples(1000);  // no law asks for time any more
  ASSERT_TRUE(loop.waitForSamples(now + 1000, 30.0));
  EXPECT_EQ(law.updates, updates) << "no update after detach returned";
  loop.stop();
  EXPECT_FALSE(loop.attachController(&law, &why));
  EXPECT_NE(why.find("not running"), std::string::npos) << why;
}

TEST(SampleLoop, InjectedOverrunIsCountedAsMissedDeadlinesAndFlaggedOnTheSamples) {
  // Given real-time pacing, When every cycle of 100 loop samples busy-waits 120 us (> 2 periods), Then each of
  // them ends after its next deadline: at least 100 misses, skipped periods not run in a burst, and the
  // samples after a late cycle carry DEADLINE_MISSED. (A logical consequence, not a timing limit.)
  // With on_missed_deadline = skip each overrun also skips >= 1 index (the wall-clock grid), reported on the
  // next sample (SAMPLES_SKIPPED, skipped_before) and not as a loss; with contiguous no index is skipped.
  for (MissedDeadlinePolicy policy : {MissedDeadlinePolicy::kSkip, MissedDeadlinePolicy::kContiguous}) {
    SCOPED_TRACE(missedDeadlinePolicyName(policy));
    SimulatedStage simulator(SimulatorConfig{});
    simulator.open(nullptr);
    FaultInjectingDevice stage(simulator, kTs);  // as the driver builds the simulator backend
    LoopConfig config;
    config.pacing = Pacing::kRealtime;
    config.realtime_priority = false;
    config.lock_memory = false;
    config.on_missed_deadline = policy;
    SampleLoop loop(stage, config);
    CollectingObserver observer;
    loop.addSampleObserver(&observer);
    ASSERT_TRUE(loop.start(nullptr));
    ASSERT_TRUE(loop.waitForSamples(200, 30.0));
    std::string why;
    ASSERT_TRUE(stage.injectFault({FaultKind::kLoopOverrun, 0, 120e-6, 100}, &why)) << why;
    // Wait for cycles run, not indices (with skip the index runs ahead of the cycles).
    const std::uint64_t injected_at = loop.timing().cycles;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (loop.timing().cycles < injected_at + 400 && std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ASSERT_GE(loop.timing().cycles, injected_at + 400);
    loop.stop();
    const LoopStatistics stats = loop.statistics();
    EXPECT_GE(stats.missed_deadlines, 100u);
    std::uint64_t flagged = 0, skip_flags = 0, skip_flag_mismatch = 0;
    for (const Sample& s : observer.received) {
      flagged += (s.flags & fault::kDeadlineMissed) ? 1 : 0;
      skip_flags += (s.flags & fault::kSamplesSkipped) ? 1 : 0;
      skip_flag_mismatch += ((s.flags & fault::kSamplesSkipped) != 0) != (s.skipped_before > 0) ? 1 : 0;
    }
    // contiguous: each of the 100 overrun cycles is late; skip: the 100 loop samples of the overrun are its late
    // cycles plus their skipped slots (below)
    EXPECT_GE(flagged + (policy == MissedDeadlinePolicy::kSkip ? stats.skipped_samples : 0u), 100u);
    EXPECT_EQ(observer.gaps, 0u) << "every index jump is a reported skip or loss";
    EXPECT_EQ(skip_flag_mismatch, 0u) << "SAMPLES_SKIPPED is set exactly on the samples after a skip";
    EXPECT_EQ(observer.skipped, stats.skipped_samples);
    if (policy == MissedDeadlinePolicy::kSkip) {
      // The overrun lasts 100 loop samples, and skipped slots are loop samples too (Device::elapse): each late
      // cycle takes its own index and at least one skipped slot, so the 100 indices are covered by the cycles
      // (one SAMPLES_SKIPPED flag after each) and their skips together, a few either way at the window's ends.
      EXPECT_GE(skip_flags, 1u);
      EXPECT_GE(flagged, skip_flags) << "a skip follows a late cycle";
      EXPECT_GE(stats.skipped_samples, skip_flags) << "each 120 us cycle lets at least one whole period pass";
      EXPECT_GE(stats.skipped_samples + skip_flags, 95u);
      EXPECT_LE(stats.skipped_samples, stats.missed_deadlines) << "a skipped slot is a missed deadline";
    } else {
      EXPECT_EQ(stats.skipped_samples, 0u);
      EXPECT_EQ(skip_flags, 0u);
    }
    EXPECT_EQ(observer.received.size() + stats.lost_samples + stats.skipped_samples, stats.samples);
    EXPECT_GE(loop.timing().execution_max, 120e-6);
  }
}

TEST(SampleLoop, RejectsBadConfigurationAndClosedDevice) {
  ScriptedDevice device;
  LoopConfig config = LoopConfig{};
  config.sample_period = -1.0;
  EXPECT_THROW(SampleLoop(device, config), std::invalid_argument);
  SampleLoop loop(device, LoopConfig{});
  std::string why;
  EXPECT_FALSE(loop.start(&why));
  EXPECT_NE(why.find("not open"), std::string::npos) << why;
  RecordingLaw law;
  EXPECT_FALSE(loop.attachController(&law, &why));
}

TEST(SampleLoop, APausingLockstepLoopRunsOnlyTheSamplesSomethingAsksFor) {
  // Given lockstep_idle pause with a tail of 10 and no law, When the loop starts, Then it runs the 10 idle samples
  // and pauses; When 500 samples are asked for, Then exactly 500 + the tail run; When an open-loop command arrives,
  // Then the sample that follows it + the tail run; When a law that is always busy attaches, Then it runs on until
  // detached, and then the tail only.
  SimulatedStage stage(SimulatorConfig{});
  stage.open(nullptr);
  LoopConfig config;
  config.pacing = Pacing::kLockstep;
  config.lockstep_idle = LockstepIdle::kPause;
  config.lockstep_idle_tail = 10;
  SampleLoop loop(stage, config);
  const auto settled = [&loop] {
    std::uint64_t before = loop.statistics().samples;
    for (;;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      const std::uint64_t now = loop.statistics().samples;
      if (now == before && loop.paused()) return now;
      before = now;
    }
  };
  ASSERT_TRUE(loop.start(nullptr));
  EXPECT_EQ(settled(), 10u);
  loop.requestSamples(500);
  EXPECT_EQ(settled(), 520u);
  ASSERT_TRUE(loop.setVoltageCommand({1.0, 2.0}));
  EXPECT_EQ(settled(), 531u);
  EXPECT_NEAR(loop.latestSample().command[1], 2.0, 1e-12);
  RecordingLaw law;  // says nothing about demand: busy
  std::string why;
  ASSERT_TRUE(loop.attachController(&law, &why)) << why;
  ASSERT_TRUE(loop.waitForSamples(5000, 30.0));
  EXPECT_FALSE(loop.paused());
  loop.detachController(&law);
  const std::uint64_t detached = law.stop_index + 1;  // the sample that served the detach ran
  EXPECT_EQ(settled(), detached + 10);
  loop.stop();
}
