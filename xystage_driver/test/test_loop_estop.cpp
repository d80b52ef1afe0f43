// Tier-1 tests of the e-stop input in the loop and of the trigger lines the loop writes: ESTOP latched in the
// sample the input is read asserted (exact index), the output held or ramped to rest, a reset refused while the
// input stays asserted, the trigger lines written before each write() and low in the safe state; lockstep
// (SteppedLoop) and real-time pacing (SampleLoop).
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "loop_test_doubles.h"
#include "xystage_driver/fault_injecting_device.h"
#include "xystage_driver/sample_loop.h"
#include "xystage_driver/simulated_stage.h"
#include "xystage_driver/testing/stepped_loop.h"
#include "xystage_params/config_error.h"

using namespace xystage_driver;
using namespace loop_test;

namespace {
constexpr double kVoltTol = 1e-12;  // V: the held / ramped command is computed, not measured

/// The scripted stage that also records the trigger lines of every write, in write order.
class TriggerRecordingDevice : public ScriptedDevice {
 public:
  void setTriggerOutputs(std::uint32_t lines) noexcept override { pending_ = lines; }
  bool write(const AxisArray& voltage) noexcept override {
    lines.push_back(pending_);
    return ScriptedDevice::write(voltage);
  }
  std::vector<std::uint32_t> lines;

 private:
  std::uint32_t pending_ = 0;
};

/// The recording PI law following a goal that moves X at 10 um/s (so that its output changes in every sample), and
/// raising GOAL_ACTIVE in every sample it runs.
class TriggeringLaw : public RecordingLaw {
 public:
  void update(const Measurement& m, double period, ControlOutput& out) noexcept override {
    reference[0] = 10e-6 + 1e-5 * m.time;
    RecordingLaw::update(m, period, out);
    out.triggers = trigger::kGoalActive;
  }
};

/// A slow integral law (100 /s over 3.7 um/V: far below the simulator's resonance) following a goal that moves X at
/// 10 um/s from 10 um, so that on the simulator its output changes in every sample without saturating.
class SlowFollowingLaw : public ControlLaw {
 public:
  void starting(const Measurement&, const AxisArray& last_command) noexcept override { integral = last_command; }
  void update(const Measurement& m, double period, ControlOutput& out) noexcept override {
    const AxisArray reference{10e-6 + 1e-5 * m.time, 20e-6};
    for (int a = 0; a < kAxisCount; ++a) {
      integral[a] += 100.0 * period * (reference[a] - m.position[a]) / 3.7e-6;
      out.reference[a] = reference[a];
      out.command[a] = integral[a];
      out.mode[a] = ControllerMode::kFeedback;
    }
    out.triggers = trigger::kGoalActive;
  }
  void stopping(const Measurement&) noexcept override {}
  AxisArray integral{};
};

bool changed(const AxisArray& a, const AxisArray& b) {
  return std::abs(a[0] - b[0]) > kVoltTol || std::abs(a[1] - b[1]) > kVoltTol;
}
}  // namespace

TEST(EStop, HoldsTheOutputFromTheSampleTheInputIsAssertedAndRefusesAResetWhileAsserted) {
  TriggerRecordingDevice device;
  device.open(nullptr);
  FaultInjectingDevice injecting(device, kTs);  // the simulator backend's e-stop
  SteppedLoop loop(injecting, LoopConfig{});
  CollectingObserver observer;
  loop.addSampleObserver(&observer);
  ASSERT_TRUE(loop.start(nullptr));
  TriggeringLaw law;
  ASSERT_TRUE(loop.attachController(&law, nullptr));
  constexpr std::uint64_t kAsserted = 500;  // the index of the first reading with the input asserted
  loop.runSamples(kAsserted);
  ASSERT_TRUE(changed(device.written[kAsserted - 1], device.written[kAsserted - 2])) << "the law is still moving";
  // Given a goal whose law moves the output every sample, When the e-stop input is asserted from sample 500 on,
  std::string why;
  ASSERT_TRUE(loop.injectFault({FaultKind::kEStop, 0, 0.0, 0}, &why)) << why;
  loop.runSamples(100);
  // Then sample 500 already writes the held command, latches ESTOP and the safe state, and the law is stopped.
  ASSERT_EQ(observer.received.size(), kAsserted + 100);
  EXPECT_FALSE(observer.received[kAsserted - 1].flags & fault::kEStop);
  EXPECT_TRUE(observer.received[kAsserted].flags & fault::kEStop);
  EXPECT_TRUE(observer.received[kAsserted].flags & fault::kSafeState);
  for (std::uint64_t k = kAsserted; k < kAsserted + 100; ++k) {
    ASSERT_FALSE(changed(device.written[k], device.written[kAsserted - 1])) << "sample " << k;
  }
  EXPECT_EQ(law.updates, static_cast<int>(kAsserted));
  EXPECT_EQ(law.stops, 1);
  // The trigger lines follow the law until the e-stop, then go low in the same sample, on the device and in the
  // samples.
  EXPECT_EQ(device.lines[kAsserted - 1], trigger::kGoalActive);
  EXPECT_EQ(observer.received[kAsserted - 1].triggers, trigger::kGoalActive);
  EXPECT_EQ(device.lines[kAsserted], trigger::kNone);
  EXPECT_EQ(observer.received[kAsserted].triggers, trigger::kNone);
  // A reset is refused while the input stays asserted, and says so.
  std::uint32_t cleared = 0;
  EXPECT_FALSE(loop.resetFault(&why, &cleared));
  EXPECT_NE(why.find("the e-stop input is still asserted"), std::string::npos) << why;
  // When the input is released, ESTOP stays latched until a reset, which then succeeds and restarts the law.
  ASSERT_TRUE(loop.injectFault({FaultKind::kNone, 0, 0.0, 0}, &why)) << why;
  loop.runSamples(10);
  EXPECT_TRUE(loop.statistics().fault_flags & fault::kEStop) << "latched";
  ASSERT_TRUE(loop.resetFault(&why, &cleared)) << why;
  EXPECT_TRUE(cleared & fault::kEStop);
  EXPECT_EQ(law.starts, 2);
  loop.runSamples(10);
  EXPECT_FALSE(loop.statistics().fault_flags & (fault::kEStop | fault::kSafeState));
  EXPECT_EQ(device.lines.back(), trigger::kGoalActive);
}

TEST(EStop, AnInjectedEStopWithADurationReleasesByItself) {
  ScriptedDevice device;
  device.open(nullptr);
  FaultInjectingDevice injecting(device, kTs);
  SteppedLoop loop(injecting, LoopConfig{});
  ASSERT_TRUE(loop.start(nullptr));
  loop.runSamples(10);
  std::string why;
  // Given an e-stop asserted for 50 samples (readings 10..59), Then a reset is refused in sample 59 and
  // accepted after it.
  ASSERT_TRUE(loop.injectFault({FaultKind::kEStop, 0, 0.0, 50}, &why)) << why;
  loop.runSamples(50);
  EXPECT_FALSE(loop.resetFault(&why, nullptr)) << "the last asserted reading was the latest cycle's";
  loop.runSamples(1);
  std::uint32_t cleared = 0;
  EXPECT_TRUE(loop.resetFault(&why, &cleared)) << why;
  EXPECT_TRUE(cleared & fault::kEStop);
}

TEST(EStop, RampActionRampsToRestInTheStopRampTimeAndTheLawRestartsFromRest) {
  TriggerRecordingDevice device;
  device.open(nullptr);
  FaultInjectingDevice injecting(device, kTs);
  LoopConfig config;
  config.stop_ramp_time = 0.01;  // 200 samples
  config.rest_voltage = {0.5, 1.0};
  config.safety.estop_action = EStopAction::kRamp;
  SteppedLoop loop(injecting, config);
  ASSERT_TRUE(loop.start(nullptr));
  RecordingLaw law;
  ASSERT_TRUE(loop.attachController(&law, nullptr));
  loop.runSamples(20000);  // the PI law holds X at 10 um, Y at 20 um: about 2.70 V and 5.41 V
  const AxisArray last = device.written.back();
  ASSERT_GT(last[1], 5.0);
  const std::size_t at = device.written.size();
  std::string why;
  ASSERT_TRUE(loop.injectFault({FaultKind::kEStop, 0, 0.0, 0}, &why)) << why;
  loop.runSamples(300);
  // Then from the asserted sample on the output goes linearly to rest in 200 samples and stays there.
  for (std::size_t k = 0; k < 300; ++k) {
    const double s = std::min(1.0, (k + 1) / 200.0);
    for (int a = 0; a < kAxisCount; ++a) {
      ASSERT_NEAR(device.written[at + k][a], last[a] + (config.rest_voltage[a] - last[a]) * s, kVoltTol)
          << "sample " << k << " axis " << a;
    }
  }
  EXPECT_EQ(law.stops, 1);
  ASSERT_TRUE(loop.injectFault({FaultKind::kNone, 0, 0.0, 0}, &why));
  loop.runSamples(1);
  ASSERT_TRUE(loop.resetFault(&why, nullptr)) << why;
  EXPECT_NEAR(law.start_command[0], 0.5, kVoltTol) << "the law restarts from where the ramp left the output";
  EXPECT_NEAR(law.start_command[1], 1.0, kVoltTol);
  loop.runSamples(1);
  EXPECT_GT(std::abs(device.written.back()[1] - 1.0), 0.0) << "the law commands again";
}

TEST(EStop, RampActionWithoutAStopRampIsRefusedNamingBothParameters) {
  LoopConfig config;
  config.safety.estop_action = EStopAction::kRamp;
  config.stop_ramp_time = 0.0;
  try {
    config.validate();
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("safety.estop_action"), std::string::npos) << what;
    EXPECT_NE(what.find("stop_ramp_time"), std::string::npos) << what;
  }
  EXPECT_THROW(parseEStopAction("halt"), std::invalid_argument);
  EXPECT_EQ(parseEStopAction(estopActionName(EStopAction::kRamp)), EStopAction::kRamp);
  EXPECT_EQ(describeFaultFlags(fault::kEStop | fault::kSafeState), "ESTOP|SAFE_STATE");
}

TEST(EStop, RealtimePacingHoldsTheOutputInTheSampleTheFlagFirstAppears) {
  SimulatedStage simulator(SimulatorConfig{});
  simulator.open(nullptr);
  FaultInjectingDevice stage(simulator, kTs);  // as the driver builds the simulator backend
  LoopConfig config;
  config.pacing = Pacing::kRealtime;
  config.realtime_priority = false;
  config.lock_memory = false;
  SampleLoop loop(stage, config);
  CollectingObserver observer;
  loop.addSampleObserver(&observer);
  ASSERT_TRUE(loop.start(nullptr));
  SlowFollowingLaw law;
  std::string why;
  ASSERT_TRUE(loop.attachController(&law, &why)) << why;
  ASSERT_TRUE(loop.waitForSamples(2000, 30.0));
  // When the e-stop is asserted while the loop runs on the wall clock,
  ASSERT_TRUE(stage.injectFault({FaultKind::kEStop, 0, 0.0, 0}, &why)) << why;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!(loop.statistics().fault_flags & fault::kEStop) && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  // Cycles run, not indices: a loaded machine skips grid slots (the index runs ahead of the cycles).
  const std::uint64_t seen = loop.timing().cycles;
  while (loop.timing().cycles < seen + 300 && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_GE(loop.timing().cycles, seen + 300);
  EXPECT_FALSE(loop.resetFault(&why, nullptr));
  EXPECT_NE(why.find("the e-stop input is still asserted"), std::string::npos) << why;
  loop.stop();
  // Then the first sample flagged ESTOP already holds the previous sample's command, and every later one too.
  std::size_t first = 0;
  while (first < observer.received.size() && !(observer.received[first].flags & fault::kEStop)) ++first;
  ASSERT_GT(first, 2u);
  ASSERT_LT(first + 100, observer.received.size());
  const AxisArray held = observer.received[first - 1].command;
  EXPECT_TRUE(changed(held, observer.received[first - 2].command)) << "the law was moving the output";
  EXPECT_FALSE(observer.received[first - 1].flags & (fault::kSaturatedX | fault::kSaturatedY | fault::kSafeState));
  for (std::size_t k = first; k < first + 100; ++k) {
    ASSERT_FALSE(changed(observer.received[k].command, held)) << "sample index " << observer.received[k].index;
    ASSERT_TRUE(observer.received[k].flags & fault::kSafeState);
  }
}
