// Tier-1 tests of hysteresis compensation in the loop: the law passes the feedforward of a compensated move (approach
// included), or its whole command (feedforward + the PID's output), through the model's inverse, bumplessly; on the
// whole command a compensated FF+FB triangle tracks as a stage without hysteresis does (SimulatedSession, the
// action's path; every simulator effect on).
#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_control/control/gain_design.h"
#include "xystage_control/identification/hysteresis_fit.h"
#include "xystage_control/testing/simulated_run.h"
#include "xystage_control/testing/simulated_session.h"

namespace {

using namespace xystage_control;
using hysteresis::HysteresisModel;
using hysteresis::PlaySum;
using xystage_driver::ControllerMode;

constexpr double kTs = 5e-5;

/// The model stage_identify --excitation triangle gives on `c`'s X axis: a 0.1 Hz 0-10 V triangle, fitted through
/// the nominal plant.
HysteresisModel identifiedX(const xystage_driver::SimulatorConfig& c) {
  identification::ExcitationSpec spec;
  spec.kind = identification::ExcitationKind::kTriangle;
  spec.amplitude = 5.0;
  spec.period = 10.0;
  spec.periods = 2;
  spec.transient_periods = 1;
  xystage_driver::SimulatedStage stage(c);
  const auto run = identification::simulateOpenLoopRun(stage, spec, 0, {5.0, 5.0});
  return identification::fitHysteresisRun(run, c.nominal[0]).model;
}

xystage_driver::SimulatorConfig seed1() {
  xystage_driver::SimulatorConfig c;
  c.seed = 1;
  c.initial_voltage = {5.0, 5.0};
  return c;
}

/// The move's outcome (its samples kept) and `before`, the hold's last sample before it.
SimulatedSession::Outcome play(const xystage_driver::SimulatorConfig& c, const std::optional<HysteresisModel>& model,
                               const TrajectoryRequest& r, xystage_driver::Sample* before = nullptr,
                               HysteresisPath path = HysteresisPath::kFeedforward, double tail = 0.0) {
  SimulatedSession s(c, defaultGainSet(c.nominal, kTs, GainDesign{}), TrajectorySettings{}, 5.0);
  s.setHysteresis(0, model);
  s.setHysteresisPath(path);
  if (before != nullptr) *before = s.latest();
  return s.move(r, true, tail);
}

TrajectoryRequest triangle5Hz(ControllerMode mode) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kTriangle);
  r.mode = static_cast<int>(mode);
  r.axes = kAxisMaskX;
  r.offset = {20.5e-6, 20.5e-6};
  r.amplitude = 5e-6;
  r.frequency = 5.0;
  r.cycles = 10;
  r.settling_cycles = 5;
  r.harmonics = 9;
  return r;
}

}  // namespace

TEST(HysteresisCommand, FeedforwardAloneWritesTheInverseOfTheFeedforwardFromTheApproachOn) {
  // Given a compensated FEEDFORWARD move, when it plays, then every command written from its first sample (the
  // approach included) is the model's inverse, started centred at the effective voltage of where the stage was, of
  // the recorded (effective) feedforward.
  const auto c = seed1();
  const HysteresisModel model = identifiedX(c);
  xystage_driver::Sample before;
  const auto o = play(c, model, triangle5Hz(ControllerMode::kFeedforward), &before);
  ASSERT_TRUE(o.accepted) << o.why_not;
  const std::uint64_t start = static_cast<std::uint64_t>(o.move->start_index.load());
  PlaySum inverse = hysteresis::inverseOperator(model);
  inverse.settle(before.reference[0] / o.move->dc_gain[0]);  // r0: the reference the hold had
  double worst = 0.0, change = 0.0, previous = before.command[0];
  std::size_t compared = 0, step_limited = 0;
  for (const xystage_driver::Sample& s : o.samples) {
    if (s.index < start || s.index >= start + o.move->totalSamples()) continue;
    const double u = std::clamp(inverse.apply(s.feedforward[0]), 0.0, 10.0);
    // The driver's safety layer limits a command's step to 1 V per sample: the triangle's feedforward jumps where
    // the approach ends (its velocity term), in a sample or two.
    const bool limited = std::abs(s.command[0] - previous) > 0.999;
    previous = s.command[0];
    ++compared;
    if (limited) {
      ++step_limited;
      continue;
    }
    worst = std::max(worst, std::abs(s.command[0] - u));
    change = std::max(change, std::abs(s.command[0] - s.feedforward[0]));
  }
  EXPECT_EQ(compared, o.move->totalSamples());
  EXPECT_LE(step_limited, 2u);
  EXPECT_LT(worst, 1e-9) << "V";
  EXPECT_GT(change, 0.1) << "V: the compensation changes the command";
}

class HysteresisCommandPath : public ::testing::TestWithParam<HysteresisPath> {};

TEST_P(HysteresisCommandPath, ClosedLoopEntersACompensatedMoveWithoutAJump) {
  // Given the stage held in FEEDBACK, when a compensated FF+FB move starts, then its first command is the last one
  // of the hold (the PID restarts where the inverse gives that command back), not a jump by the hysteresis offset;
  // and when it ends, the hold after it (not compensated) takes over from its last command.
  const auto c = seed1();
  xystage_driver::Sample before;
  const auto o = play(c, identifiedX(c), triangle5Hz(ControllerMode::kFeedforwardFeedback), &before, GetParam(), 0.05);
  ASSERT_TRUE(o.accepted) << o.why_not;
  const std::uint64_t start = static_cast<std::uint64_t>(o.move->start_index.load());
  double jump = -1.0, end_jump = -1.0;
  const std::uint64_t end = start + o.move->totalSamples();
  for (std::size_t i = 0; i < o.samples.size(); ++i) {
    const double previous = i == 0 ? before.command[0] : o.samples[i - 1].command[0];
    if (i == 0) EXPECT_EQ(before.index + 1, o.samples[0].index) << "the hold's last sample is the one before the move";
    const double step = std::abs(o.samples[i].command[0] - previous);
    if (o.samples[i].index == start) jump = step;
    if (o.samples[i].index == end) end_jump = step;
  }
  ASSERT_GE(jump, 0.0) << "the move's first sample was recorded";
  EXPECT_LT(jump, 1e-3) << "V at the move's first sample";
  ASSERT_GE(end_jump, 0.0) << "the hold's first sample was recorded";
  EXPECT_LT(end_jump, 1e-2) << "V at the hold's first sample";
}

TEST_P(HysteresisCommandPath, AQuasiStaticFeedbackTriangleHasNoBumpWhereItsApproachEnds) {
  // Given a quasi-static start (0.05 Hz, no settling cycle) of a compensated FF+FB triangle on Y (seed 1), when the trajectory
  // proper begins, then its error stays within the uncompensated move's: the approach's feedforward is compensated
  // too, so the PID's integral does not hold the hysteresis offset there. (With the approach uncompensated, as
  // before, the first 10 ms read 64.6 against 10.3 nm.)
  auto c = seed1();
  TrajectorySettings settings;
  settings.min_settling_time = 0.0;
  settings.default_settling_cycles = 0;
  TrajectoryRequest r = triangle5Hz(ControllerMode::kFeedforwardFeedback);
  r.axes = kAxisMaskY;
  r.frequency = 0.05;
  r.amplitude = 12e-6;
  r.offset = {17e-6, 17e-6};
  r.cycles = 1;
  r.settling_cycles = 0;
  identification::ExcitationSpec spec;
  spec.kind = identification::ExcitationKind::kTriangle;
  spec.amplitude = 5.0;
  spec.period = 10.0;
  spec.periods = 2;
  spec.transient_periods = 1;
  xystage_driver::SimulatedStage stage(c);
  const auto run = identification::simulateOpenLoopRun(stage, spec, 1, {5.0, 5.0});
  const HysteresisModel model = identification::fitHysteresisRun(run, c.nominal[1]).model;
  const auto startError = [&](const std::optional<HysteresisModel>& m) {
    SimulatedSession s(c, defaultGainSet(c.nominal, kTs, GainDesign{}), settings, 5.0);
    s.setHysteresis(1, m);
    s.setHysteresisPath(GetParam());
    const auto o = s.move(r, true);
    EXPECT_TRUE(o.accepted) << o.why_not;
    const std::uint64_t first = static_cast<std::uint64_t>(o.move->start_index.load()) + o.move->approach_samples;
    double worst = 0.0;
    for (const xystage_driver::Sample& x : o.samples)
      if (x.index >= first && x.index < first + 200) worst = std::max(worst, std::abs(x.reference[1] - x.position[1]));
    return worst;
  };
  const double compensated = startError(model), plain = startError(std::nullopt);
  EXPECT_LT(compensated, 1.2 * plain) << compensated * 1e9 << " nm against " << plain * 1e9 << " nm";
}

INSTANTIATE_TEST_SUITE_P(BothPaths, HysteresisCommandPath,
                         ::testing::Values(HysteresisPath::kFeedforward, HysteresisPath::kWholeCommand));

TEST(HysteresisCommand, OnTheWholeCommandAFeedbackTriangleTracksAsAStageWithoutHysteresis) {
  // Given seed 1, every effect on, its own identified model, when the 5 Hz 10 um p-p FF+FB triangle plays
  // compensated on the whole command, then its MTE is within 2 % of the same triangle on the stage with its hysteresis off (measured
  // 97.4 against 97.4 nm; the inverse on the feedforward alone gave 107.3 nm, the PID's corrections passing
  // through the hysteresis), and its RMSTE is below the uncompensated one (15.1 against 17.2 nm).
  const auto c = seed1();
  const auto r = triangle5Hz(ControllerMode::kFeedforwardFeedback);
  const auto compensated = play(c, identifiedX(c), r, nullptr, HysteresisPath::kWholeCommand);
  const auto plain = play(c, std::nullopt, r);
  auto linear = c;
  linear.hysteresis.enabled = false;
  const auto without = play(linear, std::nullopt, r);
  ASSERT_TRUE(compensated.accepted && plain.accepted && without.accepted);
  const double mte = compensated.result.max_tracking_error[0], reference_mte = without.result.max_tracking_error[0];
  EXPECT_LT(mte, 1.02 * reference_mte) << mte * 1e9 << " nm against " << reference_mte * 1e9 << " nm";
  EXPECT_GT(mte, 0.8 * reference_mte) << "the corners' error is the linear loop's, not removed";
  EXPECT_LT(compensated.result.rms_tracking_error[0], 0.95 * plain.result.rms_tracking_error[0]);
}
