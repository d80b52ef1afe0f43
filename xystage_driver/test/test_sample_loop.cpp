// Tier-1 tests of the sample loop: safety layer, law hand-off, the lossless sample hand-off, determinism,
// and that the real-time path does not allocate.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <new>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_driver/sample_loop.h"
#include "xystage_driver/simulated_stage.h"

using namespace xystage_driver;

// ---- allocation counting (for the no-allocation test) ----
namespace {
std::atomic<bool> g_count_allocations{false};
std::atomic<std::uint64_t> g_allocations{0};
}  // namespace
void* operator new(std::size_t size) {
  if (g_count_allocations.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {
constexpr double kTs = 5e-5;

/// A device whose readings the test scripts and whose writes it records.
class ScriptedDevice : public Device {
 public:
  bool open(std::string*) override { return open_ = true; }
  void close() noexcept override { open_ = false; }
  bool isOpen() const noexcept override { return open_; }
  std::string description() const override { return "scripted"; }
  const DeviceLimits& limits() const noexcept override { return limits_; }
  const AxisCalibration& calibration(int) const noexcept override { return calibration_; }
  bool read(DeviceReading& reading) noexcept override {
    reading.position = position;
    reading.status = 0;
    ++reads;
    return true;
  }
  bool write(const AxisArray& voltage) noexcept override {
    written.push_back(voltage);
    // A stage that follows the voltage with 3.7 um/V unless told to freeze.
    if (!frozen) position = {3.7e-6 * voltage[0], 3.7e-6 * voltage[1]};
    return true;
  }
  AxisArray position{0.0, 0.0};
  bool frozen = false;
  std::vector<AxisArray> written;
  int reads = 0;

 private:
  bool open_ = false;
  DeviceLimits limits_;
  AxisCalibration calibration_;
};

/// Proportional-integral law towards a fixed reference, recording its call sequence.
class RecordingLaw : public ControlLaw {
 public:
  void starting(const Measurement& m, const AxisArray& last_command) noexcept override {
    ++starts;
    start_index = m.index;
    start_command = last_command;
    integral = last_command;
  }
  void update(const Measurement& m, double period, ControlOutput& out) noexcept override {
    ++updates;
    for (int a = 0; a < kAxisCount; ++a) {
      const double e = reference[a] - m.position[a];
      integral[a] += 2000.0 * period * e / 3.7e-6;
      out.reference[a] = reference[a];
      out.command[a] = output_nan ? NAN : integral[a];
      out.mode[a] = ControllerMode::kFeedback;
    }
  }
  void stopping(const Measurement&) noexcept override { ++stops; }
  AxisArray reference{10e-6, 20e-6};
  AxisArray integral{};
  bool output_nan = false;
  int starts = 0, updates = 0, stops = 0;
  std::uint64_t start_index = 0;
  AxisArray start_command{};
};

/// Collects every sample; checks contiguity including reported losses.
class CollectingObserver : public SampleObserver {
 public:
  void onSamples(const Sample* samples, std::size_t count, std::uint64_t lost_before) override {
    if (sleep_first_call_s > 0.0 && calls == 0) std::this_thread::sleep_for(std::chrono::duration<double>(sleep_first_call_s));
    ++calls;
    lost += lost_before;
    for (std::size_t i = 0; i < count; ++i) {
      const std::uint64_t expected = next_index + (i == 0 ? lost_before : 0);
      if (samples[i].index != expected) ++gaps;
      next_index = samples[i].index + 1;
      received.push_back(samples[i]);
    }
  }
  std::vector<Sample> received;
  std::uint64_t next_index = 0, lost = 0, gaps = 0;
  int calls = 0;
  double sleep_first_call_s = 0.0;
};

LoopConfig manualConfig() {
  LoopConfig c;
  c.pacing = Pacing::kManual;
  return c;
}
}  // namespace

TEST(SampleLoop, FollowsOpenLoopCommandsWithinVoltageAndSlewLimits) {
  ScriptedDevice device;
  device.open(nullptr);
  LoopConfig config = manualConfig();
  config.safety.slew_rate = 2.0e4;  // 1 V per sample
  SampleLoop loop(device, config);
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

TEST(SampleLoop, AttachedLawStartsAtTheNextCycleBumplesslyAndStopsOnDetach) {
  ScriptedDevice device;
  device.open(nullptr);
  LoopConfig config = manualConfig();
  config.initial_voltage = {1.0, 2.0};
  SampleLoop loop(device, config);
  ASSERT_TRUE(loop.start(nullptr));
  loop.runSamples(5);
  RecordingLaw law;
  std::string why;
  ASSERT_TRUE(loop.attachController(&law, &why)) << why;
  EXPECT_EQ(law.starts, 0);  // manual pacing: starts with the next cycle, the call does not block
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

TEST(SampleLoop, SensorNanPutsTheOutputIntoTheSafeStateUntilAResetSucceeds) {
  ScriptedDevice device;
  device.open(nullptr);
  SampleLoop loop(device, manualConfig());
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

TEST(SampleLoop, SensorOutOfRangeAndStuckSensorAreFaults) {
  {
    ScriptedDevice device;
    device.open(nullptr);
    SampleLoop loop(device, manualConfig());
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
    SampleLoop loop(device, manualConfig());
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

TEST(SampleLoop, NonFiniteLawOutputAndInjectedStallAreControllerStalls) {
  ScriptedDevice device;
  device.open(nullptr);
  SampleLoop loop(device, manualConfig());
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
  // A sensor fault on a device without fault injection is refused with a reason.
  EXPECT_FALSE(loop.injectFault({FaultKind::kSensorNan, 0, 0.0, 0}, &why));
  EXPECT_NE(why.find("scripted"), std::string::npos) << why;
}

TEST(SampleLoop, StopRampsTheOutputToRestWithTheLawDetachedAndRecordsTheRamp) {
  ScriptedDevice device;
  device.open(nullptr);
  LoopConfig config = manualConfig();
  config.stop_ramp_time = 0.01;  // 200 samples
  config.rest_voltage = {0.5, 1.0};
  SampleLoop loop(device, config);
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
  LoopConfig config = manualConfig();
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

TEST(SampleLoop, ManualRunDeliversEverySampleInOrderThroughASmallRing) {
  SimulatedStage stage(SimulatorConfig{});
  stage.open(nullptr);
  LoopConfig config = manualConfig();
  config.ring_capacity = 64;
  SampleLoop loop(stage, config);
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
  EXPECT_EQ(observer.gaps, 0u) << "indices are contiguous apart from the reported losses";
  EXPECT_EQ(observer.received.size() + stats.lost_samples, stats.samples);
  EXPECT_GT(loop.timing().cycles, 0u);
}

TEST(SampleLoop, ClosedLoopRunWithTheSameSeedIsSampleExact) {
  // Attachment is sample-exact in manual pacing (in threaded pacings it depends on when the caller runs).
  auto manual = [](std::uint64_t seed) {
    SimulatorConfig sim;
    sim.seed = seed;
    SimulatedStage stage(sim);
    stage.open(nullptr);
    SampleLoop loop(stage, manualConfig());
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

TEST(SampleLoop, LockstepOpenLoopRunIsSampleExactAcrossRuns) {
  auto run = [](std::uint64_t seed) {
    SimulatorConfig sim;
    sim.seed = seed;
    SimulatedStage stage(sim);
    stage.open(nullptr);
    LoopConfig config;
    config.pacing = Pacing::kLockstep;
    config.initial_voltage = {4.0, 6.0};
    SampleLoop loop(stage, config);
    CollectingObserver observer;
    loop.addSampleObserver(&observer);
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
  ASSERT_TRUE(loop.waitForSamples(now + 1000, 30.0));
  EXPECT_EQ(law.updates, updates) << "no update after detach returned";
  loop.stop();
  EXPECT_FALSE(loop.attachController(&law, &why));
  EXPECT_NE(why.find("not running"), std::string::npos) << why;
}

TEST(SampleLoop, InjectedOverrunIsCountedAsMissedDeadlinesAndFlaggedOnTheSamples) {
  // Given real-time pacing, When every cycle of 100 samples busy-waits 120 us (> 2 periods), Then each of
  // them ends after its next deadline: at least 100 misses, skipped periods not run in a burst, and the
  // samples after a late cycle carry DEADLINE_MISSED. (A logical consequence, not a timing limit.)
  SimulatedStage stage(SimulatorConfig{});
  stage.open(nullptr);
  LoopConfig config;
  config.pacing = Pacing::kRealtime;
  config.realtime_priority = false;
  config.lock_memory = false;
  SampleLoop loop(stage, config);
  CollectingObserver observer;
  loop.addSampleObserver(&observer);
  ASSERT_TRUE(loop.start(nullptr));
  ASSERT_TRUE(loop.waitForSamples(200, 30.0));
  std::string why;
  ASSERT_TRUE(loop.injectFault({FaultKind::kLoopOverrun, 0, 120e-6, 100}, &why)) << why;
  const std::uint64_t injected_at = loop.statistics().samples;
  ASSERT_TRUE(loop.waitForSamples(injected_at + 400, 30.0));
  loop.stop();
  EXPECT_GE(loop.statistics().missed_deadlines, 100u);
  std::uint64_t flagged = 0;
  for (const Sample& s : observer.received) flagged += (s.flags & fault::kDeadlineMissed) ? 1 : 0;
  EXPECT_GE(flagged, 100u);
  EXPECT_EQ(observer.gaps, 0u) << "skipped deadlines do not skip sample indices";
  EXPECT_GE(loop.timing().execution_max, 120e-6);
}

TEST(SampleLoop, RealTimePathDoesNotAllocate) {
  SimulatedStage stage(SimulatorConfig{});  // every effect on
  stage.open(nullptr);
  SampleLoop loop(stage, manualConfig());
  CollectingObserver observer;
  loop.start(nullptr);
  RecordingLaw law;
  loop.attachController(&law, nullptr);
  loop.runSamples(100);  // warm-up
  g_allocations.store(0);
  g_count_allocations.store(true);
  loop.runSamples(5000);
  g_count_allocations.store(false);
  EXPECT_EQ(g_allocations.load(), 0u);
}

TEST(SampleLoop, RejectsBadConfigurationAndClosedDevice) {
  ScriptedDevice device;
  LoopConfig config = manualConfig();
  config.sample_period = -1.0;
  EXPECT_THROW(SampleLoop(device, config), std::invalid_argument);
  SampleLoop loop(device, manualConfig());
  std::string why;
  EXPECT_FALSE(loop.start(&why));
  EXPECT_NE(why.find("not open"), std::string::npos) << why;
  RecordingLaw law;
  EXPECT_FALSE(loop.attachController(&law, &why));
}
