// Tier-1 tests of the simulator's building blocks against closed forms.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_driver/plant_effects.h"
#include "xystage_driver/simulated_stage.h"
#include "xystage_params/config_error.h"

using namespace xystage_driver;

TEST(PolynomialRoots, RecoversKnownRootsAndRebuildsThePolynomial) {
  // Given (s + 2)(s^2 + 2 s + 5) = s^3 + 4 s^2 + 9 s + 10, Then the roots are -2 and -1 +- 2j.
  const auto roots = polynomialRoots({1.0, 4.0, 9.0, 10.0});
  ASSERT_EQ(roots.size(), 3u);
  int found = 0;
  for (const auto& r : roots) {
    if (std::abs(r - std::complex<double>(-2.0, 0.0)) < 1e-9) ++found;
    if (std::abs(r - std::complex<double>(-1.0, 2.0)) < 1e-9) ++found;
    if (std::abs(r - std::complex<double>(-1.0, -2.0)) < 1e-9) ++found;
  }
  EXPECT_EQ(found, 3);
  const auto p = polynomialFromRoots(roots, 1.0);
  const std::vector<double> expected{1.0, 4.0, 9.0, 10.0};
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(p[i], expected[i], 1e-9);
}

TEST(PolynomialRoots, PaperDenominatorRoundTripsWithTinyRelativeError) {
  const auto den = TransferFunction::paperGxx().denominator();
  const auto rebuilt = polynomialFromRoots(polynomialRoots(den), den.front());
  for (std::size_t i = 0; i < den.size(); ++i) EXPECT_NEAR(rebuilt[i], den[i], 1e-9 * std::abs(den[i]));
}

// The rule: every pole with Re < 0 strictly; a pole on the axis or to its right is refused.
TEST(StablePlant, PaperPlantsAreAcceptedAndAPoleAtPlusOneRadPerSecondIsRefusedNamingTheDenominator) {
  EXPECT_NO_THROW(requireStablePlant(TransferFunction::paperGxx()));
  EXPECT_NO_THROW(requireStablePlant(TransferFunction::paperGyy()));
  EXPECT_NO_THROW(requireStablePlant(TransferFunction({1.0}, {1.0, 1e-9})));  // pole at -1e-9 rad/s: stable
  try {
    requireStablePlant(TransferFunction({1.0}, {1.0, 3.0, -4.0}));  // (s + 4)(s - 1): a pole at +1 rad/s
    FAIL() << "a pole at +1 rad/s was accepted";
  } catch (const xystage_params::ConfigError& e) {
    EXPECT_EQ(e.fields(), std::vector<std::string>{"denominator"});
    EXPECT_NE(e.rule().find("pole at s = 1 "), std::string::npos) << e.rule();
  }
  EXPECT_THROW(requireStablePlant(TransferFunction({1.0}, {1.0, 0.0})), xystage_params::ConfigError);  // integrator
  EXPECT_THROW(requireStablePlant(TransferFunction({1.0}, {1.0, 0.0, 4.0})), xystage_params::ConfigError);   // +-2j
  EXPECT_THROW(requireStablePlant(TransferFunction({1.0}, {1.0, -2.0, 5.0})), xystage_params::ConfigError);  // 1 +- 2j
  // Eq. (37)'s denominator with its constant term negated (reliability_params' case): one pole at ~ +12.7 rad/s.
  EXPECT_THROW(requireStablePlant(TransferFunction({1.0}, {1.0, 3.206e4, 4.279e9, 2.773e13, -3.518e14})),
               xystage_params::ConfigError);
}

TEST(StablePlant, SimulatorConfigRefusesAnUnstableNominalNamingTheAxis) {
  SimulatorConfig c;
  EXPECT_NO_THROW(c.validate());
  c.nominal[kAxisY] = TransferFunction({1e-6}, {1.0, 3.0, -4.0});
  try {
    c.validate();
    FAIL() << "an unstable nominal plant was accepted";
  } catch (const xystage_params::ConfigError& e) {
    EXPECT_EQ(e.fields(), std::vector<std::string>{"nominal[1].denominator"});
  }
}

TEST(Mismatch, ChangesDcGainAndPolesWithinTheConfiguredBoundsAndIsSeeded) {
  const TransferFunction nominal = paperPlantSi(kAxisX);
  MismatchConfig config;  // 3 % gain, 3 % poles, 5 % zeros
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::mt19937_64 random(seed);
    const TransferFunction perturbed = perturbTransferFunction(nominal, config, random);
    const double change = perturbed.dcGain() / nominal.dcGain() - 1.0;
    EXPECT_GE(std::abs(change), 0.5 * config.dc_gain - 1e-12) << "seed " << seed;
    EXPECT_LE(std::abs(change), config.dc_gain + 1e-12) << "seed " << seed;
    auto p0 = polynomialRoots(nominal.denominator());
    auto p1 = polynomialRoots(perturbed.denominator());
    auto by_magnitude = [](auto a, auto b) { return std::abs(a) < std::abs(b); };
    std::sort(p0.begin(), p0.end(), by_magnitude);
    std::sort(p1.begin(), p1.end(), by_magnitude);
    for (std::size_t i = 0; i < p0.size(); ++i) {
      const double ratio = std::abs(p1[i]) / std::abs(p0[i]) - 1.0;
      EXPECT_LE(std::abs(ratio), config.pole_shift + 1e-9);
      EXPECT_GE(std::abs(ratio), 0.5 * config.pole_shift - 1e-9);
      EXPECT_LT(p1[i].real(), 0.0) << "perturbed plant must stay stable";
    }
    std::mt19937_64 again(seed);
    EXPECT_EQ(perturbTransferFunction(nominal, config, again).denominator(), perturbed.denominator());
  }
}

TEST(Hysteresis, MajorLoopHasTheConfiguredWidthAndUnitGainTurningPoints) {
  // Given a PI operator with loop width 12 % over 0..10 V, When a full triangle is applied twice,
  // Then the second loop's maximal vertical width is 0.12 x stroke and the turning points are (0,0), (10,10).
  const double rho = 0.12;
  HysteresisOperator h(rho, 16, 0.0, 10.0);
  const int n = 2000;
  std::vector<double> up(n + 1), down(n + 1);
  EXPECT_NEAR(h.apply(0.0), 0.0, 1e-12);
  for (int cycle = 0; cycle < 2; ++cycle) {
    for (int i = 0; i <= n; ++i) up[i] = h.apply(10.0 * i / n);
    for (int i = n; i >= 0; --i) down[i] = h.apply(10.0 * i / n);
  }
  double width = 0.0;
  for (int i = 0; i <= n; ++i) width = std::max(width, down[i] - up[i]);
  EXPECT_NEAR(up[n], 10.0, 1e-9);
  EXPECT_NEAR(down[0], 0.0, 1e-9);
  EXPECT_NEAR(width / 10.0, rho, 1e-9);
  EXPECT_NEAR(down[n / 2] - up[n / 2], rho * 10.0, 1e-9);
}

TEST(Hysteresis, IsRateIndependent) {
  // The same input path sampled coarsely or finely gives the same output at common points.
  HysteresisOperator coarse(0.1, 8, 0.0, 10.0), fine(0.1, 8, 0.0, 10.0);
  for (int i = 0; i <= 10; ++i) {
    const double u = i * 0.7;
    if (i > 0)
      for (int k = 1; k <= 9; ++k) fine.apply((i - 1 + k / 10.0) * 0.7);
    EXPECT_NEAR(coarse.apply(u), fine.apply(u), 1e-12);
  }
  EXPECT_THROW(HysteresisOperator(0.4, 8, 0.0, 10.0), std::invalid_argument);
}

TEST(Creep, DriftsTheConfiguredFractionPerDecadeAndMeetsUnityAtTheReferenceTime) {
  // Given 2 %/decade creep from 10 ms to 100 s, referenced at 0.1 s.
  const double period = 5e-5;
  CreepOperator creep(0.02, 0.01, 100.0, 0.1, period);
  EXPECT_EQ(creep.lagCount(), 9);
  EXPECT_NEAR(creep.unitStepResponse(0.1), 1.0, 1e-12);
  // Then per decade within the lag span the drift is 2 % of the step (ripple of half-decade lags < 0.1 %
  // of the rate; edge effects stay below 10 % of the rate one decade inside the span).
  EXPECT_NEAR(creep.unitStepResponse(10.0) - creep.unitStepResponse(1.0), 0.02, 0.002);
  EXPECT_NEAR(creep.unitStepResponse(1.0) - creep.unitStepResponse(0.1), 0.02, 0.002);
  // And the discrete operator follows its closed form.
  double y = 0.0;
  const int steps = static_cast<int>(std::lround(1.0 / period));
  for (int k = 0; k <= steps; ++k) y = creep.apply(1.0);
  EXPECT_NEAR(y, creep.unitStepResponse(1.0), 1e-6);
}

TEST(Quantiser, SixteenBitsOverTenVoltsGivesThe153MicrovoltStep) {
  const Quantiser q(16, 0.0, 10.0);
  EXPECT_NEAR(q.step(), 10.0 / 65535.0, 1e-15);
  EXPECT_NEAR(q.apply(5.0 + 0.4 * q.step()), q.apply(5.0), 1e-15);
  EXPECT_NEAR(q.apply(-1.0), 0.0, 1e-15);
  EXPECT_NEAR(q.apply(11.0), 10.0, 1e-12);
  EXPECT_EQ(q.code(10.0), 65535u);
  const double x = 3.21;
  EXPECT_LE(std::abs(q.apply(x) - x), 0.5 * q.step() + 1e-15);
}
