// Tier-1 tests of trajectory generation and goal validation: every rejection says what was wrong.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "test_config.h"

using namespace xystage_control;
using namespace xystage_control::testing;

namespace {
const AxisArray kCentre{20e-6, 20e-6};

TrajectoryRequest sine(double frequency, double amplitude) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kSine);
  r.axes = kAxisMaskX;
  r.mode = static_cast<int>(ControllerMode::kFeedforwardFeedback);
  r.offset = kCentre;
  r.amplitude = amplitude;
  r.frequency = frequency;
  return r;
}

std::string rejection(const TrajectoryRequest& r, AxisArray from = kCentre) {
  std::string why;
  auto t = builder().build(r, from, &why);
  EXPECT_EQ(t, nullptr) << "accepted";
  return why;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}
}  // namespace

TEST(TrajectoryBuilder, SineHasEquation40FeedforwardAndTheStatedWindow) {
  std::string why;
  const auto t = builder().build(sine(10.0, 2.5e-6), kCentre, &why);
  ASSERT_NE(t, nullptr) << why;
  // Defaults: settling = max(2 cycles, ceil(1 s * 10 Hz)) = 10 cycles, then 5 measured cycles.
  EXPECT_EQ(t->settling_cycles, 10);
  EXPECT_EQ(t->properSamples(), 30000u);
  EXPECT_EQ(t->settling_samples, 20000u);
  EXPECT_TRUE(t->moving[0]);
  EXPECT_FALSE(t->moving[1]);
  const InverseModel x(gxx(), kTs);
  const std::complex<double> g = x.response(10.0);
  for (std::size_t k : {0u, 137u, 9999u}) {
    const double time = k * kTs;
    EXPECT_NEAR(t->reference[0][k], 20e-6 + 2.5e-6 * std::sin(2 * M_PI * 10 * time), 1e-15);
    const double ff = 20e-6 / x.dcGain() + 2.5e-6 / std::abs(g) * std::sin(2 * M_PI * 10 * time - std::arg(g));
    EXPECT_NEAR(t->feedforward[0][k], ff, 1e-12);
  }
}

TEST(TrajectoryBuilder, ApproachIsSmoothAndEndsOnTheFirstPoint) {
  std::string why;
  TrajectoryRequest r = sine(1.0, 2.5e-6);
  const auto t = builder().build(r, AxisArray{10e-6, 20e-6}, &why);
  ASSERT_NE(t, nullptr) << why;
  // 10 um at the default 100 um/s approach speed: 0.1 s.
  EXPECT_EQ(t->approach_samples, 2000u);
  EXPECT_NEAR(t->approach_blend.back(), 1.0, 1e-12);
  double max_jump = 0.0;
  for (std::size_t k = 1; k < t->approach_blend.size(); ++k) {
    ASSERT_GE(t->approach_blend[k], t->approach_blend[k - 1]);
    max_jump = std::max(max_jump, t->approach_blend[k] - t->approach_blend[k - 1]);
  }
  EXPECT_LT(max_jump, 1.875 / 2000 * 1.01);  // quintic: peak velocity 1.875x the mean
}

TEST(TrajectoryBuilder, StaircaseHasThreeNanometreLevels) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kStaircase);
  r.target = {15e-6, 0.0};
  r.step_height = 3e-9;
  r.step_count = 5;
  r.step_dwell = 0.05;
  std::string why;
  const auto t = builder().build(r, AxisArray{15e-6, 0.0}, &why);
  ASSERT_NE(t, nullptr) << why;
  EXPECT_EQ(t->properSamples(), 6u * 1000u);
  EXPECT_NEAR(t->reference[0][999], 15e-6, 1e-15);
  EXPECT_NEAR(t->reference[0][1000], 15e-6 + 3e-9, 1e-15);
  EXPECT_NEAR(t->reference[0][5999], 15e-6 + 15e-9, 1e-15);
  EXPECT_NEAR(t->feedforward[0][5999], (15e-6 + 15e-9) / 3.715e-6, 1e-3);
}

TEST(TrajectoryBuilder, CircleLiesOnTheCircleAndTurnsTheRequestedWay) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kCircle);
  r.axes = 3;
  r.mode = static_cast<int>(ControllerMode::kFeedforwardFeedback);
  r.offset = {18e-6, 20e-6};
  r.amplitude = 10e-6;
  r.speed = 62.8e-6;  // 1 Hz at 10 um radius (Fig. 26a)
  r.direction = -1;
  std::string why;
  const auto t = builder().build(r, AxisArray{18e-6, 20e-6}, &why);
  ASSERT_NE(t, nullptr) << why;
  EXPECT_NEAR(t->frequency, 62.8e-6 / (2 * M_PI * 10e-6), 1e-9);
  for (std::size_t k = 0; k < t->properSamples(); k += 997) {
    EXPECT_NEAR(std::hypot(t->reference[0][k] - 18e-6, t->reference[1][k] - 20e-6), 10e-6, 1e-15);
  }
  // Clockwise: y decreases first from the start point (cx + r, cy).
  EXPECT_NEAR(t->first_point[0], 28e-6, 1e-15);
  EXPECT_LT(t->reference[1][100], 20e-6);
}

TEST(TrajectoryValidation, PathOutsideTravelIsRejectedWithTheAxisAndLimit) {
  TrajectoryRequest r = sine(1.0, 3e-6);
  r.offset = {39.5e-6, 20e-6};
  const std::string why = rejection(r);
  EXPECT_TRUE(contains(why, "x axis")) << why;
  EXPECT_TRUE(contains(why, "travel")) << why;
  r.type = static_cast<int>(Shape::kStep);
  r.axes = kAxisMaskY;
  r.target = {0.0, -1e-6};
  EXPECT_TRUE(contains(rejection(r), "y axis"));
}

TEST(TrajectoryValidation, PathNeedingMoreThanTenVoltsIsRejected) {
  // 40 um is inside the 41 um travel but Gxx(0) = 3.715 um/V needs 10.8 V to hold it.
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kStep);
  r.target = {40e-6, 0.0};
  const std::string why = rejection(r);
  EXPECT_TRUE(contains(why, "10.8 V")) << why;
  // A 10 um circle at 502.4 um/s (8 Hz) needs +-11 V on X (|Gxx(8 Hz)| = 0.91 um/V): no controller can follow it.
  TrajectoryRequest c;
  c.type = static_cast<int>(Shape::kCircle);
  c.axes = 3;
  c.offset = {18.6e-6, 20e-6};
  c.amplitude = 10e-6;
  c.speed = 502.4e-6;
  const std::string why_circle = rejection(c);
  EXPECT_TRUE(contains(why_circle, "x axis")) << why_circle;
  EXPECT_TRUE(contains(why_circle, "inverse of the nominal model")) << why_circle;
}

TEST(TrajectoryValidation, NonFiniteAndNegativeFieldsAreNamed) {
  TrajectoryRequest r = sine(10.0, 2.5e-6);
  r.amplitude = NAN;
  EXPECT_TRUE(contains(rejection(r), "amplitude is not a finite number"));
  r = sine(10.0, 2.5e-6);
  r.offset[1] = INFINITY;
  EXPECT_TRUE(contains(rejection(r), "offset[1]"));
  r = sine(10.0, 2.5e-6);
  r.cycles = -3;
  EXPECT_TRUE(contains(rejection(r), "cycles must not be negative"));
  r = sine(10.0, 2.5e-6);
  r.frequency = -1.0;
  EXPECT_TRUE(contains(rejection(r), "frequency must not be negative"));
  r = sine(10.0, 2.5e-6);
  EXPECT_TRUE(contains(rejection(r, AxisArray{NAN, 0.0}), "current position is unknown"));
}

TEST(TrajectoryValidation, ShapeModeAxesAndFrequencyLimits) {
  TrajectoryRequest r = sine(10.0, 2.5e-6);
  r.type = 9;
  EXPECT_TRUE(contains(rejection(r), "not a supported shape"));
  r = sine(10.0, 2.5e-6);
  r.mode = static_cast<int>(ControllerMode::kOff);
  EXPECT_TRUE(contains(rejection(r), "mode 0"));
  r = sine(10.0, 2.5e-6);
  r.axes = 0;
  EXPECT_TRUE(contains(rejection(r), "axes 0"));
  r = sine(10.0, 2.5e-6);
  r.type = static_cast<int>(Shape::kCircle);
  EXPECT_TRUE(contains(rejection(r), "CIRCLE needs axes"));
  r = sine(250.0, 0.1e-6);
  EXPECT_TRUE(contains(rejection(r), "max_frequency"));
  r = sine(100.0, 0.1e-6);
  r.type = static_cast<int>(Shape::kTriangle);
  r.harmonics = 20;  // 39th harmonic at 3.9 kHz
  EXPECT_TRUE(contains(rejection(r), "max_harmonic_frequency"));
  r = sine(10.0, 2.5e-6);
  r.cycles = 3;
  r.settling_cycles = 3;
  EXPECT_TRUE(contains(rejection(r), "must exceed settling_cycles"));
  r = sine(10.0, 2.5e-6);
  r.direction = 2;
  EXPECT_TRUE(contains(rejection(r), "direction"));
  TrajectoryRequest s;
  s.type = static_cast<int>(Shape::kStaircase);
  s.target = {10e-6, 0.0};
  s.step_height = 3e-9;
  s.step_count = 0;
  s.step_dwell = 0.01;
  EXPECT_TRUE(contains(rejection(s), "step_count >= 1"));
}
