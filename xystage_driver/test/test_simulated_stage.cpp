// Tier-1 tests of the simulated stage against the paper: Eqs. (37)-(38) (DC gains 3.715 and 3.664 um/V,
// step and frequency responses), Fig. 18's cross-coupling, and the configured non-ideal effects.
#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_driver/plant_effects.h"
#include "xystage_driver/simulated_stage.h"

using namespace xystage_driver;

namespace {
constexpr double kTs = 5e-5;
constexpr double kDegree = M_PI / 180.0;

// One loop cycle as the SampleLoop does it: read the sensor, then write the next voltage.
AxisArray cycle(SimulatedStage& stage, const AxisArray& voltage) {
  DeviceReading reading;
  EXPECT_TRUE(stage.read(reading));
  EXPECT_TRUE(stage.write(voltage));
  return reading.position;
}

std::unique_ptr<SimulatedStage> openStage(const SimulatorConfig& config) {
  auto stage = std::make_unique<SimulatedStage>(config);
  std::string why;
  EXPECT_TRUE(stage->open(&why)) << why;
  return stage;
}

// Closed-form unit-step response of a proper TF with simple poles: y(t) = G(0) + sum_i N(p_i) /
// (p_i D'(p_i)) exp(p_i t), from the paper's coefficients (independent of the state-space code).
double closedFormStep(const TransferFunction& tf, double t) {
  const auto& num = tf.numerator();
  const auto& den = tf.denominator();
  std::vector<double> dden;
  const int n = static_cast<int>(den.size()) - 1;
  for (int i = 0; i < n; ++i) dden.push_back(den[i] * (n - i));
  auto polyval = [](const std::vector<double>& p, std::complex<double> s) {
    std::complex<double> v = 0.0;
    for (double c : p) v = v * s + c;
    return v;
  };
  std::complex<double> y = tf.dcGain();
  for (const auto& p : polynomialRoots(den)) y += polyval(num, p) / (p * polyval(dden, p)) * std::exp(p * t);
  return y.real();
}

// Steady-state response of `axis_out` to a sine of frequency f on `axis_in` (offset 5 V, amplitude 1 V),
// as a complex gain (m/V) from correlating an integer number of periods after settling.
std::complex<double> measureResponse(SimulatedStage& stage, int axis_in, int axis_out, double f) {
  const int per_period = static_cast<int>(std::lround(1.0 / (f * kTs)));
  const int settle = static_cast<int>(std::ceil(1.5 / kTs / per_period)) * per_period;  // > 19 x slowest time constant
  const int measure = std::max(1, static_cast<int>(std::ceil(0.2 / (per_period * kTs)))) * per_period;
  double s = 0.0, c = 0.0;
  for (int k = 0; k < settle + measure; ++k) {
    const double phase = 2.0 * M_PI * f * k * kTs;
    AxisArray u{5.0, 5.0};
    u[axis_in] += std::sin(phase);
    // The reading at sample k reflects inputs up to k - 1: correlate it with the input of sample k.
    const AxisArray y = cycle(stage, u);
    if (k >= settle) {
      s += y[axis_out] * std::sin(phase);
      c += y[axis_out] * std::cos(phase);
    }
  }
  return {2.0 * s / measure, 2.0 * c / measure};
}

// The continuous G(j w) as seen through a ZOH sampled at Ts: half-sample delay and sinc amplitude.
std::complex<double> zohExpected(const TransferFunction& tf, double f) {
  const double wt2 = M_PI * f * kTs;
  return tf.frequencyResponse(f) * std::polar(std::sin(wt2) / wt2, -wt2);
}
}  // namespace

class IdealStage : public ::testing::TestWithParam<int> {};

TEST_P(IdealStage, DcGainIsThePapersWithEffectsOff) {
  // Given every effect and the mismatch off, When 5 V is held for 2 s, Then position / 5 V is Eq. (37)/(38)'s
  // DC gain: 3.715 um/V (X) and 3.664 um/V (Y).
  const int axis = GetParam();
  auto stage_owner = openStage(SimulatorConfig::ideal());
  SimulatedStage& stage = *stage_owner;
  AxisArray y{};
  for (int k = 0; k < 40000; ++k) y = cycle(stage, {5.0, 5.0});
  const double paper = axis == kAxisX ? 3.715e-6 : 3.664e-6;
  EXPECT_NEAR(y[axis] / 5.0, paper, 0.001 * paper);
}

TEST_P(IdealStage, StepResponseMatchesTheClosedFormOfThePapersTransferFunction) {
  const int axis = GetParam();
  auto stage_owner = openStage(SimulatorConfig::ideal());
  SimulatedStage& stage = *stage_owner;
  const TransferFunction paper = paperPlantSi(axis);
  const double final_value = 5.0 * paper.dcGain();
  const std::vector<double> times{1e-4, 5e-4, 1e-3, 2e-3, 5e-3, 2e-2, 0.1, 0.5};
  std::size_t next = 0;
  for (int k = 0; next < times.size(); ++k) {
    const AxisArray y = cycle(stage, {5.0, 5.0});
    // Sample k is read at time k Ts, after the step applied from time 0.
    if (std::abs(k * kTs - times[next]) < 0.5 * kTs) {
      EXPECT_NEAR(y[axis], 5.0 * closedFormStep(paper, times[next]), 0.01 * final_value) << "t = " << times[next];
      ++next;
    }
  }
}

TEST_P(IdealStage, FrequencyResponseMatchesEquations37And38) {
  // Magnitude within 1 % and phase within 1 degree of G(j w) (with the sampling's ZOH delay).
  const int axis = GetParam();
  const TransferFunction paper = paperPlantSi(axis);
  for (double f : {2.0, 10.0, 50.0, 200.0, 500.0, 1000.0}) {
    auto stage_owner = openStage(SimulatorConfig::ideal());
    SimulatedStage& stage = *stage_owner;
    const std::complex<double> measured = measureResponse(stage, axis, axis, f);
    const std::complex<double> expected = zohExpected(paper, f);
    EXPECT_NEAR(std::abs(measured) / std::abs(expected), 1.0, 0.01) << f << " Hz";
    EXPECT_NEAR(std::arg(measured / expected), 0.0, 1.0 * kDegree) << f << " Hz";
  }
}

INSTANTIATE_TEST_SUITE_P(Axes, IdealStage, ::testing::Values(kAxisX, kAxisY),
                         [](const auto& info) { return info.param == kAxisX ? "X" : "Y"; });

TEST(SimulatedStage, CrossCouplingIs50And45DecibelsBelowTheDirectTerms) {
  // Fig. 18: |Gyx| ~ |Gxx| - 50 dB, |Gxy| ~ |Gyy| - 45 dB.
  SimulatorConfig config = SimulatorConfig::ideal();
  config.cross_coupling.enabled = true;
  for (double f : {10.0, 100.0}) {
    auto from_x_owner = openStage(config);
    SimulatedStage& from_x = *from_x_owner;
    const double yx_db = 20.0 * std::log10(std::abs(measureResponse(from_x, kAxisX, kAxisY, f)) /
                                           std::abs(zohExpected(paperPlantSi(kAxisX), f)));
    auto from_y_owner = openStage(config);
    SimulatedStage& from_y = *from_y_owner;
    const double xy_db = 20.0 * std::log10(std::abs(measureResponse(from_y, kAxisY, kAxisX, f)) /
                                           std::abs(zohExpected(paperPlantSi(kAxisY), f)));
    EXPECT_NEAR(yx_db, -50.0, 0.2) << f << " Hz";
    EXPECT_NEAR(xy_db, -45.0, 0.2) << f << " Hz";
  }
}

TEST(SimulatedStage, MismatchMakesTheTruePlantDifferFromTheNominalOne) {
  SimulatorConfig config = SimulatorConfig::ideal();
  config.mismatch.enabled = true;
  config.seed = 7;
  auto stage_owner = openStage(config);
  SimulatedStage& stage = *stage_owner;
  for (int axis : {kAxisX, kAxisY}) {
    const double nominal = paperPlantSi(axis).dcGain();
    const double change = std::abs(stage.truePlant(axis).dcGain() / nominal - 1.0);
    EXPECT_GE(change, 0.015);
    EXPECT_LE(change, 0.03 + 1e-12);
    // The simulated DC gain is the true plant's, not the paper's.
    AxisArray y{};
    for (int k = 0; k < 40000; ++k) y = cycle(stage, {5.0, 5.0});
    EXPECT_NEAR(y[axis] / 5.0, stage.truePlant(axis).dcGain(), 1e-3 * nominal);
    stage.open(nullptr);
  }
}

TEST(SimulatedStage, HysteresisLoopWidthIsTheConfiguredFractionOfTheStroke) {
  // Given only hysteresis (12 %), When a quasi-static staircase 0 -> 10 V -> 0 is applied (0.6 s per level,
  // > 7 time constants of the slowest pole of Eq. (37)), Then the widest vertical gap between the two branches of
  // the displacement loop is 12 % of the displacement stroke.
  SimulatorConfig config = SimulatorConfig::ideal();
  config.hysteresis.enabled = true;
  config.hysteresis.loop_width = 0.12;
  config.mismatch.enabled = true;
  auto stage_owner = openStage(config);
  SimulatedStage& stage = *stage_owner;
  const int levels = 100, hold = static_cast<int>(0.6 / kTs);
  std::vector<AxisArray> up(levels + 1), down(levels + 1);
  auto settle_at = [&](double v) {
    AxisArray y{};
    for (int k = 0; k < hold; ++k) y = cycle(stage, {v, v});
    return y;
  };
  for (int i = 0; i <= levels; ++i) up[i] = settle_at(10.0 * i / levels);
  for (int i = levels; i >= 0; --i) down[i] = settle_at(10.0 * i / levels);
  for (int axis : {kAxisX, kAxisY}) {
    double width = 0.0;
    for (int i = 0; i <= levels; ++i) width = std::max(width, down[i][axis] - up[i][axis]);
    const double stroke = up[levels][axis] - up[0][axis];
    EXPECT_NEAR(width / stroke, 0.12, 0.002) << "axis " << axis;
    EXPECT_NEAR(stroke, 10.0 * stage.truePlant(axis).dcGain(), 0.002 * stroke);
  }
}

TEST(SimulatedStage, CreepDriftsTheConfiguredPercentagePerDecade) {
  // Given only creep (2 % per decade), When 5 V is stepped on, Then between 1 s and 10 s the position grows
  // by 2 % of the step's DC displacement (+-10 % of the rate).
  SimulatorConfig config = SimulatorConfig::ideal();
  config.creep.enabled = true;
  config.creep.per_decade = 0.02;
  auto stage_owner = openStage(config);
  SimulatedStage& stage = *stage_owner;
  AxisArray at_1s{}, at_10s{};
  for (int k = 0; k <= static_cast<int>(std::lround(10.0 / kTs)); ++k) {
    const AxisArray y = cycle(stage, {5.0, 5.0});
    if (k == static_cast<int>(std::lround(1.0 / kTs))) at_1s = y;
    at_10s = y;
  }
  for (int axis : {kAxisX, kAxisY}) {
    const double step = 5.0 * stage.truePlant(axis).dcGain();
    EXPECT_NEAR((at_10s[axis] - at_1s[axis]) / step, 0.02, 0.002) << "axis " << axis;
  }
}

TEST(SimulatedStage, QuantisationStepsAreThe16BitOnesOverTenVolts) {
  // Given only quantisation, Then every reading is a multiple of the ADC step mapped through the sensor
  // calibration (10 V / 65535 x 5 um/V = 0.763 nm) and every applied voltage a multiple of 10 V / 65535.
  SimulatorConfig config = SimulatorConfig::ideal();
  config.quantisation.enabled = true;
  auto stage_owner = openStage(config);
  SimulatedStage& stage = *stage_owner;
  const AxisCalibration& cal = stage.calibration(kAxisX);
  const double volt_step = 10.0 / 65535.0;
  const double position_step = cal.sensor_gain * volt_step;
  EXPECT_NEAR(position_step, 0.763e-9, 0.001e-9);
  double smallest_change = INFINITY;
  AxisArray previous{};
  for (int k = 0; k < 20000; ++k) {
    const double u = 2.0 + 1e-3 * k * kTs * 20.0;  // slow ramp
    const AxisArray y = cycle(stage, {u, u});
    const double codes = (y[kAxisX] - cal.sensor_offset) / position_step;
    ASSERT_NEAR(codes, std::round(codes), 1e-6) << "sample " << k;
    const double applied = stage.appliedVoltage()[kAxisX] / volt_step;
    ASSERT_NEAR(applied, std::round(applied), 1e-6);
    if (k > 0 && y[kAxisX] != previous[kAxisX])
      smallest_change = std::min(smallest_change, std::abs(y[kAxisX] - previous[kAxisX]));
    previous = y;
  }
  EXPECT_NEAR(smallest_change, position_step, 1e-3 * position_step);
}

TEST(SimulatedStage, SensorNoiseHasTheConfiguredRms) {
  SimulatorConfig config = SimulatorConfig::ideal();
  config.noise.enabled = true;
  config.noise.position_rms = 1e-9;
  auto stage_owner = openStage(config);
  SimulatedStage& stage = *stage_owner;
  double sum_sq = 0.0;
  const int n = 40000;
  for (int k = 0; k < n; ++k) {
    const AxisArray truth = stage.truePosition();
    const AxisArray y = cycle(stage, {3.0, 3.0});
    sum_sq += (y[kAxisY] - truth[kAxisY]) * (y[kAxisY] - truth[kAxisY]);
  }
  EXPECT_NEAR(std::sqrt(sum_sq / n), 1e-9, 0.03e-9);
}

TEST(SimulatedStage, SaturatesTheVoltageAndTheTravel) {
  SimulatorConfig config = SimulatorConfig::ideal();
  config.saturation.voltage = true;
  config.saturation.travel = true;
  config.limits.travel_max = {20e-6, 41e-6};
  auto stage_owner = openStage(config);
  SimulatedStage& stage = *stage_owner;
  AxisArray y{};
  for (int k = 0; k < 40000; ++k) y = cycle(stage, {12.0, 12.0});
  EXPECT_NEAR(stage.appliedVoltage()[kAxisX], 10.0, 1e-12);
  EXPECT_NEAR(y[kAxisX], 20e-6, 1e-12);                       // hit the (lowered) travel stop
  EXPECT_NEAR(y[kAxisY], 10.0 * 3.664e-6, 0.001 * 36.64e-6);  // 10 V, not 12 V
}

TEST(SimulatedStage, SameSeedRepeatsExactlyAndAnotherSeedDoesNot) {
  auto run = [](std::uint64_t seed) {
    SimulatorConfig config;  // every effect on
    config.seed = seed;
    auto stage_owner = openStage(config);
    SimulatedStage& stage = *stage_owner;
    std::vector<double> trace;
    for (int k = 0; k < 5000; ++k) trace.push_back(cycle(stage, {4.0 + std::sin(k * 1e-2), 6.0})[kAxisX]);
    return trace;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

TEST(SimulatedStage, InjectedSensorFaultsShowInTheReadingAndExpire) {
  SimulatorConfig config = SimulatorConfig::ideal();
  auto stage_owner = openStage(config);
  SimulatedStage& stage = *stage_owner;
  for (int k = 0; k < 2000; ++k) cycle(stage, {5.0, 5.0});
  std::string why;
  ASSERT_TRUE(stage.injectFault({FaultKind::kSensorNan, kAxisY, 0.0, 10}, &why)) << why;
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(std::isnan(cycle(stage, {5.0, 5.0})[kAxisY]));
  EXPECT_FALSE(std::isnan(cycle(stage, {5.0, 5.0})[kAxisY])) << "fault should expire after 10 samples";

  ASSERT_TRUE(stage.injectFault({FaultKind::kSensorJump, kAxisX, 1e-6, 0}, &why));
  const AxisArray truth = stage.truePosition();
  EXPECT_NEAR(cycle(stage, {5.0, 5.0})[kAxisX], truth[kAxisX] + 1e-6, 1e-12);
  ASSERT_TRUE(stage.injectFault({FaultKind::kSensorDropout, kAxisX, 0.0, 0}, &why));
  EXPECT_NEAR(cycle(stage, {5.0, 5.0})[kAxisX], stage.calibration(kAxisX).sensor_offset, 1e-15);
  ASSERT_TRUE(stage.injectFault({FaultKind::kSensorStuck, kAxisX, 0.0, 0}, &why));
  const double stuck = cycle(stage, {5.0, 5.0})[kAxisX];
  for (int k = 0; k < 100; ++k) EXPECT_EQ(cycle(stage, {1.0, 5.0})[kAxisX], stuck);
  EXPECT_FALSE(stage.injectFault({FaultKind::kAmplifierSaturation, kAxisY, -1.0, 0}, &why));
  EXPECT_NE(why.find("value (the amplifier saturation voltage) must be >= 0 V"), std::string::npos) << why;
  cycle(stage, {5.0, 5.0});
  EXPECT_NEAR(stage.appliedVoltage()[kAxisY], 5.0, 1e-12) << "a refused saturation must not limit the output";
  ASSERT_TRUE(stage.injectFault({FaultKind::kAmplifierSaturation, kAxisY, 2.0, 0}, &why));
  cycle(stage, {5.0, 5.0});
  EXPECT_NEAR(stage.appliedVoltage()[kAxisY], 2.0, 1e-12);
  ASSERT_TRUE(stage.injectFault({FaultKind::kNone, kAxisX, 0.0, 0}, &why));
  cycle(stage, {5.0, 5.0});
  EXPECT_NEAR(stage.appliedVoltage()[kAxisY], 5.0, 1e-12);
  EXPECT_NE(cycle(stage, {9.0, 5.0})[kAxisX], stuck);
  EXPECT_FALSE(stage.injectFault({FaultKind::kControllerStall, kAxisX, 0.0, 0}, &why));
  EXPECT_FALSE(why.empty());
}

TEST(SimulatedStage, ElapsedSlotsAdvanceThePlantExactlyAsWritesOfTheHeldVoltage) {
  // Skipped slots in realtime pacing: the plant holds its input through them, as a real stage does in wall
  // time. Every effect on (hysteresis, creep, quantisation, mismatch); noise only drawn at reads, one each.
  SimulatorConfig config;
  auto skipping = openStage(config);
  auto writing = openStage(config);
  const AxisArray u{6.25, 3.5};
  for (auto* stage : {skipping.get(), writing.get()}) {
    for (int k = 0; k < 200; ++k) stage->write({5.0, 5.0});
    stage->write(u);
  }
  skipping->elapse(1500);
  for (int k = 0; k < 1500; ++k) writing->write(u);
  EXPECT_EQ(skipping->sampleCount(), writing->sampleCount());
  for (int a = 0; a < 2; ++a) {
    EXPECT_DOUBLE_EQ(skipping->truePosition()[a], writing->truePosition()[a]) << "axis " << a;
  }
  EXPECT_GT(std::abs(skipping->truePosition()[0] - 3.715e-6 * 5.0), 1e-6) << "the plant moved during the slots";
  const std::uint64_t before = skipping->sampleCount();
  skipping->elapse(SimulatedStage::kMaxElapsePeriods + 7);
  EXPECT_EQ(skipping->sampleCount() - before, SimulatedStage::kMaxElapsePeriods) << "a stall over 1 s is capped";
}

TEST(SimulatedStage, RejectsBadConfigurationsWithTheFieldName) {
  SimulatorConfig config;
  config.hysteresis.loop_width = 0.5;
  try {
    SimulatedStage stage(config);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("loop_width"), std::string::npos) << e.what();
  }
  config = SimulatorConfig();
  config.noise.position_rms = -1.0;
  EXPECT_THROW(SimulatedStage{config}, std::invalid_argument);
}
