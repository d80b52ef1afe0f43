// Tier-1 tests of the non-causal path inversion (path_inversion.h): one theory with the harmonic inversion of the
// built-in shapes, and the input it computes really drives the nominal plant along an aperiodic path.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "test_config.h"
#include "xystage_control/control/path_inversion.h"

using namespace xystage_control;
using namespace xystage_control::testing;

namespace {
constexpr double kSameVoltage = 1e-3;  // V, the bar for "the same feedforward"
constexpr double kEdge = 0.05;         // s at both ends left out: the built-in shapes start without preview

/// Largest |a[k] - b[k]| over samples at least kEdge from both ends.
double steadyDifference(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t edge = static_cast<std::size_t>(kEdge / kTs);
  double worst = 0.0;
  for (std::size_t k = edge; k + edge < a.size(); ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
  return worst;
}

TrajectoryRequest periodic(Shape shape, double frequency) {
  TrajectoryRequest r;
  r.type = static_cast<int>(shape);
  r.axes = kAxisMaskX | kAxisMaskY;
  r.mode = static_cast<int>(ControllerMode::kFeedforward);
  r.offset = {18.0e-6, 18.0e-6};
  r.amplitude = 2.5e-6;
  r.frequency = frequency;
  r.cycles = 4;
  r.settling_cycles = 1;
  return r;
}
}  // namespace

TEST(PathInversion, FastFftLengthHasOnlyFactorsTwoThreeFive) {
  EXPECT_EQ(fastFftLength(1), 1u);
  EXPECT_EQ(fastFftLength(7), 8u);
  EXPECT_EQ(fastFftLength(121), 125u);
  EXPECT_EQ(fastFftLength(1000001), 1012500u);
}

TEST(PathInversion, ReproducesTheBuiltInSineAndCircleFeedforward) {
  const auto b = builder();
  for (Shape shape : {Shape::kSine, Shape::kCircle}) {
    for (double f : {1.0, 10.0}) {
      std::string why;
      const auto t = b.build(periodic(shape, f), {18e-6, 18e-6}, &why);
      ASSERT_TRUE(t) << why;
      for (int a = 0; a < 2; ++a) {
        const std::vector<double> u = invertPath(b.inverse(a), t->reference[a], kTs);
        EXPECT_LT(steadyDifference(u, t->feedforward[a]), kSameVoltage) << shapeName(shape) << " " << f << " Hz axis " << a;
      }
    }
  }
}

TEST(PathInversion, ReproducesTheBuiltInTriangleFeedforwardOfItsHarmonicSeries) {
  // The TRIANGLE goal inverts its first `harmonics` odd harmonics (Eq. 42), so the path it inverts is that series.
  const auto b = builder();
  for (double f : {1.0, 10.0}) {
    TrajectoryRequest r = periodic(Shape::kTriangle, f);
    r.harmonics = 5;
    std::string why;
    const auto t = b.build(r, {18e-6, 18e-6}, &why);
    ASSERT_TRUE(t) << why;
    for (int a = 0; a < 2; ++a) {
      const PeriodicSignal series = triangleSeries(r.offset[a], r.amplitude, f, 5);
      std::vector<double> path(t->properSamples());
      for (std::size_t k = 0; k < path.size(); ++k) path[k] = series.evaluate(k * kTs);
      const std::vector<double> u = invertPath(b.inverse(a), path, kTs);
      EXPECT_LT(steadyDifference(u, t->feedforward[a]), kSameVoltage) << f << " Hz axis " << a;
    }
  }
}

TEST(PathInversion, InputDrivesTheNominalPlantAlongARandomAperiodicPath) {
  // Given a smooth random path (sum of seeded sines up to 50 Hz under a window that starts and ends at rest, so it
  // is not periodic), When its inverse drives the ZOH nominal plant from the steady state of its first point, Then
  // the position equals the path within 1e-11 m everywhere (the input is band-limited only above 1.6 kHz, where the
  // path has nothing).
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI), freq(1.0, 50.0);
  const std::size_t n = static_cast<std::size_t>(0.8 / kTs), pad = static_cast<std::size_t>(0.01 / kTs);
  std::vector<double> path(n + 2 * pad, 15e-6);
  for (int i = 0; i < 8; ++i) {
    const double f = freq(rng), p = phase(rng);
    for (std::size_t k = 0; k < n; ++k) {
      const double window = std::pow(std::sin(M_PI * k / n), 4);
      path[pad + k] += 0.5e-6 * window * std::sin(2 * M_PI * f * k * kTs + p);
    }
  }
  for (const auto& tf : {gxx(), gyy()}) {
    const InverseModel model(tf, kTs);
    const std::vector<double> u = invertPath(model, path, kTs);
    auto plant = xystage_driver::DiscreteStateSpace::zeroOrderHold(tf, kTs);
    plant.setSteadyState(u.front());
    double worst = 0.0;
    for (std::size_t k = 0; k < path.size(); ++k) {
      // y[k] = C x[k]: the response to the inputs before k, as G(e^{jwTs}) maps them (D = 0).
      worst = std::max(worst, std::abs(plant.step(u[k]) - path[k]));
    }
    EXPECT_LT(worst, 1e-11);
  }
}
