// Tier-1 tests of the plant models against the paper's Eqs. (37)-(38) and closed forms.
#include <cmath>
#include <complex>

#include <gtest/gtest.h>

#include "xystage_driver/linear_plant.h"

using xystage_driver::DiscreteStateSpace;
using xystage_driver::TransferFunction;

namespace {
constexpr double kTs = 50e-6;     // s, the paper's sample period
constexpr double kRelTol = 1e-3;  // relative, for closed-form comparisons
}  // namespace

TEST(TransferFunction, PaperDcGainsMatchSectionV) {
  // Given Eqs. (37)-(38), Then the DC gains are the 3.715 and 3.664 um/V the paper reports.
  EXPECT_NEAR(TransferFunction::paperGxx().dcGain(), 3.715, 0.001);
  EXPECT_NEAR(TransferFunction::paperGyy().dcGain(), 3.664, 0.001);
}

TEST(TransferFunction, RejectsImproperAndNonFinite) {
  EXPECT_THROW(TransferFunction({1.0, 2.0, 3.0}, {1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(TransferFunction({NAN}, {1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(TransferFunction({1.0}, {0.0, 1.0}), std::invalid_argument);
}

TEST(ZeroOrderHold, FirstOrderLagMatchesClosedForm) {
  // Given G = a/(s + a), When discretised with ZOH, Then y[k] after a unit step is 1 - exp(-a k T).
  const double a = 2000.0;
  DiscreteStateSpace plant = DiscreteStateSpace::zeroOrderHold(TransferFunction({a}, {1.0, a}), kTs);
  double y = 0.0;
  for (int k = 0; k <= 100; ++k) {
    y = plant.step(1.0);
    const double expected = 1.0 - std::exp(-a * k * kTs);
    ASSERT_NEAR(y, expected, 1e-12) << "sample " << k;
  }
}

TEST(ZeroOrderHold, PaperPlantsKeepTheirDcGain) {
  for (const TransferFunction& tf : {TransferFunction::paperGxx(), TransferFunction::paperGyy()}) {
    DiscreteStateSpace plant = DiscreteStateSpace::zeroOrderHold(tf, kTs);
    EXPECT_NEAR(plant.dcGain(), tf.dcGain(), kRelTol * tf.dcGain());
    // A long step settles at the DC gain.
    double y = 0.0;
    for (int k = 0; k < 40000; ++k) y = plant.step(1.0);
    EXPECT_NEAR(y, tf.dcGain(), kRelTol * tf.dcGain());
  }
}

TEST(ZeroOrderHold, SinusoidalSteadyStateMatchesFrequencyResponse) {
  // Given Gxx discretised at 50 us, When driven by a 100 Hz sine long enough to settle, Then the output
  // amplitude and phase match |G(j w)| and arg G(j w) up to the ZOH's half-sample delay.
  const TransferFunction tf = TransferFunction::paperGxx();
  DiscreteStateSpace plant = DiscreteStateSpace::zeroOrderHold(tf, kTs);
  const double f = 100.0;
  const int per_period = static_cast<int>(std::round(1.0 / (f * kTs)));  // 200 samples
  double sum_sin = 0.0, sum_cos = 0.0;
  const int settle = 40 * per_period, measure = 10 * per_period;
  for (int k = 0; k < settle + measure; ++k) {
    const double t = k * kTs;
    const double y = plant.step(std::sin(2 * M_PI * f * t));
    if (k >= settle) {
      sum_sin += y * std::sin(2 * M_PI * f * t);
      sum_cos += y * std::cos(2 * M_PI * f * t);
    }
  }
  const std::complex<double> measured(2.0 * sum_sin / measure, 2.0 * sum_cos / measure);
  // ZOH of a sampled sine adds a delay of T/2 (phase -w T/2) and an amplitude factor sinc(w T/2).
  const double wt2 = M_PI * f * kTs;
  const std::complex<double> expected = tf.frequencyResponse(f) * std::polar(std::sin(wt2) / wt2, -wt2);
  EXPECT_NEAR(std::abs(measured), std::abs(expected), 0.01 * std::abs(expected));
  EXPECT_NEAR(std::arg(measured), std::arg(expected), 1.0 * M_PI / 180.0);
}
