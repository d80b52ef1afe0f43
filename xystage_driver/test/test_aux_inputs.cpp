// Tier-1 tests of the auxiliary inputs through the simulator and the loop: the stage reports the detector's
// voltage at its TRUE position, scaled into each input's unit; the loop hands it to the law (Measurement::aux)
// and records it (Sample::aux) in the same sample; with the detector on the real-time path still allocates
// nothing and a run repeats sample for sample.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "loop_test_doubles.h"
#include "xystage_driver/fault_injecting_device.h"
#include "xystage_driver/simulated_stage.h"
#include "xystage_driver/testing/counting_allocator.h"  // defines operator new for this binary
#include "xystage_driver/testing/stepped_loop.h"
#include "xystage_params/config_error.h"

using namespace xystage_driver;
using namespace loop_test;

namespace {
constexpr double kTol = 1e-12;

/// The stage with a noise-free, unfiltered detector over a 1 um grating (contrast 0.8, gain 2 V, offset 0.1 V),
/// wired to "detector" (in mV: scale 1000, offset 5 mV) and to a grounded input.
SimulatorConfig detectorStage() {
  SimulatorConfig c = SimulatorConfig::ideal();
  c.detector.enabled = true;
  c.detector.gain = 2.0;
  c.detector.offset = 0.1;
  c.detector.specimen.contrast = 0.8;
  c.detector.specimen.grating.pitch = 1.0e-6;
  AuxInputParams detector;
  detector.input.name = "detector", detector.input.channel = 2, detector.input.scale = 1000.0;
  detector.input.offset = 5.0, detector.input.unit = "mV";
  AuxInputParams ground;
  ground.input.name = "unused", ground.input.channel = 3, ground.source = "ground", ground.input.offset = -1.0;
  c.aux_inputs = {detector, ground};
  return c;
}

double expectedMillivolts(const SimulatedStage& stage) {
  const AxisArray p = stage.truePosition();
  return 1000.0 * (2.0 * stage.detector()->specimen().at(p[0], p[1]) + 0.1) + 5.0;
}

/// A law that holds a command and records what it was handed.
class AuxRecordingLaw : public ControlLaw {
 public:
  void starting(const Measurement&, const AxisArray&) noexcept override {}
  void update(const Measurement& m, double, ControlOutput& out) noexcept override {
    seen[count % seen.size()] = m.aux;
    ++count;
    out.command = command;
  }
  void stopping(const Measurement&) noexcept override {}
  AxisArray command{4.0, 2.0};
  std::array<AuxArray, 20000> seen{};
  std::size_t count = 0;
};
}  // namespace

TEST(SimulatedAuxInputs, StageReportsTheDetectorAtItsTruePositionInEachInputsUnit) {
  SimulatedStage stage(detectorStage());
  ASSERT_TRUE(stage.open(nullptr));
  const std::vector<AuxInputConfig> inputs = stage.auxInputs();
  ASSERT_EQ(inputs.size(), 2u);
  EXPECT_EQ(inputs[0].name, "detector");
  EXPECT_EQ(inputs[0].unit, "mV");
  EXPECT_EQ(inputs[1].name, "unused");
  // Given a ramp of the X voltage that sweeps the stage over several grating periods,
  int bright = 0, dark = 0;
  for (int k = 0; k < 4000; ++k) {
    DeviceReading r;
    ASSERT_TRUE(stage.read(r));
    // Then each sample reads the field under the true position, scaled: 1000 (2 f + 0.1) + 5 mV; ground = offset.
    EXPECT_NEAR(r.aux[0], expectedMillivolts(stage), 1e-9) << k;
    EXPECT_NEAR(r.aux[1], -1.0, kTol);
    EXPECT_EQ(r.aux[2], 0.0);
    (r.aux[0] > 1000.0 ? bright : dark)++;
    stage.write({k * 1e-3, 0.0});  // 0 .. 4 V: 0 .. 15 um
  }
  EXPECT_GT(bright, 400);
  EXPECT_GT(dark, 400);
}

TEST(SimulatedAuxInputs, DetectorSeesTheTruePositionNotTheMeasuredOne) {
  SimulatedStage stage(detectorStage());
  stage.open(nullptr);
  for (int k = 0; k < 20000; ++k) stage.write({2.4, 0.0});  // settled at 8.9 um: 0.9 of a period, a gap
  DeviceReading before;
  stage.read(before);
  // A sensor jump of half a pitch moves the measured position onto the other level; the detector does not move.
  FaultInjection jump;
  jump.kind = FaultKind::kSensorJump, jump.axis = kAxisX, jump.value = 0.5e-6;
  ASSERT_TRUE(stage.injectFault(jump, nullptr));
  stage.write({2.4, 0.0});
  DeviceReading after;
  stage.read(after);
  EXPECT_NEAR(after.position[kAxisX] - before.position[kAxisX], 0.5e-6, 1e-9);
  EXPECT_NEAR(after.aux[0], 1000.0 * (2.0 * 0.1 + 0.1) + 5.0, 1e-6);  // still the gap's level
  EXPECT_NEAR(after.aux[0], before.aux[0], 1e-6);
}

TEST(SimulatedAuxInputs, SwitchingTheDetectorOnLeavesThePositionNoiseUnchanged) {
  SimulatorConfig with = detectorStage();
  with.noise.enabled = true;
  with.detector.noise_rms = 1e-3;
  SimulatorConfig without = with;
  without.detector.enabled = false;
  without.aux_inputs.clear();
  SimulatedStage a(with), b(without);
  a.open(nullptr), b.open(nullptr);
  for (int k = 0; k < 1000; ++k) {
    DeviceReading ra, rb;
    a.read(ra), b.read(rb);
    EXPECT_EQ(ra.position, rb.position) << k;
    a.write({k * 1e-3, 1.0}), b.write({k * 1e-3, 1.0});
  }
}

TEST(SimulatedAuxInputs, DetectorOnWithoutADetectorSourceIsRefusedNamingBothFields) {
  SimulatorConfig c = detectorStage();
  c.detector.enabled = false;
  try {
    SimulatedStage stage(c);
    FAIL() << "accepted a detector input without a detector";
  } catch (const xystage_params::ConfigError& e) {
    EXPECT_EQ(e.fields(), (std::vector<std::string>{"aux_inputs[0].source", "detector.enabled"}));
  }
}

TEST(SimulatedAuxInputs, UnreadableImageSpecimenRefusesTheStageNamingTheFile) {
  SimulatorConfig c = detectorStage();
  c.detector.specimen.kind = "image";
  c.detector.specimen.image.file = "/nonexistent/specimen.png";
  try {
    SimulatedStage stage(c);
    FAIL() << "accepted a missing PNG";
  } catch (const xystage_params::ConfigError& e) {
    EXPECT_EQ(e.fields(), std::vector<std::string>{"detector.specimen.image.file"});
    EXPECT_NE(std::string(e.what()).find("/nonexistent/specimen.png"), std::string::npos) << e.what();
  }
}

TEST(SteppedLoop, AuxInputsReachTheLawAndTheSampleInTheSameCycle) {
  FaultInjectingDevice device(std::make_unique<SimulatedStage>(detectorStage()), kTs);
  ASSERT_TRUE(device.open(nullptr));
  ASSERT_EQ(device.auxInputs().size(), 2u);  // forwarded by the fault-injecting wrapper
  const auto& stage = static_cast<const SimulatedStage&>(device.inner());
  SteppedLoop loop(device, LoopConfig{});
  CollectingObserver observer;
  loop.addSampleObserver(&observer);
  AuxRecordingLaw law;
  ASSERT_TRUE(loop.start(nullptr));
  loop.runSamples(10);
  ASSERT_TRUE(loop.attachController(&law, nullptr));
  // The law ramps X so that the detector crosses lines.
  std::vector<double> expected;
  for (int k = 0; k < 3000; ++k) {
    law.command = {1.0 + k * 1e-3, 2.0};
    expected.push_back(expectedMillivolts(stage));  // the position the next cycle reads
    loop.runSamples(1);
  }
  ASSERT_GE(law.count, 3000u - 1u);
  ASSERT_GE(observer.received.size(), 3000u);
  const std::size_t first = observer.received.size() - 3000;
  const std::size_t law_first = law.count - 3000;
  for (std::size_t k = 0; k < 3000; ++k) {
    const Sample& s = observer.received[first + k];
    EXPECT_NEAR(s.aux[0], expected[k], 1e-9) << k;
    EXPECT_NEAR(s.aux[1], -1.0, kTol);
    EXPECT_EQ(law.seen[law_first + k][0], s.aux[0]) << k;  // the law saw what was recorded
  }
}

TEST(SteppedLoop, RealTimePathDoesNotAllocateWithTheDetectorOn) {
  SimulatorConfig c = detectorStage();
  c.detector.noise_rms = 1e-3;
  c.detector.bandwidth = 2e3;
  c.detector.specimen.kind = "emitters";
  c.detector.specimen.emitters.positions = {5e-6, 5e-6, 6e-6, 5e-6};
  SimulatedStage stage(c);
  stage.open(nullptr);
  SteppedLoop loop(stage, LoopConfig{});
  loop.start(nullptr);
  AuxRecordingLaw law;
  loop.attachController(&law, nullptr);
  loop.runSamples(100);
  using xystage_driver::testing::g_allocations;
  using xystage_driver::testing::g_count_allocations;
  g_allocations.store(0);
  g_count_allocations = true;
  loop.runSamples(5000);
  loop.core().cycle(fault::kDeadlineMissed, 3);  // skipped slots: the detector's filter advances through them
  loop.runSamples(100);
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0u);
}

TEST(SimulatedAuxInputs, SkippedSlotsAdvanceTheDetectorAsIfTheyHadBeenRead) {
  // Given two stages with a slow (10 Hz: a memory of ~300 samples) noise-free detector, settled in a gap,
  SimulatorConfig c = detectorStage();
  c.detector.bandwidth = 10.0;
  SimulatedStage read_every(c), skipped(c);
  read_every.open(nullptr), skipped.open(nullptr);
  DeviceReading r;
  for (int k = 0; k < 20000; ++k) {  // to 8.9 um, read as the loop does
    read_every.read(r), skipped.read(r);
    read_every.write({2.4, 0.0}), skipped.write({2.4, 0.0});
  }
  read_every.read(r);
  skipped.read(r);
  const double gap = r.aux[0];
  // When both step to 4 V (the fast modes cross onto the line at 9.25 um within a few samples) and one is read
  // every sample while the other lets the 100 slots elapse unread (the loop skipped them),
  read_every.write({4.0, 0.0}), skipped.write({4.0, 0.0});
  for (int k = 0; k < 100; ++k) read_every.read(r), read_every.write({4.0, 0.0});
  skipped.elapse(100);
  // Then the next readings agree: the filter advanced through the skipped slots at their positions.
  DeviceReading a, b;
  read_every.read(a), skipped.read(b);
  EXPECT_NEAR(a.position[kAxisX], b.position[kAxisX], 1e-15);
  EXPECT_LT(gap, 1000.0);             // mV: it started in a gap
  EXPECT_GT(a.aux[0] - gap, 100.0);  // mV: the line was reached and the slow filter is on its way up
  EXPECT_NEAR(a.aux[0], b.aux[0], 1e-9);
}
