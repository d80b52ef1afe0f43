// Tier-1 tests of the identification chain: periodic/H1 estimation, the Sanathanan-Koerner fit with
// its ZOH correction, refusals, the 2x2 combination, and the whole chain on the ROS-free simulator against its
// true (mismatched) plant.
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "command_line.h"
#include "xystage_control/identification/estimation.h"
#include "xystage_control/identification/fit.h"
#include "xystage_control/testing/simulated_run.h"
#include "xystage_control/identification/tuning.h"
#include "xystage_control/control/loop_design.h"

using namespace xystage_control::identification;
using xystage_driver::DiscreteStateSpace;
using xystage_driver::TransferFunction;

namespace {
constexpr double kTs = 5e-5;
constexpr double kRadToDeg = 180.0 / M_PI;

TransferFunction gxx() {
  return TransferFunction({8.01e-6, -5.932e-1, 4.794e4, 1.307e9}, {1.0, 3.206e4, 4.279e9, 2.773e13, 3.518e14});
}

std::vector<double> logGrid(double f0, double f1, int points) {
  std::vector<double> f(points);
  for (int i = 0; i < points; ++i) f[i] = f0 * std::pow(f1 / f0, double(i) / (points - 1));
  return f;
}

/// Max relative magnitude error (%) and phase error (deg) of `fit` against `truth` on [1, 2000] Hz.
std::pair<double, double> errorAgainst(const TransferFunction& fit, const TransferFunction& truth) {
  double mag = 0.0, ph = 0.0;
  for (double f : logGrid(1.0, 2000.0, 400)) {
    const std::complex<double> r = fit.frequencyResponse(f) / truth.frequencyResponse(f);
    mag = std::max(mag, 100.0 * std::abs(std::abs(r) - 1.0));
    ph = std::max(ph, std::abs(std::arg(r)) * kRadToDeg);
  }
  return {mag, ph};
}

xystage_driver::SimulatorConfig mismatchOnly(std::uint64_t seed) {
  xystage_driver::SimulatorConfig c = xystage_driver::SimulatorConfig::ideal();
  c.seed = seed;
  c.mismatch.enabled = true;
  c.cross_coupling.enabled = true;
  return c;
}

ExcitationSpec shortMultisine(double amplitude) {
  ExcitationSpec s;
  s.kind = ExcitationKind::kMultisine;
  s.amplitude = amplitude;
  s.f_min = 2.0;
  s.f_max = 2000.0;
  s.period = 0.5;
  s.periods = 4;
  s.transient_periods = 2;  // 1 s: 13 time constants of Gxx's slowest pole (77 ms)
  s.lines_per_decade = 20;
  return s;
}
}  // namespace

TEST(SanathananKoernerFit, RecoversTheContinuousPlantFromItsZohSampledResponse) {
  // Given the exact sampled response G_d(e^{jwTs}) of Eq. (37) at 1 Hz .. 2 kHz, When fitted with the ZOH
  // correction, Then the continuous model matches Eq. (37) to 0.1 % and 0.1 deg from 1 Hz to 2 kHz (not exactly:
  // the 10 kHz pair sits at the Nyquist frequency, where a pair and its mirror image sample alike), and its ZOH
  // discretisation matches the data to 0.001 %.
  constexpr double kContinuousTolPct = 0.1, kContinuousTolDeg = 0.1, kSampledTolPct = 1e-3;
  const TransferFunction truth = gxx();
  const DiscreteStateSpace d = DiscreteStateSpace::zeroOrderHold(truth, kTs);
  const std::vector<double> f = logGrid(1.0, 2000.0, 80);
  std::vector<std::complex<double>> h;
  for (double fi : f) h.push_back(xystage_control::discreteFrequencyResponse(d, fi, kTs));
  const std::vector<double> coherence(f.size(), 1.0);
  FitOptions o;
  const FitResult fit = fitTransferFunction(f, h, coherence, o);
  const auto [mag, ph] = errorAgainst(fit.model, truth);
  EXPECT_LT(mag, kContinuousTolPct);
  EXPECT_LT(ph, kContinuousTolDeg);
  EXPECT_LT(fit.max_magnitude_error, kSampledTolPct);  // against the corrected data: the sampled-domain residual
  EXPECT_NEAR(fit.model.dcGain(), truth.dcGain(), 1e-4 * truth.dcGain());
  EXPECT_FALSE(fit.quality_warning) << fit.summary;
  // Without the correction the fit absorbs the half-sample hold delay: 18 deg at 2 kHz.
  o.zoh_correction = false;
  const auto [mag_raw, ph_raw] = errorAgainst(fitTransferFunction(f, h, coherence, o).model, truth);
  RecordProperty("uncorrected_phase_error_deg", std::to_string(ph_raw));
  EXPECT_GT(ph_raw, 5.0);
  // The half-sample delay alone leaves the ZOH's sinc droop and aliasing (1 % at 2 kHz).
  o.zoh_correction = true;
  o.zoh_iterations = 0;
  o.refine_iterations = 0;
  const auto [mag_half, ph_half] = errorAgainst(fitTransferFunction(f, h, coherence, o).model, truth);
  RecordProperty("half_sample_only_magnitude_error_pct", std::to_string(mag_half));
  EXPECT_GT(mag_half, 0.5);
  std::printf("ZOH handling, max error 1 Hz-2 kHz: exact %.2g %% %.2g deg | half-sample delay only %.3g %% %.3g deg | "
              "none %.3g %% %.3g deg\n", mag, ph, mag_half, ph_half, mag_raw, ph_raw);
}

TEST(SanathananKoernerFit, AFitThatMissesTheDataIsKeptWithAWarning) {
  // Given Eq. (37)'s response with a +-30 % ripple over frequency (what no 3/4 model follows: a stand-in for the
  // hysteresis' distortion of the lines), When fitted, Then the fit is kept but flagged with a WARNING naming its
  // max error, above the 10 % threshold.
  const TransferFunction truth = gxx();
  const std::vector<double> f = logGrid(1.0, 2000.0, 80);
  std::vector<std::complex<double>> h;
  for (std::size_t i = 0; i < f.size(); ++i) h.push_back(truth.frequencyResponse(f[i]) * (1.0 + 0.3 * std::sin(0.9 * i)));
  FitOptions o;
  o.zoh_correction = false;
  const FitResult fit = fitTransferFunction(f, h, std::vector<double>(f.size(), 1.0), o);
  EXPECT_TRUE(fit.quality_warning);
  EXPECT_GT(fit.max_magnitude_error, o.warn_magnitude_error);
  EXPECT_NE(fit.summary.find("WARNING: the fit misses the data by up to"), std::string::npos) << fit.summary;
}

TEST(SanathananKoernerFit, RefusesAnUnstableOrImproperFit) {
  // Data of an unstable resonance 1 / (s^2 - 20 s + 1e6): the exact fit has poles at +10 +- 1000j.
  const TransferFunction unstable({1.0}, {1.0, -20.0, 1e6});
  const std::vector<double> f = logGrid(1.0, 1000.0, 50);
  std::vector<std::complex<double>> h;
  for (double fi : f) h.push_back(unstable.frequencyResponse(fi));
  FitOptions o;
  o.numerator_order = 0;
  o.denominator_order = 2;
  o.zoh_correction = false;
  try {
    fitTransferFunction(f, h, std::vector<double>(f.size(), 1.0), o);
    ADD_FAILURE() << "an unstable fit was accepted";
  } catch (const FitError& e) {
    EXPECT_NE(std::string(e.what()).find("unstable: pole at 10"), std::string::npos) << e.what();
  }
  o.numerator_order = 3;
  try {
    fitTransferFunction(f, h, std::vector<double>(f.size(), 1.0), o);
    ADD_FAILURE() << "an improper order was accepted";
  } catch (const FitError& e) {
    EXPECT_NE(std::string(e.what()).find("improper"), std::string::npos) << e.what();
  }
  // Coherence too low everywhere: nothing to fit.
  o.numerator_order = 0;
  EXPECT_THROW(fitTransferFunction(f, h, std::vector<double>(f.size(), 0.1), o), FitError);
}

TEST(CombineRuns, TwoRunsGiveThe2x2PlantEvenWhenBothInputsMove) {
  // Closed loop: the other loop reacts, so both inputs move in each run. Y = G U with the runs as columns.
  const std::complex<double> g[2][2] = {{{2.0, -1.0}, {0.01, 0.02}}, {{-0.003, 0.001}, {1.5, 0.5}}};
  const std::complex<double> u[2][2] = {{{1.0, 0.0}, {0.2, -0.1}}, {{-0.1, 0.05}, {0.9, 0.3}}};  // u[in][run]
  std::array<RunResponse, 2> runs;
  for (int run = 0; run < 2; ++run) {
    runs[run].excited_axis = run;
    runs[run].frequency = {10.0};
    for (int a = 0; a < 2; ++a) {
      runs[run].to_u[a] = {u[a][run]};
      runs[run].to_y[a] = {g[a][0] * u[0][run] + g[a][1] * u[1][run]};
      runs[run].coherence[a] = {1.0};
      runs[run].relative_std[a] = {0.0};
    }
  }
  const PlantResponse p = combineRuns(runs[0], runs[1]);
  for (int o = 0; o < 2; ++o)
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(std::abs(p.g[o][i][0] - g[o][i]), 0.0, 1e-12) << o << i;
  EXPECT_THROW(combineRuns(runs[1], runs[0]), std::invalid_argument);
  runs[1].frequency = {11.0};
  EXPECT_THROW(combineRuns(runs[0], runs[1]), std::invalid_argument);
}

TEST(CouplingLevel, IsTheMedianRatioInDbOverCoherentPoints) {
  const std::vector<std::complex<double>> direct{1.0, 1.0, 1.0, 1.0};
  const std::vector<std::complex<double>> cross{0.01, 0.001, 0.00316227766, 0.5};
  EXPECT_NEAR(couplingLevelDb(cross, direct, {1.0, 1.0, 1.0, 0.1}, 0.5), -50.0, 1e-6);  // median of -40, -60, -50
}

TEST(Identification, MultisineRunsOnTheSimulatorMatchItsTruePlantAndCoupling) {
  // Given the simulator with only seeded mismatch (seed 1) and cross-coupling, When a 0.5 s multisine of 0.5 V
  // is played open loop on each axis at a 5 V bias (4 periods, 2 transient), Then the fit matches the TRUE
  // plants within the 1 % and 1 deg from 1 Hz to 2 kHz, and the coupling levels are -50 / -45 dB within
  // 0.2 dB.
  constexpr double kMagTolPct = 1.0, kPhaseTolDeg = 1.0, kCouplingTolDb = 0.2;
  const xystage_driver::SimulatorConfig c = mismatchOnly(1);
  xystage_driver::SimulatorConfig biased = c;
  biased.initial_voltage = {5.0, 5.0};
  xystage_driver::SimulatedStage stage(biased);
  const ExcitationSpec spec = shortMultisine(0.5);
  const RunResponse rx = estimateRun(simulateOpenLoopRun(stage, spec, 0, {5.0, 5.0}));
  const RunResponse ry = estimateRun(simulateOpenLoopRun(stage, spec, 1, {5.0, 5.0}));
  EXPECT_EQ(rx.averages, 2);
  const PlantResponse p = combineRuns(rx, ry);
  for (int a = 0; a < 2; ++a) {
    const FitResult fit = fitTransferFunction(p.frequency, p.g[a][a], p.coherence[a][a]);
    const auto [mag, ph] = errorAgainst(fit.model, stage.truePlant(a));
    EXPECT_LT(mag, kMagTolPct) << "axis " << a;
    EXPECT_LT(ph, kPhaseTolDeg) << "axis " << a;
    std::printf("axis %d: max error vs true plant 1 Hz-2 kHz %.3g %% %.3g deg (%s)\n", a, mag, ph, fit.summary.c_str());
  }
  const double yx = couplingLevelDb(p.g[1][0], p.g[0][0], p.coherence[1][0], 0.9);
  const double xy = couplingLevelDb(p.g[0][1], p.g[1][1], p.coherence[0][1], 0.9);
  EXPECT_NEAR(yx, -50.0, kCouplingTolDb);
  EXPECT_NEAR(xy, -45.0, kCouplingTolDb);
}

TEST(Identification, AnUnstableNearCancellingPairFromNoiseIsReflectedAndTheFitStaysAccurate) {
  // Given the simulator with seeded mismatch (seed 2), sensor noise and quantisation, When a 4 V multisine
  // (1 Hz - 2 kHz, 1 s x 5, 1 transient: stage_identify's largest amplitude) is fitted 3/4, Then SK alone puts a
  // near-cancelling pair in the right half-plane (this case was refused with "unstable: pole at 1.07+3944j rad/s"
  // before the reflection), and the kept fit is stable with its DC gain within kDcTolPct and its response within
  // kMagTolPct / kPhaseTolDeg of the TRUE plant up to 1 kHz.
  constexpr double kDcTolPct = 0.5, kMagTolPct = 2.0, kPhaseTolDeg = 2.0;
  xystage_driver::SimulatorConfig c = mismatchOnly(2);
  c.noise.enabled = c.quantisation.enabled = true;
  c.initial_voltage = {5.0, 5.0};
  xystage_driver::SimulatedStage stage(c);
  ExcitationSpec spec;
  spec.kind = ExcitationKind::kMultisine;
  spec.amplitude = 4.0;
  spec.f_min = 1.0;
  spec.f_max = 2000.0;
  spec.period = 1.0;
  spec.periods = 5;
  spec.transient_periods = 1;
  const RunResponse rx = estimateRun(simulateOpenLoopRun(stage, spec, 0, {5.0, 5.0}));
  const RunResponse ry = estimateRun(simulateOpenLoopRun(stage, spec, 1, {5.0, 5.0}));
  const PlantResponse p = combineRuns(rx, ry);
  int reflected = 0;
  for (int a = 0; a < 2; ++a) {
    const FitResult fit = fitTransferFunction(p.frequency, p.g[a][a], p.coherence[a][a]);
    reflected += fit.reflected_poles;
    for (auto pole : fit.poles) EXPECT_LT(pole.real(), 0.0) << "axis " << a;
    const TransferFunction truth = stage.truePlant(a);
    EXPECT_NEAR(fit.model.dcGain() / truth.dcGain(), 1.0, kDcTolPct / 100.0) << "axis " << a;
    double mag = 0.0, ph = 0.0;
    for (double f : logGrid(1.0, 1000.0, 300)) {
      const std::complex<double> r = fit.model.frequencyResponse(f) / truth.frequencyResponse(f);
      mag = std::max(mag, 100.0 * std::abs(std::abs(r) - 1.0));
      ph = std::max(ph, std::abs(std::arg(r)) * kRadToDeg);
    }
    EXPECT_LT(mag, kMagTolPct) << "axis " << a;
    EXPECT_LT(ph, kPhaseTolDeg) << "axis " << a;
    std::printf("axis %d: %d pole(s) reflected; vs true plant 1 Hz-1 kHz %.3g %% %.3g deg (%s)\n", a,
                fit.reflected_poles, mag, ph, fit.summary.c_str());
  }
  EXPECT_GE(reflected, 1) << "the case no longer exercises the reflection: pick another seed";
}

TEST(Identification, OnTheSimulatorDefaultsTheDcGainIsHeldAtTheDatasNotAnAbsurdOne) {
  // Given the simulator's DEFAULTS (hysteresis, creep, noise, quantisation; seed 1, rested at 0 V) and
  // stage_identify's settings (1 s after the step to the 5 V bias, multisine 1 Hz-2 kHz, 4 V, 1 s x 5, 1
  // transient), When Gxx and Gyy are fitted, Then no fit has a pole below the floor (0.2 x the lowest fitted
  // angular frequency: the free fit put one at ~1e-8 rad/s and a DC gain of ~1e8 um/V): Gxx's DC gain is held at the
  // data's low-frequency asymptote, within 10 % of the true linear plant's, every pole in the LHP above the floor;
  // Gyy (hysteresis lag on flat lowest lines) still wants a pole at the origin: its DC gain is held too (within
  // 10 % of the true one), and the fit says so with a warning.
  constexpr double kDcTolFraction = 0.10;
  xystage_driver::SimulatorConfig d;
  d.seed = 1;
  ExcitationSpec spec;
  spec.kind = ExcitationKind::kMultisine;
  spec.amplitude = 4.0;
  spec.f_min = 1.0;
  spec.f_max = 2000.0;
  spec.period = 1.0;
  spec.periods = 5;
  spec.transient_periods = 1;
  xystage_driver::SimulatedStage stage(d);
  constexpr std::size_t kRestSamples = 20000;  // 1 s at the bias, the IDENTIFY goal's default rest
  const RunResponse rx = estimateRun(simulateOpenLoopRun(stage, spec, 0, {5.0, 5.0}, kRestSamples));
  const RunResponse ry = estimateRun(simulateOpenLoopRun(stage, spec, 1, {5.0, 5.0}, kRestSamples));
  const PlantResponse p = combineRuns(rx, ry);
  const FitOptions o;
  const double floor = o.min_pole_fraction * 2 * M_PI * p.frequency.front();
  const FitResult x = fitTransferFunction(p.frequency, p.g[0][0], p.coherence[0][0], o);
  EXPECT_GT(x.dc_anchor, 0.0) << "the free fit was expected to need the DC gain held: " << x.summary;
  EXPECT_NEAR(x.model.dcGain(), x.dc_anchor, 1e-9 * x.dc_anchor);
  const double true_dc = stage.truePlant(0).dcGain();
  EXPECT_NEAR(x.model.dcGain(), true_dc, kDcTolFraction * true_dc);
  for (std::complex<double> pole : x.poles) {
    EXPECT_LT(pole.real(), 0.0);
    EXPECT_GE(std::abs(pole), floor);
  }
  std::printf("Gxx on defaults: DC %.4f um/V (true linear %.4f), %s\n", x.model.dcGain() * 1e6, true_dc * 1e6,
              x.summary.c_str());
  const FitResult y = fitTransferFunction(p.frequency, p.g[1][1], p.coherence[1][1], o);
  const double true_dc_y = stage.truePlant(1).dcGain();
  EXPECT_NEAR(y.model.dcGain(), true_dc_y, kDcTolFraction * true_dc_y);
  EXPECT_TRUE(y.slow_pole_warning) << y.summary;
  EXPECT_NE(y.summary.find("WARNING: the slowest pole"), std::string::npos) << y.summary;
  for (std::complex<double> pole : y.poles) EXPECT_LT(pole.real(), 0.0);
  std::printf("Gyy on defaults: DC %.4f um/V (true linear %.4f), %s\n", y.model.dcGain() * 1e6, true_dc_y * 1e6,
              y.summary.c_str());
}

TEST(Identification, NoiseLowersTheCoherenceOfTheWeakCrossChannelFirst) {
  // Given 1 nm rms sensor noise, the direct channel (um) keeps gamma^2 near 1 and the -50 dB cross channel
  // (nm) loses coherence; the estimate's spread across periods is stated (relative_std > 0).
  xystage_driver::SimulatorConfig c = mismatchOnly(2);
  c.noise.enabled = true;
  c.initial_voltage = {5.0, 5.0};
  xystage_driver::SimulatedStage stage(c);
  ExcitationSpec spec = shortMultisine(0.5);
  spec.period = 0.2;
  spec.f_min = 5.0;
  spec.periods = 10;
  spec.transient_periods = 5;
  const RunResponse rx = estimateRun(simulateOpenLoopRun(stage, spec, 0, {5.0, 5.0}));
  double direct = 1.0, cross = 1.0, spread = 0.0;
  for (std::size_t b = 0; b < rx.frequency.size(); ++b) {
    if (rx.frequency[b] > 200.0) break;
    direct = std::min(direct, rx.coherence[0][b]);
    cross = std::min(cross, rx.coherence[1][b]);
    spread = std::max(spread, rx.relative_std[0][b]);
  }
  EXPECT_GT(direct, 0.99);
  EXPECT_LT(cross, direct - 0.05);
  EXPECT_GT(spread, 0.0);
  EXPECT_LT(spread, 0.03);
}

TEST(Identification, WelchEstimateOfAPrbsRunIsCloseToTheTruePlantBelowTheResonance) {
  // H1 with Hann windows smooths G over about 3 bins (leakage bias where |G| changes fast across a bin: the
  // 2 Hz pole at the low end, the resonance above), weighted by the input spectrum, which for a shuffled (not
  // maximum-length) binary sequence is not flat: from 50 to 300 Hz on 0.5 s segments it is within 6 %, 3 deg
  // (the periodic estimator of a multisine has no such bias: use that one for the plant file).
  constexpr double kMagTol = 0.06, kPhaseTolDeg = 3.0;
  xystage_driver::SimulatorConfig c = mismatchOnly(3);
  c.initial_voltage = {5.0, 5.0};
  xystage_driver::SimulatedStage stage(c);
  ExcitationSpec spec = shortMultisine(0.5);
  spec.kind = ExcitationKind::kPrbs;
  spec.f_min = 10.0;
  spec.period = 0.5;
  spec.periods = 5;
  spec.transient_periods = 2;  // 1 s: the slowest pole (77 ms) settled
  const RunResponse rx = estimateRun(simulateOpenLoopRun(stage, spec, 0, {5.0, 5.0}));
  EXPECT_NE(rx.method.find("H1 Welch"), std::string::npos);
  const DiscreteStateSpace d = DiscreteStateSpace::zeroOrderHold(stage.truePlant(0), kTs);
  const std::vector<std::complex<double>> g = rx.column(0);
  int checked = 0;
  for (std::size_t b = 0; b < rx.frequency.size() && rx.frequency[b] <= 300.0; ++b) {
    if (rx.frequency[b] < 50.0) continue;
    ++checked;
    const std::complex<double> r = g[b] / xystage_control::discreteFrequencyResponse(d, rx.frequency[b], kTs);
    EXPECT_NEAR(std::abs(r), 1.0, kMagTol) << rx.frequency[b] << " Hz";
    EXPECT_NEAR(std::arg(r) * kRadToDeg, 0.0, kPhaseTolDeg) << rx.frequency[b] << " Hz";
  }
  EXPECT_GT(checked, 10);
}

TEST(Tuning, NotchesGoOnALightlyDampedResonanceAboveTheCrossoverAndRaiseTheGainMargin) {
  // Given a plant with a 1 kHz, zeta 0.02 resonance (a payload mode) and a 20 Hz pole, When tuned by the default rule
  // with --notch, Then notch1 sits at the resonance (within 1 %), the crossover and phase margin are the design's,
  // and the gain margin is higher than without the notch.
  const double wr = 2 * M_PI * 1000.0, zr = 0.02, wp = 2 * M_PI * 20.0, k = 3.7e-6;
  const TransferFunction g({k * wp * wr * wr},
                           {1.0, wp + 2 * zr * wr, wr * wr + 2 * zr * wr * wp, wp * wr * wr});
  const std::array<TransferFunction, 2> plants{g, g};
  TuneOptions o;
  const auto plain = tunePlant(plants, kTs, o);
  o.notches = true;
  const auto notched = tunePlant(plants, kTs, o);
  EXPECT_NEAR(notched[0].gains.notches[0].frequency, 1000.0, 10.0);
  EXPECT_FALSE(notched[0].gains.notches[1].enabled());
  EXPECT_NEAR(notched[0].margins.crossover_frequency, 100.0, 1.0);
  EXPECT_NEAR(notched[0].margins.phase_margin, 65.0, 1.0);
  EXPECT_GT(notched[0].margins.gain_margin, plain[0].margins.gain_margin + 6.0);
  std::printf("gain margin without notch %.1f dB, with %.1f dB (%s)\n", plain[0].margins.gain_margin,
              notched[0].margins.gain_margin, notched[0].notes[0].c_str());
}

TEST(CommandLine, ReadsFlagsValuesAndPositionalsAndNamesTheFlagOfABadValue) {
  const char* argv[] = {"tool", "runs/", "--out", "a.yaml", "--gain", "-2.5e-1", "--plays", "12", "--notch", "--gain"};
  CommandLine args(10, const_cast<char**>(argv));
  ASSERT_TRUE(args.next());
  EXPECT_TRUE(args.isPositional());
  EXPECT_EQ(args.current(), "runs/");
  ASSERT_TRUE(args.next());
  EXPECT_TRUE(args.is("--out"));
  EXPECT_EQ(args.value(), "a.yaml");
  ASSERT_TRUE(args.next());
  EXPECT_DOUBLE_EQ(args.number(), -0.25);  // a value may start with '-'
  ASSERT_TRUE(args.next());
  EXPECT_EQ(args.integer(), 12);
  ASSERT_TRUE(args.next());
  EXPECT_FALSE(args.isPositional());
  EXPECT_TRUE(args.is("--notch"));
  ASSERT_TRUE(args.next());
  try {
    args.value();
    FAIL() << "the last flag has no value";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "--gain needs a value");
  }
  EXPECT_FALSE(args.next());

  const char* bad[] = {"tool", "--gain", "1.5x", "--plays", "3.5", "--gain", "nan"};
  CommandLine b(7, const_cast<char**>(bad));
  ASSERT_TRUE(b.next());
  try {
    b.number();
    FAIL() << "'1.5x' is not a number";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "--gain needs a number, not '1.5x'");
  }
  ASSERT_TRUE(b.next());
  EXPECT_THROW(b.integer(), std::invalid_argument);
  ASSERT_TRUE(b.next());
  EXPECT_THROW(b.number(), std::invalid_argument);  // not finite
}
