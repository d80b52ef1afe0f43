// Tier-1 tests of the gain derivation: margins of the sampled loop computed from the frequency response of
// the ZOH-discretised identified plants (Eqs. 37-38), checked against closed forms.
#include <cmath>

#include <gtest/gtest.h>

#include "xystage_control/control/loop_design.h"

using namespace xystage_control;
using xystage_driver::DiscreteStateSpace;
using xystage_driver::TransferFunction;

namespace {
constexpr double kTs = 50e-6;
// Eqs. (37)-(38) in m/V (config/plant.yaml).
TransferFunction gxx() {
  return TransferFunction({8.01e-6, -5.932e-1, 4.794e4, 1.307e9}, {1.0, 3.206e4, 4.279e9, 2.773e13, 3.518e14});
}
TransferFunction gyy() {
  return TransferFunction({-5.221e-4, 3.847e1, -1.976e6, 3.661e10}, {1.0, 4.749e4, 4.701e9, 6.341e13, 9.992e15});
}
// The design rule of the default gains (config/controller.yaml): crossover 100 Hz, integral corner 100/5 Hz.
constexpr double kCrossover = 100.0, kIntegralRatio = 5.0;
}  // namespace

TEST(DiscreteFrequencyResponse, MatchesContinuousModelPlusHalfSampleDelay) {
  // The ZOH-discretised plant equals G(jw) e^{-jw Ts/2} to first order in w Ts.
  const DiscreteStateSpace plant = DiscreteStateSpace::zeroOrderHold(gxx(), kTs);
  for (double f : {1.0, 10.0, 100.0}) {
    const std::complex<double> expected = gxx().frequencyResponse(f) * std::polar(1.0, -M_PI * f * kTs);
    const std::complex<double> got = discreteFrequencyResponse(plant, f, kTs);
    EXPECT_NEAR(std::abs(got) / std::abs(expected), 1.0, 1e-3) << f << " Hz";
    EXPECT_NEAR(std::arg(got / expected) * 180 / M_PI, 0.0, 0.1) << f << " Hz";
  }
}

TEST(LoopMargins, PiOnAnIntegratorHasTheClosedFormPhaseMargin) {
  // Given G = K/s and C = Kp (1 + wi/s) with wi = wc/5, Then |L| = 1 at wc and PM = 90 - atan(1/5) minus the
  // half-sample ZOH delay (180 fc Ts deg) and the backward-Euler integral's half-sample lead correction.
  const double k = 50.0;
  const DiscreteStateSpace plant = DiscreteStateSpace::zeroOrderHold(TransferFunction({k}, {1.0, 0.0}), kTs);
  const PidGains g = designPi(plant, kCrossover, kIntegralRatio, kTs, PidGains{});
  EXPECT_NEAR(g.kp, 2 * M_PI * kCrossover / k / std::sqrt(1 + 1 / 25.0), 0.01 * g.kp);
  const LoopMargins m = computeMargins(PidParameters::make(g, kTs), plant, kTs);
  EXPECT_NEAR(m.crossover_frequency, kCrossover, 0.5);
  const double expected_pm = 90.0 - std::atan(1.0 / kIntegralRatio) * 180 / M_PI - 180.0 * kCrossover * kTs;
  EXPECT_NEAR(m.phase_margin, expected_pm, 0.5);
}

TEST(DefaultGains, DerivedFromEquations37And38HaveTheStatedMargins) {
  // The default rule (config/controller.yaml, README): crossover 100 Hz, PI zero as high as a 65 deg phase margin
  // allows. The figures written in the README: integral corners 38.7 Hz (X) and 67.4 Hz (Y), gain margins
  // 39.8 dB (X, at 4.07 kHz) and 27.3 dB (Y, at 1.69 kHz), peak sensitivity below 1.1.
  struct Case {
    TransferFunction tf;
    double corner, gm, fp;
  };
  for (const Case& c : {Case{gxx(), 38.7, 39.8, 4068.0}, Case{gyy(), 67.4, 27.3, 1691.0}}) {
    const DiscreteStateSpace plant = DiscreteStateSpace::zeroOrderHold(c.tf, kTs);
    PidGains limits;
    limits.output_min = 0.0;
    limits.output_max = 10.0;
    double ratio = 0.0;
    const PidGains g = designPiForPhaseMargin(plant, kCrossover, 65.0, kTs, limits, &ratio);
    EXPECT_NEAR(kCrossover / ratio, c.corner, 0.2);
    EXPECT_NEAR(g.ki / g.kp / (2 * M_PI), c.corner, 0.2);
    const LoopMargins m = computeMargins(PidParameters::make(g, kTs), plant, kTs);
    EXPECT_NEAR(m.crossover_frequency, kCrossover, 0.5);
    EXPECT_EQ(m.gain_crossings, 1);
    EXPECT_NEAR(m.phase_margin, 65.0, 0.2);
    EXPECT_NEAR(m.gain_margin, c.gm, 0.3);
    EXPECT_NEAR(m.phase_crossover_frequency, c.fp, 0.02 * c.fp);
    EXPECT_LT(m.peak_sensitivity, 1.1);
  }
}

TEST(DefaultGains, RatioFiveDesignLeavesMoreMarginThanNeeded) {
  // The plain rule w_i = w_c / 5 would leave 74.7 deg (X) and 87.4 deg (Y): Gyy has phase to spare at 100 Hz, which
  // the phase-margin rule spends on low-frequency gain instead.
  struct Case {
    TransferFunction tf;
    double pm;
  };
  for (const Case& c : {Case{gxx(), 74.7}, Case{gyy(), 87.4}}) {
    const DiscreteStateSpace plant = DiscreteStateSpace::zeroOrderHold(c.tf, kTs);
    const PidGains g = designPi(plant, kCrossover, kIntegralRatio, kTs, PidGains{});
    EXPECT_NEAR(computeMargins(PidParameters::make(g, kTs), plant, kTs).phase_margin, c.pm, 0.5);
  }
}

TEST(DefaultGains, ImpossibleMarginIsRejected) {
  const DiscreteStateSpace plant = DiscreteStateSpace::zeroOrderHold(gyy(), kTs);
  EXPECT_THROW(designPiForPhaseMargin(plant, 2000.0, 65.0, kTs, PidGains{}), std::invalid_argument);
}

TEST(DefaultGains, LinearClosedLoopStepIsFastEnoughForFig21) {
  // Given the derived X gains on the nominal discretised Gxx without saturation, When the reference steps by
  // 50 nm (small enough never to saturate), Then the position reaches 63.2 % in well under 15 ms.
  const DiscreteStateSpace nominal = DiscreteStateSpace::zeroOrderHold(gxx(), kTs);
  PidGains limits;
  limits.output_min = -1e3;
  limits.output_max = 1e3;
  AxisPid pid(PidParameters::make(designPiForPhaseMargin(nominal, kCrossover, 65.0, kTs, limits), kTs));
  DiscreteStateSpace plant = nominal;
  double y = 0.0;
  int k63 = -1;
  for (int k = 0; k < 2000 && k63 < 0; ++k) {
    const double u = pid.update(50e-9, y, 0.0).output;
    y = plant.step(u);
    if (y >= 50e-9 * (1 - std::exp(-1.0))) k63 = k;
  }
  ASSERT_GE(k63, 0);
  EXPECT_LT(k63 * kTs, 15e-3);
  EXPECT_LT(k63 * kTs, 3e-3);  // ~1/(2 pi 100 Hz) = 1.6 ms for a 100 Hz crossover
}

// Issue 11 item 2a: the gains dynamic_reconfigure offers are checked on the nominal plant before the loop gets them.
TEST(MarginCheck, DefaultGainsPassAndTheIssuesGainsAreRefusedWithTheirMargins) {
  PidGains limits;
  limits.output_min = 0.0;
  limits.output_max = 10.0;
  const DiscreteStateSpace px = DiscreteStateSpace::zeroOrderHold(gxx(), kTs);
  const DiscreteStateSpace py = DiscreteStateSpace::zeroOrderHold(gyy(), kTs);
  for (const DiscreteStateSpace* p : {&px, &py}) {
    const PidGains g = designPiForPhaseMargin(*p, kCrossover, 65.0, kTs, limits);
    EXPECT_EQ(marginShortfall(computeMargins(PidParameters::make(g, kTs), *p, kTs), MarginRequirement{}), "");
  }
  PidGains wild = limits;  // kp 1e9 V/m, ki 1e12 V/(m s): inside the old .cfg ranges, 81x / 1094x the defaults
  wild.kp = 1.0e9;
  wild.ki = 1.0e12;
  // X: 39.8 dB of gain margin minus 20 log10(1e9 / 1.239e7) = 38.1 dB leaves ~1.7 dB, below the 6 dB floor.
  const LoopMargins mx = computeMargins(PidParameters::make(wild, kTs), px, kTs);
  EXPECT_NEAR(mx.gain_margin, 1.7, 0.5);
  const std::string why_x = marginShortfall(mx, MarginRequirement{});
  EXPECT_NE(why_x.find("too little stability margin"), std::string::npos) << why_x;
  EXPECT_NE(why_x.find("gain margin 1."), std::string::npos) << why_x;
  // Y: 27.3 dB minus 60.8 dB: |L| > 1 at the phase crossover, an unstable closed loop.
  const LoopMargins my = computeMargins(PidParameters::make(wild, kTs), py, kTs);
  EXPECT_LT(my.gain_margin, 0.0);
  const std::string why_y = marginShortfall(my, MarginRequirement{});
  EXPECT_NE(why_y.find("would be unstable"), std::string::npos) << why_y;
  EXPECT_NE(why_y.find("required: phase margin >= 30 deg, gain margin >= 6 dB"), std::string::npos) << why_y;
}

TEST(MarginCheck, AtTheMinimumPassesJustBelowIsRefused) {
  LoopMargins m;
  m.phase_margin = 30.0;
  m.gain_margin = 6.0;
  EXPECT_EQ(marginShortfall(m, MarginRequirement{}), "");
  m.phase_margin = 29.9;
  EXPECT_NE(marginShortfall(m, MarginRequirement{}), "");
  m.phase_margin = 45.0;
  m.gain_margin = 5.9;
  EXPECT_NE(marginShortfall(m, MarginRequirement{}), "");
}
