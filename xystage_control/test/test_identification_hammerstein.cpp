// The plant of a hysteretic stage: the multisine runs fitted through the hysteresis model identified from a triangle
// (a Hammerstein model, u -> H -> G) recover the simulator's true linear plant; fitted as recorded they do not.
// Also the controller YAML naming the model, and a loop without a phase crossover described as such.
#include <cmath>
#include <algorithm>
#include <complex>
#include <string>

#include <gtest/gtest.h>

#include "xystage_control/control/loop_design.h"
#include "xystage_control/identification/hysteresis_fit.h"
#include "xystage_control/identification/plant_report.h"
#include "xystage_control/identification/tuning.h"
#include "xystage_control/testing/paper_experiments.h"
#include "xystage_control/testing/simulated_run.h"

using namespace xystage_control::identification;
using xystage_driver::SimulatedStage;
using xystage_driver::SimulatorConfig;
using xystage_driver::TransferFunction;

namespace {
constexpr double kBias = 5.0;

/// Max relative magnitude error (%) and phase error (deg) of `fit` against `truth` on [1, 2000] Hz.
std::pair<double, double> errorAgainst(const TransferFunction& fit, const TransferFunction& truth) {
  double mag = 0.0, ph = 0.0;
  for (int i = 0; i < 400; ++i) {
    const double f = std::pow(2000.0, i / 399.0);
    const std::complex<double> r = fit.frequencyResponse(f) / truth.frequencyResponse(f);
    mag = std::max(mag, 100.0 * std::abs(std::abs(r) - 1.0));
    ph = std::max(ph, std::abs(std::arg(r)) * 180.0 / M_PI);
  }
  return {mag, ph};
}

ExcitationSpec triangle() {
  ExcitationSpec s;
  s.kind = ExcitationKind::kTriangle;
  s.amplitude = 5.0;
  s.period = 10.0;  // stage_identify's: 0.1 Hz, one transient period, one measured
  s.periods = 2;
  s.transient_periods = 1;
  return s;
}

ExcitationSpec multisine() {  // stage_identify's default band and its largest default amplitude
  ExcitationSpec s;
  s.kind = ExcitationKind::kMultisine;
  s.amplitude = 4.0;
  s.f_min = 1.0;
  s.f_max = 2000.0;
  s.period = 1.0;
  s.periods = 5;
  s.transient_periods = 1;
  return s;
}
}  // namespace

TEST(Hammerstein, FittedThroughTheHysteresisModelTheLinearPlantIsRecoveredWhereThePlainFitMissesIt) {
  SimulatorConfig c;  // every effect on: hysteresis, creep, mismatch, noise, quantisation
  c.seed = 1;
  c.initial_voltage = {kBias, kBias};
  SimulatedStage stage(c);
  std::array<std::optional<xystage_control::hysteresis::HysteresisModel>, 2> models;
  for (int a = 0; a < 2; ++a)
    models[a] = fitHysteresisRun(simulateOpenLoopRun(stage, triangle(), a, {kBias, kBias}), c.nominal[a]).model;
  const RunRecord rx = simulateOpenLoopRun(stage, multisine(), 0, {kBias, kBias});
  const RunRecord ry = simulateOpenLoopRun(stage, multisine(), 1, {kBias, kBias});
  const IdentifiedPlant plain = identifyPlant(estimateRun(rx), estimateRun(ry), FitOptions{}, std::nullopt);
  const IdentifiedPlant through = identifyPlant(estimateRun(throughHysteresis(rx, models)),
                                                estimateRun(throughHysteresis(ry, models)), FitOptions{}, std::nullopt);
  for (int a = 0; a < 2; ++a) {
    const auto [plain_mag, plain_phase] = errorAgainst(plain.direct[a].model, stage.truePlant(a));
    const auto [mag, phase] = errorAgainst(through.direct[a].model, stage.truePlant(a));
    SCOPED_TRACE("axis " + std::to_string(a) + ": plain " + std::to_string(plain_mag) + " % " +
                 std::to_string(plain_phase) + " deg, through H " + std::to_string(mag) + " % " +
                 std::to_string(phase) + " deg");
    EXPECT_GT(plain_mag, 20.0);  // the hysteresis is not linear: the plain fit misses the plant
    EXPECT_LT(mag, 10.0);
    EXPECT_LT(phase, 3.0);
    // The model's own DC gain sits within the controller's 1 % check of the plant it is paired with.
    EXPECT_NEAR(through.direct[a].model.dcGain() / c.nominal[a].dcGain(), 1.0, 0.03);
    // The summary's figure is against the measured response, and the fit explains it.
    EXPECT_GT(through.direct[a].measured_weighted_error, 0.0);
    EXPECT_LT(through.direct[a].measured_weighted_error, plain.direct[a].measured_weighted_error);
  }
}

TEST(Hammerstein, WithoutAModelTheRunIsUnchangedAndWithOneOnlyItsAxisInputIsReplaced) {
  RunRecord run;
  run.u = {std::vector<double>{5.0, 6.0, 7.0, 6.0}, std::vector<double>{5.0, 5.0, 5.0, 5.0}};
  const RunRecord same = throughHysteresis(run, {});
  EXPECT_EQ(same.u[0], run.u[0]);
  xystage_control::hysteresis::HysteresisModel m;
  m.gain = 0.5;
  m.thresholds = {0.5};
  m.weights = {0.5};
  const RunRecord x = throughHysteresis(run, {m, std::nullopt});
  EXPECT_EQ(x.u[1], run.u[1]);
  EXPECT_NE(x.u[0], run.u[0]);
  // Settled at 5 V: 0.5 u + 0.5 play(u), the play 0.5 V wide about its settled state.
  EXPECT_NEAR(x.u[0][0], 5.0, 1e-12);
  EXPECT_NEAR(x.u[0][1], 0.5 * 6.0 + 0.5 * 5.5, 1e-12);
}

TEST(Tuning, TheControllerYamlNamesTheHysteresisFileItWasTunedWith) {
  const std::array<TransferFunction, 2> plants{
      TransferFunction({8.01e-6, -5.932e-1, 4.794e4, 1.307e9}, {1.0, 3.206e4, 4.279e9, 2.773e13, 3.518e14}),
      TransferFunction({8.01e-6, -5.932e-1, 4.794e4, 1.307e9}, {1.0, 3.206e4, 4.279e9, 2.773e13, 3.518e14})};
  const auto t = tunePlant(plants, 5e-5, TuneOptions{});
  const std::string base = xystage_control::defaultExperimentsFile();
  const std::string controller = base.substr(0, base.rfind('/')) + "/controller.yaml";
  const std::string with = controllerYaml(t, TuneOptions{}, controller, "plant.yaml", "/lab/hysteresis.yaml");
  EXPECT_NE(with.find("hysteresis_file: /lab/hysteresis.yaml"), std::string::npos) << with;
  const std::string without = controllerYaml(t, TuneOptions{}, controller, "plant.yaml");
  EXPECT_EQ(without.find("/lab/hysteresis.yaml"), std::string::npos);
}

TEST(LoopMargins, ALoopWithoutAPhaseCrossoverSaysSoInsteadOfAnInfiniteMarginAtZeroHertz) {
  xystage_control::LoopMargins m;
  m.phase_margin = 70.0;
  m.crossover_frequency = 100.0;
  m.gain_margin = std::numeric_limits<double>::infinity();
  m.phase_crossover_frequency = 0.0;
  m.peak_sensitivity = 1.1;
  const std::string text = xystage_control::describeMargins(m);
  EXPECT_NE(text.find("no phase crossover below Nyquist: gain margin unbounded"), std::string::npos) << text;
  EXPECT_EQ(text.find("inf"), std::string::npos) << text;
}

TEST(HysteresisFits, AFitThatFailsOnOneAxisKeepsTheOtherAxissModelAndSaysWhy) {
  SimulatorConfig c;
  c.seed = 1;
  c.initial_voltage = {kBias, kBias};
  SimulatedStage stage(c);
  ExcitationSpec fast = triangle();
  fast.period = 2.0;
  RunRecord x = simulateOpenLoopRun(stage, fast, 0, {kBias, kBias});
  x.name = "x_triangle";
  RunRecord y = simulateOpenLoopRun(stage, fast, 1, {kBias, kBias});
  y.name = "y_triangle";
  std::fill(y.u[1].begin(), y.u[1].end(), kBias);  // the injected failure: this run cannot give a model
  const HysteresisFits f = fitHysteresisRuns({x, y}, c.nominal);
  ASSERT_TRUE(f.fits[0].has_value()) << f.failures[0];
  EXPECT_TRUE(f.failures[0].empty());
  EXPECT_GT(f.fits[0]->model.gain, 0.0);
  EXPECT_FALSE(f.fits[1].has_value());
  EXPECT_NE(f.failures[1].find("does not move"), std::string::npos) << f.failures[1];
  EXPECT_EQ(f.sources[1], "y_triangle");
  // The file then holds the x model alone, which the controller reads.
  const std::string text = hysteresisYaml(f.fits, f.sources);
  EXPECT_NE(text.find("  x:\n"), std::string::npos);
  EXPECT_EQ(text.find("  y:\n"), std::string::npos);
  EXPECT_THROW(fitHysteresisRuns({x, x}, c.nominal), std::invalid_argument);
}
