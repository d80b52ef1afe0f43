// Tier-1 tests of the IDENTIFY goal: the prepared move is bias + generateExcitation(spec)
// sample for sample, the other axis's voltage stays constant, and every refusal names the goal's field. The last
// test plays an open-loop move through TrajectoryControlLaw on linear plants and reads the written commands back.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "linear_loop.h"
#include "test_config.h"
#include "xystage_control/trajectory/identification_trajectory.h"
#include "xystage_control/supervision/move_monitor.h"
#include "xystage_control/law/trajectory_control_law.h"

using namespace xystage_control;
using namespace xystage_control::testing;
using identification::ExcitationKind;

namespace {
const AxisArray kCentre{20e-6, 20e-6};
constexpr double kExact = 0.0;  // V: the move's feedforward is the generator's sample plus the bias, bit for bit

TrajectoryRequest openLoop(ExcitationKind kind, int axes = kAxisMaskX) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kIdentify);
  r.axes = axes;
  r.mode = static_cast<int>(ControllerMode::kFeedforward);
  r.excitation = static_cast<int>(kind);
  r.excitation_amplitude = 2.0;
  r.bias = {5.0, 4.0};
  r.band_min = 10.0;
  r.band_max = 2000.0;
  r.excitation_period = 0.1;
  r.cycles = 3;
  r.settling_cycles = 1;
  r.seed = 7;
  return r;
}

std::string rejection(const TrajectoryRequest& r) {
  std::string why;
  auto t = builder().build(r, kCentre, &why);
  EXPECT_EQ(t, nullptr) << "accepted";
  return why;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}
}  // namespace

TEST(IdentifyTrajectory, ATriangleNeedsNoBandAndStartsAtTheBiasRising) {
  TrajectoryRequest r = openLoop(ExcitationKind::kTriangle);
  r.band_min = r.band_max = 0.0;  // a triangle has no band
  std::string why;
  const auto t = builder().build(r, kCentre, &why);
  ASSERT_NE(t, nullptr) << why;
  const std::size_t rest = static_cast<std::size_t>(std::llround(TrajectorySettings{}.min_settling_time / kTs));
  const std::size_t n = 2000;  // 0.1 s period
  // The quasi-static loop: bias, up to bias + A at a quarter period, bias - A at three quarters, back (exact samples).
  EXPECT_NEAR(t->feedforward[0][rest], 5.0, 1e-15);
  EXPECT_NEAR(t->feedforward[0][rest + n / 4], 7.0, 1e-12);
  EXPECT_NEAR(t->feedforward[0][rest + 3 * n / 4], 3.0, 1e-12);
  EXPECT_NEAR(t->feedforward[0][rest + n / 8], 6.0, 1e-12);
  EXPECT_NEAR(t->feedforward[0][rest + n + 5 * n / 8], 4.0, 1e-12);
}

TEST(IdentifyTrajectory, OpenLoopFeedforwardIsBiasPlusTheExcitationSampleForSample) {
  for (ExcitationKind kind : {ExcitationKind::kSquare, ExcitationKind::kSweptSine, ExcitationKind::kMultisine,
                              ExcitationKind::kPrbs, ExcitationKind::kTriangle}) {
    for (int axes : {kAxisMaskX, kAxisMaskY}) {
      const int e = axes == kAxisMaskX ? 0 : 1, o = 1 - e;
      const TrajectoryRequest r = openLoop(kind, axes);
      std::string why;
      const auto t = builder().build(r, kCentre, &why);
      ASSERT_NE(t, nullptr) << why;
      const identification::Excitation x = identification::generateExcitation(excitationSpec(r, builder().settings()));
      const std::size_t rest = static_cast<std::size_t>(std::llround(TrajectorySettings{}.min_settling_time / kTs));
      ASSERT_EQ(x.samples.size(), 3u * 2000u);
      ASSERT_EQ(t->properSamples(), rest + x.samples.size());
      EXPECT_EQ(t->settling_samples, rest + 2000u);  // rest + 1 transient period out of the metrics
      EXPECT_TRUE(t->moving[0] && t->moving[1]) << "open loop: both axes play their feedforward";
      EXPECT_EQ(t->mode[o], ControllerMode::kFeedforward);
      EXPECT_FALSE(t->follows_reference);
      for (std::size_t k = 0; k < rest; ++k)
        ASSERT_NEAR(t->feedforward[e][k], r.bias[e], kExact) << "rest, sample " << k;
      for (std::size_t k = 0; k < x.samples.size(); ++k) {
        ASSERT_NEAR(t->feedforward[e][rest + k], r.bias[e] + x.samples[k], kExact) << "sample " << k;
      }
      for (std::size_t k = 0; k < t->properSamples(); ++k) ASSERT_NEAR(t->feedforward[o][k], r.bias[o], kExact);
      // The reference is the static position G(0) u; the approach ends on the bias point.
      EXPECT_NEAR(t->reference[e][rest + 5], t->dc_gain[e] * (r.bias[e] + x.samples[5]), 1e-18);
      EXPECT_NEAR(t->first_point[o], t->dc_gain[o] * r.bias[o], 1e-18);
    }
  }
}

TEST(IdentifyTrajectory, ClosedLoopReferenceIsOffsetPlusTheExcitationAndTheOtherAxisIsHeld) {
  TrajectoryRequest r = openLoop(ExcitationKind::kMultisine, kAxisMaskY);
  r.mode = static_cast<int>(ControllerMode::kFeedback);
  r.excitation_amplitude = 1e-6;  // m
  r.offset = {10e-6, 18e-6};
  std::string why;
  const auto t = builder().build(r, kCentre, &why);
  ASSERT_NE(t, nullptr) << why;
  const identification::Excitation x = identification::generateExcitation(excitationSpec(r, builder().settings()));
  const std::size_t rest = t->properSamples() - x.samples.size();
  EXPECT_FALSE(t->moving[0]);
  EXPECT_TRUE(t->moving[1]);
  EXPECT_TRUE(t->follows_reference);
  for (std::size_t k = 0; k < x.samples.size(); ++k) ASSERT_NEAR(t->reference[1][rest + k], 18e-6 + x.samples[k], 0.0);
}

TEST(IdentifyTrajectory, RefusalsNameTheirField) {
  auto with = [](auto change) {
    TrajectoryRequest r = openLoop(ExcitationKind::kMultisine);
    change(r);
    return rejection(r);
  };
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.axes = 3; }), "axes")) << "one axis only";
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.mode = 0; }), "mode"));
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.excitation = 5; }), "excitation 5"));
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.excitation_amplitude = 0.0; }), "excitation_amplitude"));
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.excitation_amplitude = NAN; }), "excitation_amplitude"));
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.bias[1] = INFINITY; }), "bias[1]"));
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.band_min = 0.0; }), "band_min"));
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.band_max = 10000.0; }), "Nyquist"));
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) {
                         r.band_min = 3000.0;
                         r.band_max = 2000.0;
                       }),
                       "band_min (3000 Hz) must be below band_max"));
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.excitation_period = 0.0; }), "excitation_period"));
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.settling_cycles = 3; }), "settling_cycles"));
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.excitation_period = 30.0; }), "max_duration"));
  // The amplifier's range: the bias itself, then bias +- amplitude (5 + 6 V > 10 V), the other axis's bias.
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.excitation_amplitude = 6.0; }),
                       "bias[0] +- excitation_amplitude (x axis) needs"));
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.bias[1] = 10.5; }), "bias[1] (y axis) needs 10.5 .. 10.5 V"));
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) { r.bias[0] = -0.5; }), "bias[0]"));
  // The travel: a narrow stage (10 um) cannot take G(0) x 7 V = 26 um.
  TrajectorySettings narrow;
  narrow.travel_max = {10e-6, 41e-6};
  std::string why;
  EXPECT_EQ(builder(narrow).build(openLoop(ExcitationKind::kMultisine), kCentre, &why), nullptr);
  EXPECT_TRUE(contains(why, "expected position")) << why;
  EXPECT_TRUE(contains(why, "travel")) << why;
  // What only the generator knows (a period of too few samples) comes back through the goal's names.
  EXPECT_TRUE(contains(with([](TrajectoryRequest& r) {
                         r.excitation_period = 2e-4;
                         r.band_min = 100;
                       }),
                       "period = excitation_period"));
  // The driver's slew limit: a 2 V square jumps 4 V in one sample, more than a 1 V max_command_step passes.
  TrajectorySettings slew;
  slew.max_command_step = 1.0;
  EXPECT_EQ(builder(slew).build(openLoop(ExcitationKind::kSquare), kCentre, &why), nullptr);
  EXPECT_TRUE(contains(why, "max_command_step")) << why;
  TrajectoryRequest small = openLoop(ExcitationKind::kSquare);
  small.excitation_amplitude = 0.5;
  EXPECT_NE(builder(slew).build(small, kCentre, &why), nullptr) << why;
  // Closed loop: offset +- amplitude within the travel.
  TrajectoryRequest closed = openLoop(ExcitationKind::kMultisine);
  closed.mode = static_cast<int>(ControllerMode::kFeedback);
  closed.excitation_amplitude = 5e-6;
  closed.offset = {2e-6, 20e-6};
  EXPECT_TRUE(contains(rejection(closed), "offset[0] +- excitation_amplitude"));
}

TEST(IdentifyTrajectory, ASlewRefusalSaysWhetherTheJumpFromRestOrASampleStepExceedsTheLimit) {
  // Given a narrow-band multisine with its crest factor lowered: it changes little from sample to sample but starts
  // away from zero (the first of these that does)
  TrajectoryRequest r = openLoop(ExcitationKind::kMultisine);
  TrajectorySettings slew;
  double jump = 0.0, step = 0.0;
  for (double crest : {1.5, 1.7, 2.0, 1.3}) {
    for (double band_max : {100.0, 200.0, 50.0}) {
      r.crest_factor = crest;
      r.band_max = band_max;
      const identification::Excitation x = identification::generateExcitation(excitationSpec(r, slew));
      step = 0.0;
      for (std::size_t k = 1; k < x.samples.size(); ++k)
        step = std::max(step, std::abs(x.samples[k] - x.samples[k - 1]));
      jump = std::abs(x.samples.front());
      if (jump > 2.0 * step) break;
    }
    if (jump > 2.0 * step) break;
  }
  ASSERT_GT(jump, 2.0 * step) << "the case needs a first sample larger than every step";
  // When max_command_step lies between the two
  slew.max_command_step = 0.5 * (jump + step);
  std::string why;
  EXPECT_EQ(builder(slew).build(r, kCentre, &why), nullptr);
  // Then the refusal names the jump from rest and the amplitude that passes, and not band_max (which the jump
  // does not depend on)
  EXPECT_TRUE(contains(why, "the jump from rest into its first sample")) << why;
  EXPECT_TRUE(contains(why, "max_command_step")) << why;
  EXPECT_FALSE(contains(why, "band_max")) << why;
  const std::string lower = "Lower excitation_amplitude to at most ";
  ASSERT_TRUE(contains(why, lower)) << why;
  TrajectoryRequest passes = r;
  passes.excitation_amplitude = std::stod(why.substr(why.find(lower) + lower.size()));
  EXPECT_LT(passes.excitation_amplitude, r.excitation_amplitude);
  EXPECT_NE(builder(slew).build(passes, kCentre, &why), nullptr) << why;
  // And when a sample step exceeds it (a wider band), the refusal names the step, band_max and the amplitude.
  r.band_max = 2000.0;
  slew.max_command_step = 0.1;
  EXPECT_EQ(builder(slew).build(r, kCentre, &why), nullptr);
  EXPECT_TRUE(contains(why, "changes by up to")) << why;
  EXPECT_TRUE(contains(why, "lower band_max")) << why;
  ASSERT_TRUE(contains(why, lower)) << why;
  passes = r;
  passes.excitation_amplitude = std::stod(why.substr(why.find(lower) + lower.size()));
  EXPECT_NE(builder(slew).build(passes, kCentre, &why), nullptr) << why;
}

TEST(IdentifyTrajectory, OpenLoopMoveWritesBiasPlusExcitationAndHoldsTheOtherAxisConstant) {
  // Given linear plants resting at 5 V, when the law plays an open-loop IDENTIFY on Y, then every command the law
  // writes during the excitation is bias + e on Y and the bias on X, and the written stream is periodic.
  LinearLoop loop(xystage_driver::DiscreteStateSpace::zeroOrderHold(gxx(), kTs),
                  xystage_driver::DiscreteStateSpace::zeroOrderHold(gyy(), kTs), kTs);
  loop.setSteadyState({5.0, 5.0});
  TrajectoryControlLaw law(defaultGains(), {gxx().dcGain(), gyy().dcGain()}, ControllerMode::kFeedback);
  loop.attach(&law);
  loop.run(2000);
  const TrajectoryRequest r = openLoop(ExcitationKind::kPrbs, kAxisMaskY);
  std::string why;
  auto move = builder().build(r, loop.measure().position, &why);
  ASSERT_NE(move, nullptr) << why;
  struct Keep : xystage_driver::SampleObserver {
    std::vector<xystage_driver::Sample> all;
    void onSamples(const xystage_driver::Sample* s, std::size_t n, std::uint64_t) override {
      all.insert(all.end(), s, s + n);
    }
  } keep;
  law.play(move);
  loop.run(move->totalSamples() + 10, &keep);
  const identification::Excitation x = identification::generateExcitation(excitationSpec(r, builder().settings()));
  const std::int64_t start = move->start_index.load();
  ASSERT_GE(start, 0);
  const std::size_t first = static_cast<std::size_t>(start) - keep.all.front().index + move->approach_samples +
                            (move->properSamples() - x.samples.size());
  for (std::size_t k = 0; k < x.samples.size(); ++k) {
    const xystage_driver::Sample& s = keep.all[first + k];
    ASSERT_NEAR(s.command[1], 4.0 + x.samples[k], kExact) << "sample " << k;
    ASSERT_NEAR(s.command[0], 5.0, kExact) << "sample " << k;
    ASSERT_EQ(s.mode[0], ControllerMode::kFeedforward) << "the other axis in open loop too";
  }
}
