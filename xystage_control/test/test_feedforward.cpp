// Tier-1 tests of the inversion-based feedforward, Eqs. (39)-(42), against time-domain simulation of the
// discretised plant and against the closed-form Fourier series of a triangle.
#include <cmath>

#include <gtest/gtest.h>

#include "xystage_control/control/feedforward.h"
#include "xystage_control/control/loop_design.h"

using namespace xystage_control;
using xystage_driver::DiscreteStateSpace;
using xystage_driver::TransferFunction;

namespace {
constexpr double kTs = 50e-6;
TransferFunction gxx() {
  return TransferFunction({8.01e-6, -5.932e-1, 4.794e4, 1.307e9}, {1.0, 3.206e4, 4.279e9, 2.773e13, 3.518e14});
}
TransferFunction gyy() {
  return TransferFunction({-5.221e-4, 3.847e1, -1.976e6, 3.661e10}, {1.0, 4.749e4, 4.701e9, 6.341e13, 9.992e15});
}
constexpr double kDacLsb = 10.0 / 65535.0;  // V, 16-bit DAC over 0-10 V

double quantise(double v) {
  return std::round(v / kDacLsb) * kDacLsb;
}

/// l1 norm of the plant's impulse response: the worst-case gain from a bounded input error to the output.
double impulseResponseL1(DiscreteStateSpace plant, int samples) {
  plant.reset();
  double sum = std::abs(plant.step(1.0));
  for (int k = 1; k < samples; ++k) sum += std::abs(plant.step(0.0));
  return sum;
}
}  // namespace

TEST(InverseModel, StaticInputIsPositionOverDcGain) {
  const InverseModel x(gxx(), kTs);
  EXPECT_NEAR(x.dcGain(), 3.715e-6, 1e-9);
  EXPECT_NEAR(x.staticInput(18.575e-6), 5.0, 1e-3);  // a / G(0)
}

TEST(InverseModel, SineFeedforwardAloneReproducesTheSineThroughTheNominalPlant) {
  // Given the 5 um p-p, 10 Hz sine of Table VI and its Eq. (40) input, quantised by the 16-bit DAC, When the input
  // drives the ZOH-discretised nominal plant from the steady state of the offset, Then after the transient (the
  // slowest pole of Gxx is 12.7 rad/s: 1.5 s is 19 time constants) the position equals the sine within
  // ||g||_1 * LSB/2, the worst case of the DAC rounding through the plant (0.3 nm), plus 1e-12 m numerics.
  for (const TransferFunction& tf : {gxx(), gyy()}) {
    const InverseModel inverse(tf, kTs);
    const PeriodicSignal path{20e-6, {{10.0, 2.5e-6, 0.0}}};
    const PeriodicSignal input = inverse.invert(path);
    DiscreteStateSpace plant = DiscreteStateSpace::zeroOrderHold(tf, kTs);
    const double bound = impulseResponseL1(plant, 400000) * kDacLsb / 2.0 + 1e-12;
    EXPECT_LT(bound, 0.5e-9);
    plant.setSteadyState(quantise(input.offset));
    double worst = 0.0;
    for (int k = 0; k < 60000; ++k) {
      const double y = plant.step(quantise(input.evaluate(k * kTs)));
      if (k * kTs > 1.5) worst = std::max(worst, std::abs(y - path.evaluate(k * kTs)));
    }
    EXPECT_LT(worst, bound);
    // Without the inversion (u = p / G(0)), the 10 Hz sine would be off by far more: Gxx has lost 80 % of its
    // gain at 10 Hz. This is what the feedforward buys.
  }
}

TEST(InverseModel, InverseOfEq40HasTheDocumentedMagnitudeAndPhase) {
  // Eq. (40): b / |G(i w)| sin(w t - phi), phi = angle G(i w). At 10 Hz |Gxx| = 0.737 um/V and phi = -79.0 deg
  // (continuous model), so 2.5 um needs 3.39 V leading the position by 79 deg.
  const InverseModel inverse(gxx(), kTs);
  const PeriodicSignal input = inverse.invert(PeriodicSignal{0.0, {{10.0, 2.5e-6, 0.0}}});
  ASSERT_EQ(input.terms.size(), 1u);
  EXPECT_NEAR(input.terms[0].amplitude, 2.5 / 0.7367, 0.005);
  EXPECT_NEAR(input.terms[0].phase * 180 / M_PI, 78.99 + 0.09, 0.05);  // + half-sample ZOH delay
}

TEST(TriangleSeries, ConvergesToTheTriangleWithTheClosedFormTail) {
  // sum over k > 2N-1 of 8/(pi^2 k^2) bounds the truncation error of N odd harmonics.
  const int n = 50;
  const PeriodicSignal s = triangleSeries(1.0, 2.0, 1.0, n);
  double tail = 0.0;
  for (int k = 2 * n + 1; k < 200001; k += 2) tail += 8.0 / (M_PI * M_PI * k * k);
  tail += 8.0 / (M_PI * M_PI) / (2.0 * 200000);  // integral bound of the rest of the sum
  double worst = 0.0;
  for (int i = 0; i <= 1000; ++i) {
    const double t = i / 1000.0;
    worst = std::max(worst, std::abs(s.evaluate(t) - (1.0 + 2.0 * unitTriangle(2 * M_PI * t))));
  }
  EXPECT_LE(worst, 2.0 * tail + 1e-12);
  EXPECT_GT(worst, 0.5 * 2.0 * tail);  // and the bound is tight: the error is at the corners
  // The first coefficients are those of Eq. (41): 8/pi^2, -8/(9 pi^2), 8/(25 pi^2) times the amplitude.
  EXPECT_NEAR(s.terms[0].amplitude, 2.0 * 8 / (M_PI * M_PI), 1e-12);
  EXPECT_NEAR(s.terms[1].amplitude, -2.0 * 8 / (9 * M_PI * M_PI), 1e-12);
  EXPECT_NEAR(s.terms[2].frequency, 5.0, 1e-12);
}
