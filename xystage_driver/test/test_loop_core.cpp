// Tier-1 tests of the loop's cycle (LoopCore) stepped on the test's thread (SteppedLoop): safety layer,
// law hand-off and its request order, the stop ramp, the sample hand-off, determinism, and that the
// real-time path does not allocate.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "loop_test_doubles.h"
#include "xystage_driver/fault_injecting_device.h"
#include "xystage_driver/simulated_stage.h"
#include "xystage_driver/testing/counting_allocator.h"  // defines operator new for this binary
#include "xystage_driver/testing/stepped_loop.h"

using namespace xystage_driver;
using namespace loop_test;

namespace {
LoopConfig manualConfig() {
  return LoopConfig{};
}
}  // namespace

TEST(SteppedLoop, FollowsOpenLoopCommandsWithinVoltageAndSlewLimits) {
  ScriptedDevice device;
  device.open(nullptr);
  LoopConfig config = manualConfig();
  config.safety.slew_rate = 2.0e4;  // 1 V per sample
  SteppedLoop loop(device, config);
  ASSERT_TRUE(loop.start(nullptr));
  CollectingObserver observer;
  loop.addSampleObserver(&observer);
  // Given a 12 V command on X (beyond 10 V), When 15 samples run, Then X ramps by 1 V per sample to 10 V.
  ASSERT_TRUE(loop.setVoltageCommand({12.0, 3.0}));
  EXPECT_EQ(loop.runSamples(15), 15u);
  ASSERT_EQ(device.written.size(), 15u);
  EXPECT_NEAR(device.written[0][0], 1.0, 1e-12);
  EXPECT_NEAR(device.written[2][1], 3.0, 1e-12);
  EXPECT_NEAR(device.written[14][0], 10.0, 1e-12);
  EXPECT_TRUE(observer.received[0].flags & fault::kSlewLimited);
  EXPECT_TRUE(observer.received[14].flags & fault::kSaturatedX);
  EXPECT_FALSE(observer.received[14].flags & fault::kSafeState);
  EXPECT_EQ(loop.safetyCounters().saturated[kAxisX], 15u);
  // A non-finite command is refused before it reaches the loop.
  std::string why;
  EXPECT_FALSE(loop.setVoltageCommand({NAN, 1.0}, &why));
  EXPECT_NE(why.find("finite"), std::string::npos);
  loop.removeSampleObserver(&observer);
}

TEST(SteppedLoop, AttachedLawStartsAtTheNextCycleBumplesslyAndStopsOnDetach) {
  ScriptedDevice device;
  device.open(nullptr);
  LoopConfig config = manualConfig();
  config.initial_voltage = {1.0, 2.0};
  SteppedLoop loop(device, config);
  ASSERT_TRUE(loop.start(nullptr));
  loop.runSamples(5);
  RecordingLaw law;
  std::string why;
  ASSERT_TRUE(loop.attachController(&law, &why)) << why;
  EXPECT_EQ(law.starts, 0);  // a stepped loop: starts with the next cycle, the call does not block
  RecordingLaw other;
  EXPECT_FALSE(loop.attachController(&other, &why));
  loop.runSamples(1);
  EXPECT_EQ(law.starts, 1);
  EXPECT_EQ(law.start_index, 5u);
  EXPECT_NEAR(law.start_command[0], 1.0, 1e-12);
  EXPECT_NEAR(law.start_command[1], 2.0, 1e-12);
  EXPECT_EQ(law.updates, 1);
  // The PI law drives the scripted stage to its reference.
  loop.runSamples(20000);
  EXPECT_NEAR(device.position[0], 10e-6, 1e-9);
  EXPECT_NEAR(device.position[1], 20e-6, 1e-9);
  loop.detachController(&law);
  EXPECT_EQ(law.stops, 1);
  const int updates = law.updates;
  const AxisArray held = device.written.back();
  loop.runSamples(10);
  EXPECT_EQ(law.updates, updates);
  EXPECT_NEAR(device.written.back()[0], held[0], 1e-12) << "detached loop holds the last command";
}

TEST(SteppedLoop, AttachFollowedByAResetBeforeTheNextCycleStillStartsTheLaw) {
  // Regression: the old single-request mailbox let a reset posted after a not-yet-served attach overwrite
  // it; the law never started and every later attach was refused as "another control law is attached".
  ScriptedDevice device;
  device.open(nullptr);
  SteppedLoop loop(device, manualConfig());
  ASSERT_TRUE(loop.start(nullptr));
  loop.runSamples(3);
  RecordingLaw law;
  std::string why;
  ASSERT_TRUE(loop.attachController(&law, &why)) << why;
  std::uint32_t cleared = 0;
  // Given an attach waiting for the next cycle, When a reset is requested before it, Then both are served in
  // the order made: the law starts (at the last cycle's sample, index 2), the reset succeeds (nothing latched).
  EXPECT_TRUE(loop.resetFault(&why, &cleared)) << why;
  EXPECT_EQ(cleared, 0u);
  EXPECT_EQ(law.starts, 1);
  EXPECT_EQ(law.start_index, 2u);
  loop.runSamples(10);
  EXPECT_EQ(law.updates, 10);
  loop.detachController(&law);
  EXPECT_EQ(law.stops, 1);
  RecordingLaw other;
  EXPECT_TRUE(loop.attachController(&other, &why)) << "a later attach is accepted: " << why;
  loop.runSamples(1);
  EXPECT_EQ(other.starts, 1);
  EXPECT_EQ(other.updates, 1);
}

TEST(SteppedLoop, SensorNanPutsTheOutputIntoTheSafeStateUntilAResetSucceeds) {
  ScriptedDevice device;
  device.open(nullptr);
  SteppedLoop loop(device, manualConfig());
  ASSERT_TRUE(loop.start(nullptr));
  RecordingLaw law;
  ASSERT_TRUE(loop.attachController(&law, nullptr));
  loop.runSamples(2000);
  const AxisArray before = device.written.back();
  // Given a NaN sensor, Then the loop latches the safe state, stops the law and holds the output.
  device.frozen = true;
  device.position[1] = NAN;
  loop.runSamples(10);
  EXPECT_EQ(law.stops, 1);
  EXPECT_TRUE(loop.statistics().fault_flags & fault::kSensorNan);
  EXPECT_TRUE(loop.statistics().fault_flags & fault::kSafeState);
  EXPECT_NEAR(device.written.back()[0], before[0], 1e-12);
  EXPECT_NEAR(device.written.back()[1], before[1], 1e-12);
  std::string why;
  std::uint32_t cleared = 0;
  EXPECT_FALSE(loop.resetFault(&why, &cleared)) << "the NaN persists";
  EXPECT_NE(why.find("NaN"), std::string::npos) << why;
  // When the sensor recovers, the reset succeeds, reports the cleared fault and restarts the law.
  device.position[1] = 15e-6;
  device.frozen = false;
  loop.runSamples(1);
  EXPECT_TRUE(loop.statistics().fault_flags & fault::kSafeState) << "latched until reset";
  ASSERT_TRUE(loop.resetFault(&why, &cleared)) << why;
  EXPECT_TRUE(cleared & fault::kSensorNan);
  EXPECT_EQ(law.starts, 2);
  loop.runSamples(10);
  EXPECT_FALSE(loop.statistics().fault_flags & fault::kSafeState);
  EXPECT_EQ(law.updates > 2000, true);
}

TEST(SteppedLoop, SensorOutOfRangeAndStuckSensorAreFaults) {
  {
    ScriptedDevice device;
    device.open(nullptr);
    SteppedLoop loop(device, manualConfig());
    ASSERT_TRUE(loop.start(nullptr));
    device.frozen = true;
    device.position = {50e-6, 1e-6};  // beyond 43 um
    loop.runSamples(1);
    EXPECT_TRUE(loop.statistics().fault_flags & fault::kSensorRange);
  }
  {
    // Given a sensor that stops changing while the command ramps by more than 0.2 V, Then after 400 samples
    // the loop reports a stuck sensor; a constant command with a constant reading is no fault.
    ScriptedDevice device;
    device.open(nullptr);
    SteppedLoop loop(device, manualConfig());
    ASSERT_TRUE(loop.start(nullptr));
    device.frozen = true;
    device.position = {5e-6, 5e-6};
    loop.setVoltageCommand({1.0, 1.0});
    loop.runSamples(1000);
    EXPECT_FALSE(loop.statistics().fault_flags & fault::kSensorStuck) << "constant command: not stuck";
    for (int k = 0; k < 400 && !(loop.statistics().fault_flags & fault::kSensorStuck); ++k) {
      loop.setVoltageCommand({1.0 + 0.01 * k, 1.0});
      loop.runSamples(1);
    }
    EXPECT_TRUE(loop.statistics().fault_flags & fault::kSensorStuck);
  }
}

TEST(SteppedLoop, NonFiniteLawOutputAndInjectedStallAreControllerStalls) {
  ScriptedDevice scripted;
  scripted.open(nullptr);
  ScriptedDevice& device = scripted;
  FaultInjectingDevice injecting(scripted, kTs);  // stalls are injected around the device, as on the simulator
  SteppedLoop loop(injecting, manualConfig());
  ASSERT_TRUE(loop.start(nullptr));
  RecordingLaw law;
  ASSERT_TRUE(loop.attachController(&law, nullptr));
  loop.runSamples(100);
  law.output_nan = true;
  loop.runSamples(1);
  EXPECT_TRUE(loop.statistics().fault_flags & fault::kControllerStalled);
  EXPECT_TRUE(std::isfinite(device.written.back()[0]));
  law.output_nan = false;
  std::uint32_t cleared = 0;
  ASSERT_TRUE(loop.resetFault(nullptr, &cleared));
  EXPECT_TRUE(cleared & fault::kControllerStalled);
  // Injected stall: refused reset while it lasts, recoverable after it expires (50 samples) or is cleared.
  std::string why;
  ASSERT_TRUE(loop.injectFault({FaultKind::kControllerStall, 0, 0.0, 50}, &why)) << why;
  loop.runSamples(10);
  EXPECT_TRUE(loop.statistics().fault_flags & fault::kSafeState);
  EXPECT_FALSE(loop.resetFault(&why, &cleared));
  EXPECT_NE(why.find("stall"), std::string::npos) << why;
  loop.runSamples(50);
  EXPECT_TRUE(loop.resetFault(&why, &cleared)) << why;
  EXPECT_TRUE(cleared & fault::kControllerStalled);
  ASSERT_TRUE(loop.injectFault({FaultKind::kControllerStall, 0, 0.0, 0}, &why)) << why;
  loop.runSamples(10);
  EXPECT_FALSE(loop.resetFault(&why, &cleared)) << "until cleared";
  ASSERT_TRUE(loop.injectFault({FaultKind::kNone, 0, 0.0, 0}, &why));
  loop.runSamples(1);
  EXPECT_TRUE(loop.resetFault(&why, &cleared)) << why;
  // A sensor fault is forwarded to the device; one without fault injection refuses it with a reason.
  EXPECT_FALSE(loop.injectFault({FaultKind::kSensorNan, 0, 0.0, 0}, &why));
  EXPECT_NE(why.find("scripted"), std::string::npos) << why;
}

TEST(SteppedLoop, StopRampsTheOutputToRestWithTheLawDetachedAndRecordsTheRamp) {
  ScriptedDevice device;
  device.open(nullptr);
  LoopConfig config = manualConfig();
  config.stop_ramp_time = 0.01;  // 200 samples
  config.rest_voltage = {0.5, 1.0};
  SteppedLoop loop(device, config);
  CollectingObserver observer;
  loop.addSampleObserver(&observer);
  ASSERT_TRUE(loop.start(nullptr));
  RecordingLaw law;
  ASSERT_TRUE(loop.attachController(&law, nullptr));
  loop.runSamples(20000);  // the PI law holds X at 10 um, Y at 20 um: about 2.70 V and 5.41 V
  const AxisArray last = device.written.back();
  ASSERT_GT(last[1], 5.0);
  const std::size_t before = device.written.size();
  const int updates = law.updates;
  // When the loop stops, Then the law is stopped once and no longer updated, and the output goes linearly
  // from the last command to the rest voltage in 200 samples, which the observer receives like any other.
  loop.stop();
  EXPECT_EQ(law.stops, 1);
  EXPECT_EQ(law.updates, updates);
  ASSERT_EQ(device.written.size(), before + 200);
  for (std::size_t k = 0; k < 200; ++k) {
    const double s = (k + 1) / 200.0;
    for (int a = 0; a < kAxisCount; ++a) {
      ASSERT_NEAR(device.written[before + k][a], last[a] + (config.rest_voltage[a] - last[a]) * s, 1e-12)
          << "sample " << k << " axis " << a;
    }
  }
  EXPECT_NEAR(device.written.back()[0], 0.5, 1e-12);
  EXPECT_NEAR(device.written.back()[1], 1.0, 1e-12);
  ASSERT_EQ(observer.received.size(), before + 200);
  EXPECT_EQ(observer.gaps, 0u);
  EXPECT_EQ(observer.received.back().mode[0], ControllerMode::kOff);
  EXPECT_NEAR(observer.received.back().command[1], 1.0, 1e-12);
  loop.stop();  // idempotent: no second ramp
  EXPECT_EQ(device.written.size(), before + 200);
}

TEST(SteppedLoop, SteppedRunDeliversEverySampleInOrderThroughASmallRing) {
  SimulatedStage stage(SimulatorConfig{});
  stage.open(nullptr);
  LoopConfig config = manualConfig();
  config.ring_capacity = 64;
  SteppedLoop loop(stage, config);
  CollectingObserver observer;
  loop.addSampleObserver(&observer);
  ASSERT_TRUE(loop.start(nullptr));
  loop.runSamples(10000);
  ASSERT_EQ(observer.received.size(), 10000u);
  EXPECT_EQ(observer.gaps, 0u);
  EXPECT_EQ(observer.lost, 0u);
  EXPECT_NEAR(observer.received.back().time, 9999 * kTs, 1e-12);
  loop.stop();
}

namespace {
/// Remembers what the loop told it at each update.
class TimingLaw final : public ControlLaw {
 public:
  void starting(const Measurement&, const AxisArray&) noexcept override {}
  void update(const Measurement& m, double period, ControlOutput& out) noexcept override {
    indices.push_back(m.index);
    skipped.push_back(m.skipped);
    periods.push_back(period);
    out.command = {1.0, 1.0};
    out.mode = {ControllerMode::kFeedback, ControllerMode::kFeedback};
  }
  void stopping(const Measurement&) noexcept override {}
  std::vector<std::uint64_t> indices;
  std::vector<std::uint32_t> skipped;
  std::vector<double> periods;
};
}  // namespace

TEST(LoopCore, SkippedSlotsAdvanceTheIndexAndTheLawSeesTheElapsedTime) {
  // Given a law attached, When the pacer asks the core to skip 3 slots before a cycle (the wall-clock grid after
  // a late cycle), Then that sample's index and time jump by 4 periods, it carries SAMPLES_SKIPPED and
  // skipped_before 3 (and the pacer's DEADLINE_MISSED), the law gets period 4 Ts and skipped 3, and the next
  // cycle is back to one period.
  SimulatedStage stage(SimulatorConfig{});
  stage.open(nullptr);
  LoopCore core(stage, manualConfig());
  TimingLaw law;
  LawSlot::Ticket ticket = 0;
  ASSERT_TRUE(core.slot().post(LawSlot::Kind::kAttach, &law, &ticket));
  for (int k = 0; k < 5; ++k) core.cycle();
  const Sample jumped = core.cycle(fault::kDeadlineMissed, 3);
  EXPECT_EQ(jumped.index, 8u);
  EXPECT_NEAR(jumped.time, 8 * kTs, 1e-15);
  EXPECT_EQ(jumped.skipped_before, 3u);
  EXPECT_TRUE(jumped.flags & fault::kSamplesSkipped);
  EXPECT_TRUE(jumped.flags & fault::kDeadlineMissed);
  const Sample next = core.cycle();
  EXPECT_EQ(next.index, 9u);
  EXPECT_EQ(next.skipped_before, 0u);
  EXPECT_FALSE(next.flags & (fault::kSamplesSkipped | fault::kDeadlineMissed));
  EXPECT_EQ(core.samples(), 10u) << "one past the latest index";
  ASSERT_EQ(law.indices.size(), 7u);
  EXPECT_EQ(law.indices[5], 8u);
  EXPECT_EQ(law.skipped[5], 3u);
  EXPECT_NEAR(law.periods[5], 4 * kTs, 1e-15);
  EXPECT_NEAR(law.periods[6], kTs, 1e-15);
  EXPECT_NEAR(law.periods[4], kTs, 1e-15);
  EXPECT_EQ(stage.sampleCount(), 10u) << "the plant lived through the 3 skipped slots too (Device::elapse)";
}

TEST(SteppedLoop, ClosedLoopRunWithTheSameSeedIsSampleExact) {
  // Attachment is sample-exact in a stepped loop (in threaded pacings it depends on when the caller runs).
  auto manual = [](std::uint64_t seed) {
    const auto stage = seededStage(seed);
    SteppedLoop loop(*stage, manualConfig());
    CollectingObserver observer;
    loop.addSampleObserver(&observer);
    RecordingLaw law;
    loop.start(nullptr);
    loop.runSamples(100);
    loop.attachController(&law, nullptr);
    loop.runSamples(10000);
    std::vector<double> trace;
    for (const Sample& s : observer.received) trace.push_back(s.position[kAxisX] + 7.0 * s.command[kAxisY]);
    return trace;
  };
  EXPECT_EQ(manual(11), manual(11));
  EXPECT_NE(manual(11), manual(12));
}

TEST(SteppedLoop, RealTimePathDoesNotAllocate) {
  SimulatedStage stage(SimulatorConfig{});  // every effect on
  stage.open(nullptr);
  SteppedLoop loop(stage, manualConfig());
  CollectingObserver observer;
  loop.start(nullptr);
  RecordingLaw law;
  loop.attachController(&law, nullptr);
  loop.runSamples(100);  // warm-up
  using xystage_driver::testing::g_allocations;
  using xystage_driver::testing::g_count_allocations;
  g_allocations.store(0);
  g_count_allocations = true;
  loop.runSamples(5000);
  loop.core().cycle(fault::kDeadlineMissed, 3);  // a cycle after skipped slots (wall-clock grid)
  loop.runSamples(100);
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0u);
}
