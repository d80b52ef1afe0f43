// Tier-1 tests of the Prandtl-Ishlinskii hysteresis model: the closed-form inverse, the NNLS fit on
// data of a known model and on the simulator, hysteresis.yaml, and the builder's compensation of a move.
// The simulator test uses a faster triangle than the quasi-static 0.01 Hz (0.05 Hz: 8e5 samples) to stay short.
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_control/identification/hysteresis_fit.h"
#include "xystage_control/identification/run_files.h"
#include "xystage_control/testing/simulated_run.h"
#include "xystage_control/trajectory/trajectory.h"
#include "xystage_control/trajectory/trajectory_builder.h"
#include "xystage_params/config_error.h"

using namespace xystage_control::hysteresis;
using namespace xystage_control::identification;

namespace {
constexpr double kIdentity = 1e-9;  // V: inverse(model(u)) - u over thousands of samples

/// A model of our own (not the simulator's): uneven thresholds, random weights, an offset.
HysteresisModel knownModel() {
  HysteresisModel m;
  m.gain = 0.55;
  m.thresholds = {0.2, 0.45, 0.9, 1.3, 2.0, 2.6, 3.5};
  m.weights = {0.09, 0.05, 0.07, 0.03, 0.04, 0.02, 0.01};
  m.offset = -0.15;
  return m;
}

/// 0..10 V triangle of `n` samples per period, `periods` periods, starting at 5 V rising.
std::vector<double> triangle(std::size_t n, int periods) {
  std::vector<double> u;
  for (std::size_t k = 0; k < n * periods; ++k) {
    const double p = double(k % n) / double(n);
    u.push_back(5.0 + 5.0 * (p < 0.25 ? 4 * p : (p < 0.75 ? 2 - 4 * p : 4 * p - 4)));
  }
  return u;
}

/// Random walk with random reversals and minor loops, kept in 0..10 V.
std::vector<double> randomInput(std::size_t n, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> step(0.0, 0.02), turn(0.0, 1.0);
  std::vector<double> u;
  double x = 5.0, direction = 1.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (turn(random) < 0.01) direction = -direction;
    x += direction * step(random);
    if (x > 10.0 || x < 0.0) {
      direction = -direction;
      x = std::min(10.0, std::max(0.0, x));
    }
    u.push_back(x);
  }
  return u;
}

std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

std::string refusal(const std::string& text) {
  try {
    readHysteresisFile(writeTemp("bad_hysteresis.yaml", text));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

/// Largest |model - truth| over randomInput after its first sweep (static operators, no dynamics).
double worstAgainst(const HysteresisModel& truth, const HysteresisModel& model) {
  PlaySum a = forwardOperator(truth), b = forwardOperator(model);
  const std::vector<double> w = randomInput(20000, 11);
  a.settle(w[0]);
  b.settle(w[0]);
  double worst = 0.0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    const double ya = a.apply(w[k]), yb = b.apply(w[k]);
    if (k > 5000) worst = std::max(worst, std::abs(ya - yb));
  }
  return worst;
}

}  // namespace

TEST(PrandtlIshlinskii, InverseComposedWithTheModelIsTheIdentityOverRandomReversals) {
  const HysteresisModel m = knownModel();
  PlaySum forward = forwardOperator(m), inverse = inverseOperator(m);
  const std::vector<double> u = randomInput(20000, 3);
  inverse.settle(forward.settle(u[0]));  // consistent states: both centred
  double worst = 0.0, spread = 0.0;
  for (double x : u) {
    const double v = forward.apply(x);
    worst = std::max(worst, std::abs(inverse.apply(v) - x));
    spread = std::max(spread, std::abs(v - (m.gain + 0.31) * x - m.offset));  // far from linear: a real test
  }
  EXPECT_LT(worst, kIdentity);
  EXPECT_GT(spread, 0.2) << "the model must be hysteretic enough to test the inverse";
  // And the other way round: the model undoes the inverse (the compensation's use).
  PlaySum f2 = forwardOperator(m), i2 = inverseOperator(m);
  f2.settle(i2.settle(u[0]));
  worst = 0.0;
  for (double v : u) worst = std::max(worst, std::abs(f2.apply(i2.apply(v)) - v));
  EXPECT_LT(worst, kIdentity);
}

TEST(PrandtlIshlinskii, TheInversesThresholdsAreTheLoadingCurveAndItsWeightsNegative) {
  const HysteresisModel m = knownModel();
  const PlaySum inverse = inverseOperator(m);
  ASSERT_EQ(inverse.plays(), 7);
  EXPECT_NEAR(inverse.linear(), 1.0 / 0.55, 1e-12);
  EXPECT_NEAR(inverse.threshold(0), 0.55 * 0.2, 1e-12);
  EXPECT_NEAR(inverse.threshold(1), 0.55 * 0.45 + 0.09 * (0.45 - 0.2), 1e-12);
  EXPECT_NEAR(inverse.weight(0), 1.0 / (0.55 + 0.09) - 1.0 / 0.55, 1e-12);
  for (int j = 0; j < inverse.plays(); ++j) EXPECT_LT(inverse.weight(j), 0.0) << j;
}

TEST(HysteresisFit, RecoversTheOutputOfAKnownModelOnAnotherGrid) {
  const HysteresisModel truth = knownModel();
  PlaySum t = forwardOperator(truth);
  const std::vector<double> u = triangle(4000, 3);
  std::vector<double> v;
  t.settle(u[0]);
  for (double x : u) v.push_back(t.apply(x));
  const HysteresisFit fit = fitHysteresis(u, v, 4000);
  constexpr double kFitResidual = 0.01;  // V: the 20-play grid cannot place the truth's 7 thresholds exactly
  EXPECT_LT(fit.rms_residual, kFitResidual) << fit.solver;
  EXPECT_LT(fit.kkt_violation, 1e-4);
  EXPECT_NEAR(fit.model.input_min, 0.0, 1e-12);
  EXPECT_NEAR(fit.model.input_max, 10.0, 1e-12);
  // On an input it was not fitted on (minor loops): the same output within a tolerance.
  constexpr double kOtherInput = 0.05;  // V of a 10 V range, 0.5 %
  EXPECT_LT(worstAgainst(truth, fit.model), kOtherInput);
  EXPECT_GT(fit.loop_width_before, 0.05);
  EXPECT_LT(fit.predicted_loop_width_after, 0.005);
}

TEST(HysteresisFit, ThroughThePlantsDynamicsItFitsTheHysteresisAloneAtAnyRate) {
  // u -> H (the known model) -> a 2 Hz first-order lag (Eq. (37)'s slow pole) at unit DC gain, triangle at 0.1 Hz:
  // the lag alone opens a loop of 2 tau / (half a period) = 3.2 % of the range, which a static fit takes for
  // hysteresis.
  const HysteresisModel truth = knownModel();
  const xystage_driver::TransferFunction lag({1.0}, {1.0 / (2.0 * M_PI * 2.0), 1.0});
  constexpr double kTs = 1e-3;
  xystage_driver::DiscreteStateSpace d = unitDcGainDynamics(lag, kTs);
  EXPECT_NEAR(d.dcGain(), 1.0, 1e-12);
  const std::vector<double> u = triangle(10000, 3);  // 10 s a period
  PlaySum h = forwardOperator(truth);
  d.setSteadyState(h.settle(u[0]));
  std::vector<double> v;
  for (double x : u) v.push_back(d.step(h.apply(x)));
  const xystage_driver::DiscreteStateSpace dynamics = unitDcGainDynamics(lag, kTs);
  const HysteresisFit through = fitHysteresis(u, v, 10000, {}, &dynamics);
  const HysteresisFit plain = fitHysteresis(u, v, 10000);
  const double worst_through = worstAgainst(truth, through.model), worst_plain = worstAgainst(truth, plain.model);
  std::printf("through the dynamics: a0 %.4f, rms %.3g V, predicted %.4f, worst %.4f V; static: a0 %.4f, rms %.3g V, "
              "predicted %.4f, worst %.4f V (truth a0 0.55)\n",
              through.model.gain, through.rms_residual, through.predicted_loop_width_after, worst_through,
              plain.model.gain, plain.rms_residual, plain.predicted_loop_width_after, worst_plain);
  EXPECT_TRUE(through.through_dynamics);
  EXPECT_FALSE(plain.through_dynamics);
  constexpr double kFitResidual = 0.01;  // V, as on the static data above: the grid, not the dynamics
  EXPECT_LT(through.rms_residual, kFitResidual);
  EXPECT_LT(through.predicted_loop_width_after, 0.005);
  EXPECT_LT(worst_through, 0.05);             // the hysteresis alone, as well as from static data
  EXPECT_GT(worst_plain, 3.0 * worst_through);  // the static fit holds the lag
  // A dynamics whose DC gain is not 1 is refused (the model would be scaled by it).
  const xystage_driver::DiscreteStateSpace twice =
      xystage_driver::DiscreteStateSpace::zeroOrderHold(xystage_driver::TransferFunction({2.0}, {0.1, 1.0}), kTs);
  EXPECT_THROW(fitHysteresis(u, v, 10000, {}, &twice), std::invalid_argument);
}

TEST(HysteresisFit, OnTheSimulatorTheFitThroughThePlantGivesTheSameModelAtTwoRates) {
  // Every effect on, X, 0.05 and 0.2 Hz triangles over 0-10 V: the fit through the nominal plant (what
  // xystage_identify_hysteresis does) finds the same a0 at both rates; the static fit's a0 falls with the rate, as
  // the 2 Hz pole's lag goes into it.
  xystage_driver::SimulatorConfig c;
  c.seed = 5;
  c.initial_voltage = {5.0, 5.0};
  std::array<double, 2> through{}, plain{};
  const double periods[2] = {20.0, 5.0};
  for (int i = 0; i < 2; ++i) {
    ExcitationSpec spec;
    spec.kind = ExcitationKind::kTriangle;
    spec.amplitude = 5.0;
    spec.period = periods[i];
    spec.periods = 2;
    spec.transient_periods = 1;
    xystage_driver::SimulatedStage stage(c);
    const RunRecord run = simulateOpenLoopRun(stage, spec, 0, {5.0, 5.0});
    const HysteresisFit dynamic = fitHysteresisRun(run, c.nominal[0]);
    EXPECT_TRUE(dynamic.through_dynamics);
    EXPECT_LT(dynamic.predicted_loop_width_after, 0.01) << periods[i];
    through[i] = dynamic.model.gain;
    plain[i] = fitHysteresisRun(run, c.nominal[0].dcGain()).model.gain;
  }
  std::printf("a0 at 0.05 / 0.2 Hz: through the plant %.4f / %.4f, static %.4f / %.4f\n", through[0], through[1],
              plain[0], plain[1]);
  constexpr double kSameModel = 0.05;  // relative: creep is rate-dependent and the model is not
  EXPECT_NEAR(through[1] / through[0], 1.0, kSameModel);
  EXPECT_LT(plain[1], 0.5 * plain[0]) << "the static fit should take the lag for hysteresis (else this test shows nothing)";
}

TEST(HysteresisFit, OnTheSimulatorWithEveryEffectOnItShrinksTheOpenLoopLoop) {
  xystage_driver::SimulatorConfig c;  // defaults: hysteresis, creep, noise, quantisation, mismatch
  c.seed = 4;
  c.initial_voltage = {5.0, 5.0};
  ExcitationSpec spec;
  spec.kind = ExcitationKind::kTriangle;
  spec.amplitude = 5.0;
  spec.period = 20.0;  // 0.05 Hz
  spec.periods = 2;
  spec.transient_periods = 1;
  xystage_driver::SimulatedStage stage(c);
  const RunRecord run = simulateOpenLoopRun(stage, spec, 0, {5.0, 5.0});
  const double g = c.nominal[0].dcGain();
  const HysteresisFit fit = fitHysteresisRun(run, g);
  std::printf("fit: rms %g V, before %g, predicted after %g, a0 %g, rows %zu from %zu, %s\n", fit.rms_residual,
              fit.loop_width_before, fit.predicted_loop_width_after, fit.model.gain, fit.rows, fit.first_sample,
              fit.solver.c_str());
  EXPECT_GT(fit.loop_width_before, 0.10) << "the simulator's loop is ~12 % of the range";
  EXPECT_LT(fit.predicted_loop_width_after, 0.02);
  // Measured: the inverse in front, a desired effective-voltage triangle over the same range.
  PlaySum inverse = inverseOperator(fit.model);
  const auto [lo, hi] = majorLoopRange(fit.model);
  inverse.settle(0.5 * (lo + hi));
  xystage_driver::SimulatedStage stage2(c);
  std::string why;
  ASSERT_TRUE(stage2.open(&why)) << why;
  const Excitation e = generateExcitation(spec);
  std::vector<double> desired, position;
  xystage_driver::DeviceReading r;
  for (std::size_t k = 0; k < e.samples.size(); ++k) {
    stage2.read(r);
    if (k > 0) position.push_back(r.position[0]);
    const double d = 0.5 * (lo + hi) + 0.5 * (hi - lo) * e.samples[k] / 5.0;
    stage2.write({std::min(10.0, std::max(0.0, inverse.apply(d))), 5.0});
    if (k + 1 < e.samples.size()) desired.push_back(d);
  }
  const double after = loopWidth(desired, position, spec.periodSamples());
  std::printf("measured loop width after compensation %g (0.05 Hz)\n", after);
  constexpr double kAfter = 0.01;  // measured 0.55 % (0.05 Hz, seed 4); the bar is 1 % at 0.01 Hz
  EXPECT_LT(after, kAfter);
  EXPECT_LT(after, fit.loop_width_before / 5.0);
}

TEST(HysteresisFile, RoundTripsTheFittedModel) {
  std::array<std::optional<HysteresisFit>, 2> fits;
  fits[1] = HysteresisFit{};
  fits[1]->model = knownModel();
  const std::string path = writeTemp("hysteresis.yaml", hysteresisYaml(fits, {"", "runs/run_y.yaml"}));
  const auto back = readHysteresisFile(path);
  EXPECT_FALSE(back[0].has_value());
  ASSERT_TRUE(back[1].has_value());
  const HysteresisModel& m = *back[1];
  EXPECT_NEAR(m.gain, 0.55, 1e-11);
  EXPECT_NEAR(m.offset, -0.15, 1e-11);
  ASSERT_EQ(m.thresholds.size(), 7u);
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_NEAR(m.thresholds[i], knownModel().thresholds[i], 1e-11);
    EXPECT_NEAR(m.weights[i], knownModel().weights[i], 1e-11);
  }
}

TEST(HysteresisFile, RefusesBadContentNamingTheKey) {
  const std::string good_tail = "    offset: 0.0\n    input_min: 0.0\n    input_max: 10.0\n";
  std::string why = refusal("hysteresis:\n  x:\n    gain: 0.6\n" + good_tail +
                            "    thresholds: [0.5, 1.0, 1.5]\n    weights: [0.1, -0.02, 0.1]\n");
  EXPECT_NE(why.find("hysteresis/x/weights[1]"), std::string::npos) << why;
  why = refusal("hysteresis:\n  y:\n    gain: 0.6\n" + good_tail + "    thresholds: [0.5, 1.5, 1.0]\n    weights: [0.1, 0.1, 0.1]\n");
  EXPECT_NE(why.find("hysteresis/y/thresholds[1], hysteresis/y/thresholds[2]"), std::string::npos) << why;
  EXPECT_NE(why.find("ascending"), std::string::npos) << why;
  why = refusal("hysteresis:\n  x:\n    gain: 0.6\n" + good_tail + "    thresholds: [0.5]\n");
  EXPECT_NE(why.find("hysteresis/x/weights: missing"), std::string::npos) << why;
  why = refusal("hysteresis:\n  x:\n    offset: 0.0\n    thresholds: [0.5]\n    weights: [0.1]\n");
  EXPECT_NE(why.find("hysteresis/x/gain: missing"), std::string::npos) << why;
  why = refusal("hysteresis:\n  x:\n    gain: 0.6\n" + good_tail +
                "    thresholds: [0.5]\n    weights: [0.1]\n    plant_dc_gain: -3.7e-6\n");
  EXPECT_NE(why.find("hysteresis/x/plant_dc_gain: must be >= 0 m/V"), std::string::npos) << why;
  why = refusal("nominal_plant:\n  x: {}\n");
  EXPECT_NE(why.find(": hysteresis: missing"), std::string::npos) << why;
  EXPECT_EQ(refusal("hysteresis:\n  x:\n    gain: 0.6\n" + good_tail + "    thresholds: [0.5]\n    weights: [0.1]\n"), "");
}

TEST(HysteresisCompensation, TheBuildersFeedforwardIsTheInverseOfTheLinearOnesEffectiveVoltage) {
  using namespace xystage_control;
  const xystage_driver::SimulatorConfig sim;
  TrajectorySettings settings;
  TrajectoryBuilder plain(settings, {InverseModel(sim.nominal[0], 5e-5), InverseModel(sim.nominal[1], 5e-5)});
  TrajectoryBuilder compensated(settings, {InverseModel(sim.nominal[0], 5e-5), InverseModel(sim.nominal[1], 5e-5)});
  compensated.setHysteresis(0, knownModel());
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kTriangle);
  r.axes = kAxisMaskX;
  r.mode = static_cast<int>(ControllerMode::kFeedforwardFeedback);
  r.offset = {15e-6, 20.5e-6};  // the model's total gain 0.86 asks for more voltage than the linear plant
  r.amplitude = 2e-6;
  r.frequency = 5.0;
  std::string why;
  const AxisArray from{18e-6, 20e-6};
  const auto a = plain.build(r, from, &why);
  ASSERT_NE(a, nullptr) << why;
  const auto b = compensated.build(r, from, &why);
  ASSERT_NE(b, nullptr) << why;
  // The feedforward stays the linear inverse's effective voltage; the move carries the model's operators, which the
  // law runs on the whole command (test_hysteresis_command.cpp).
  EXPECT_EQ(b->feedforward[0], a->feedforward[0]);
  ASSERT_TRUE(b->command_compensation[0].has_value());
  EXPECT_FALSE(b->command_compensation[1].has_value()) << "Y does not move and has no model";
  PlaySum model = b->command_compensation[0]->forward, inverse = b->command_compensation[0]->inverse;
  model.settle(inverse.settle(3.0));
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double v = 3.0 + 2.0 * std::sin(0.01 * k) * std::cos(0.0031 * k);
    worst = std::max(worst, std::abs(model.apply(inverse.apply(v)) - v));
  }
  EXPECT_LT(worst, kIdentity) << "the move's inverse inverts the model";
  EXPECT_NE(b->description.find("hysteresis-compensated"), std::string::npos);
  // FEEDBACK alone and IDENTIFY are left as they are.
  r.mode = static_cast<int>(ControllerMode::kFeedback);
  const auto c = compensated.build(r, from, &why);
  ASSERT_NE(c, nullptr) << why;
  EXPECT_EQ(c->feedforward[0], a->feedforward[0]);
  EXPECT_FALSE(c->command_compensation[0].has_value());
}

TEST(HysteresisModel, RefusesABadModelNamingTheField) {
  HysteresisModel m = knownModel();
  m.gain = 0.0;
  try {
    m.validate();
    FAIL() << "accepted";
  } catch (const xystage_params::ConfigError& e) {
    EXPECT_EQ(e.fields().at(0), "gain");
  }
  xystage_control::TrajectoryBuilder b(xystage_control::TrajectorySettings{},
                                       {xystage_control::InverseModel(xystage_driver::SimulatorConfig{}.nominal[0], 5e-5),
                                        xystage_control::InverseModel(xystage_driver::SimulatorConfig{}.nominal[1], 5e-5)});
  EXPECT_THROW(b.setHysteresis(0, m), xystage_params::ConfigError);
}

TEST(HysteresisFit, ATriangleRunSurvivesTheRunFilesAndFitsTheSame) {
  xystage_driver::SimulatorConfig c = xystage_driver::SimulatorConfig::ideal();
  c.hysteresis.enabled = true;
  c.initial_voltage = {5.0, 5.0};
  ExcitationSpec spec;
  spec.kind = ExcitationKind::kTriangle;
  spec.amplitude = 5.0;
  spec.period = 1.0;  // fast: the file's round trip, not the quasi-static loop
  spec.periods = 2;
  spec.transient_periods = 1;
  spec.f_min = spec.f_max = 0.0;  // a triangle has no band: the file keeps them, its reader accepts them
  xystage_driver::SimulatedStage stage(c);
  const RunRecord run = simulateOpenLoopRun(stage, spec, 1, {5.0, 5.0});
  const std::string stem = ::testing::TempDir() + "y_triangle";
  writeRunFiles(run, stem);
  const RunRecord back = readRunFiles(stem + ".yaml");
  EXPECT_EQ(back.excitation.kind, ExcitationKind::kTriangle);
  EXPECT_EQ(back.excited_axis, 1);
  const double g = c.nominal[1].dcGain();
  const HysteresisFit a = fitHysteresisRun(run, g), b = fitHysteresisRun(back, g);
  EXPECT_NEAR(a.rms_residual, b.rms_residual, 1e-9);
  EXPECT_NEAR(a.model.gain, b.model.gain, 1e-6);
  // The file records the G(0) the fit used, and reads it back.
  const HysteresisFit through = fitHysteresisRun(run, c.nominal[1]);
  EXPECT_NEAR(through.model.plant_dc_gain, g, 1e-15);
  std::array<std::optional<HysteresisFit>, 2> fits;
  fits[1] = through;
  const auto read = readHysteresisFile(writeTemp("with_gain.yaml", hysteresisYaml(fits)));
  ASSERT_TRUE(read[1].has_value());
  EXPECT_NEAR(read[1]->plant_dc_gain, g, 1e-15);
  EXPECT_THROW(fitHysteresisRun([&] { RunRecord r = run; r.closed_loop = true; return r; }(), g), std::invalid_argument);
}
