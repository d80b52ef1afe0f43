// Tier-1 tests of the metrics against closed forms of first- and second-order step responses.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_control/supervision/metrics.h"

using namespace xystage_control;

namespace {
constexpr double kTs = 50e-6;
}

TEST(StepFigures, FirstOrderResponseGivesTauAndLogRatios) {
  // y = y0 + h (1 - exp(-t/tau)): time constant tau, rise 10-90 % tau ln 9, 2 % settling tau ln 50, no overshoot.
  const double tau = 8e-3, y0 = 5e-6, h = 5e-6;
  std::vector<double> y(4000);
  for (std::size_t k = 0; k < y.size(); ++k) y[k] = y0 + h * (1 - std::exp(-(k * kTs) / tau));
  const StepFigures f = computeStepFigures(y.data(), y.size(), y0, y0 + h, kTs);
  EXPECT_NEAR(f.time_constant, tau, kTs);
  EXPECT_NEAR(f.rise_time, tau * std::log(9.0), 2 * kTs);
  EXPECT_NEAR(f.settling_time, tau * std::log(50.0), 2 * kTs);
  EXPECT_NEAR(f.overshoot, 0.0, 1e-12);
  EXPECT_NEAR(f.steady_state_error, h * std::exp(-0.9 * 4000 * kTs / tau) * 0.5,
              0.5 * h * std::exp(-0.9 * 4000 * kTs / tau));
}

TEST(StepFigures, UnderdampedOvershootMatchesClosedForm) {
  // Second order, zeta = 0.5: overshoot exp(-pi zeta / sqrt(1 - zeta^2)) = 16.3 %; works for a downward step too.
  const double zeta = 0.5, wn = 2 * M_PI * 50.0, wd = wn * std::sqrt(1 - zeta * zeta);
  const double y0 = 20e-6, h = -5e-6;
  std::vector<double> y(20000);
  for (std::size_t k = 0; k < y.size(); ++k) {
    const double t = k * kTs;
    y[k] = y0 + h * (1 - std::exp(-zeta * wn * t) *
                             (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t)));
  }
  const StepFigures f = computeStepFigures(y.data(), y.size(), y0, y0 + h, kTs);
  EXPECT_NEAR(f.overshoot, std::exp(-M_PI * zeta / std::sqrt(1 - zeta * zeta)), 1e-3);
  EXPECT_NEAR(f.steady_state_error, 0.0, 1e-12);
}

TEST(StepFigures, NotReachedIsNaN) {
  std::vector<double> y(100, 0.0);
  const StepFigures f = computeStepFigures(y.data(), y.size(), 0.0, 1e-6, kTs);
  EXPECT_TRUE(std::isnan(f.time_constant));
  EXPECT_TRUE(std::isnan(f.settling_time));
}

TEST(ErrorAccumulator, RmsOfASineIsAmplitudeOverRootTwo) {
  ErrorAccumulator acc;
  for (int k = 0; k < 20000; ++k) acc.add(3e-9 * std::sin(2 * M_PI * 10.0 * k * kTs));
  EXPECT_NEAR(acc.rms(), 3e-9 / std::sqrt(2.0), 1e-13);
  EXPECT_NEAR(acc.max_abs, 3e-9, 1e-12);
}

TEST(ContourError, IsRadialDistanceMinusRadius) {
  EXPECT_NEAR(contourError(3.0, 4.0, 0.0, 0.0, 4.0), 1.0, 1e-12);
}
