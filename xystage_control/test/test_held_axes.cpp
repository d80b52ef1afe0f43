// Tier-1 tests of the axes a move does not drive: they stay regulated in closed loop whatever the
// move's mode, their tracking errors are measured over the same window as the moving axes' (cross-coupling
// becomes visible), and SATURATED_X/Y follow the law's own output limit. Linear plants (LinearLoop), the default
// gains, and a recomputation of every metric from the recorded samples.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "linear_loop.h"
#include "test_config.h"

using namespace xystage_control;
using namespace xystage_control::testing;
using xystage_driver::DiscreteStateSpace;
using xystage_driver::Sample;

namespace {
const AxisArray kDcGain{3.715e-6, 3.664e-6};
constexpr double kHeldAxisTolerance = 1e-11;  // m: a decoupled linear loop holds its reference to rounding
constexpr double kMetricTolerance = 1e-15;    // m: the same sums in another order
constexpr double kCoupling = 0.015;           // X -> Y, Table V's "about 1.5 %"

/// Y's true DC gain 4 % below the nominal model: an axis run open loop on the static inverse drifts off.
LinearLoop mismatchedLoop() {
  std::vector<double> num = gyy().numerator();
  for (double& c : num) c *= 0.96;
  return LinearLoop(DiscreteStateSpace::zeroOrderHold(gxx(), kTs),
                    DiscreteStateSpace::zeroOrderHold(xystage_driver::TransferFunction(num, gyy().denominator()), kTs),
                    kTs);
}

LinearLoop nominalLoop() {
  return LinearLoop(DiscreteStateSpace::zeroOrderHold(gxx(), kTs), DiscreteStateSpace::zeroOrderHold(gyy(), kTs), kTs);
}

/// Every sample, and the monitor's view of the same stream.
struct Tee : xystage_driver::SampleObserver {
  MoveMonitor monitor;
  std::vector<Sample> all;
  void onSamples(const Sample* s, std::size_t n, std::uint64_t lost) override {
    monitor.onSamples(s, n, lost);
    all.insert(all.end(), s, s + n);
  }
};

struct Recorded {
  std::shared_ptr<MoveRecord> record;
  std::shared_ptr<PreparedTrajectory> move;
};

/// Attach a FEEDBACK-start law to `loop` resting at 5 V, let it settle, then play `r` to its end (+ `after`).
Recorded play(LinearLoop& loop, TrajectoryControlLaw& law, const TrajectoryRequest& r, Tee& tee, std::size_t after) {
  loop.setSteadyState({5.0, 5.0});
  loop.attach(&law);
  loop.run(4000);
  std::string why;
  auto move = builder().build(r, loop.measure().position, &why);
  EXPECT_NE(move, nullptr) << why;
  if (!move) return {};
  auto record = std::make_shared<MoveRecord>(move, kTs);
  tee.monitor.arm(record);
  law.play(move);
  loop.run(move->totalSamples() + after, &tee);
  return {record, move};
}

TrajectoryRequest xStep(double target, ControllerMode mode) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kStep);
  r.axes = kAxisMaskX;
  r.mode = static_cast<int>(mode);
  r.target = {target, 0.0};
  r.duration = 0.1;
  return r;
}
}  // namespace

TEST(HeldAxes, HeldAxisStaysInClosedLoopDuringAFeedforwardMove) {
  // Given a Y plant 4 % weaker than the model, held in FEEDBACK, When a FEEDFORWARD 10 Hz sine runs on X only,
  // Then Y keeps its reference (regulated with feedback, mode FF+FB) instead of drifting open loop (~0.7 um).
  LinearLoop loop = mismatchedLoop();
  TrajectoryControlLaw law(defaultGains(), kDcGain, ControllerMode::kFeedback);
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kSine);
  r.axes = kAxisMaskX;
  r.mode = static_cast<int>(ControllerMode::kFeedforward);
  r.offset = {20e-6, 0.0};
  r.amplitude = 2.5e-6;
  r.frequency = 10.0;
  Tee tee;
  const Recorded run = play(loop, law, r, tee, 2000);
  ASSERT_NE(run.move, nullptr);
  ASSERT_FALSE(tee.all.empty());
  const double held = tee.all.front().reference[1];
  double worst = 0.0;
  for (const Sample& s : tee.all) {
    EXPECT_NEAR(s.reference[1], held, kMetricTolerance) << "the held reference does not move, sample " << s.index;
    worst = std::max(worst, std::abs(s.position[1] - s.reference[1]));
  }
  EXPECT_LT(worst, kHeldAxisTolerance) << "Y drifted " << worst * 1e9 << " nm while held";
  const Sample& mid = tee.all[tee.all.size() / 2];
  EXPECT_EQ(mid.mode[0], ControllerMode::kFeedforward) << "the moving axis runs the mode asked for";
  EXPECT_EQ(mid.mode[1], ControllerMode::kFeedforwardFeedback) << "the held axis is regulated";
  EXPECT_EQ(run.record->result().outcome, MoveOutcome::kSucceeded);
}

TEST(HeldAxes, AFeedforwardHoldDoesNotOpenARegulatedAxisLoop) {
  // Given both axes held in FEEDBACK on the mismatched plant, When the law is told to hold in FEEDFORWARD (what the
  // server does when it preempts a FEEDFORWARD goal), Then both stay in closed loop (FF+FB) where they were.
  LinearLoop loop = mismatchedLoop();
  loop.setSteadyState({5.0, 5.0});
  TrajectoryControlLaw law(defaultGains(), kDcGain, ControllerMode::kFeedback);
  loop.attach(&law);
  loop.run(4000);
  law.hold(ControllerMode::kFeedforward);
  Tee tee;
  loop.run(8000, &tee);
  for (int a = 0; a < 2; ++a) {
    double worst = 0.0;
    for (const Sample& s : tee.all) worst = std::max(worst, std::abs(s.position[a] - s.reference[a]));
    EXPECT_LT(worst, kHeldAxisTolerance) << "axis " << a << " drifted " << worst * 1e9 << " nm";
    EXPECT_EQ(tee.all.back().mode[a], ControllerMode::kFeedforwardFeedback) << "axis " << a;
  }
}

TEST(HeldAxes, HeldAxisErrorsAreMeasuredOverTheSameWindowAsTheMovingAxis) {
  // Given 1.5 % static X -> Y coupling, When X steps 10 um in FEEDBACK, Then the result's Y MTE and RMSTE are the
  // max and RMS of Y's reference - position over the result's window (recomputed here), nonzero, and Y has no
  // step figures (it did not step).
  LinearLoop loop = nominalLoop();
  loop.setCoupling(kCoupling);
  TrajectoryControlLaw law(defaultGains(), kDcGain, ControllerMode::kFeedback);
  Tee tee;
  const Recorded run = play(loop, law, xStep(28e-6, ControllerMode::kFeedback), tee, 100);
  ASSERT_NE(run.move, nullptr);
  const MoveResult m = run.record->result();
  ASSERT_EQ(m.outcome, MoveOutcome::kSucceeded);
  std::array<double, 2> max_abs{}, sum{};
  std::size_t n = 0;
  for (const Sample& s : tee.all) {
    if (s.index < m.window_first_index || s.index > m.window_last_index) continue;
    for (int a = 0; a < 2; ++a) {
      const double e = s.reference[a] - s.position[a];
      max_abs[a] = std::max(max_abs[a], std::abs(e));
      sum[a] += e * e;
    }
    ++n;
  }
  ASSERT_EQ(n, m.sample_count);
  for (int a = 0; a < 2; ++a) {
    EXPECT_NEAR(m.max_tracking_error[a], max_abs[a], kMetricTolerance) << "axis " << a;
    EXPECT_NEAR(m.rms_tracking_error[a], std::sqrt(sum[a] / n), kMetricTolerance) << "axis " << a;
  }
  // 1.5 % of 10 um is a 150 nm disturbance on Y; the 100 Hz loop leaves 4.4 nm of it at the step (no noise here).
  EXPECT_GT(m.max_tracking_error[1], 1e-9);
  EXPECT_GT(m.rms_tracking_error[1], 0.1e-9);
  EXPECT_NEAR(m.step[1].rise_time, 0.0, kMetricTolerance);
  EXPECT_NEAR(m.step[1].settling_time, 0.0, kMetricTolerance);
  EXPECT_NEAR(m.step[1].steady_state_error, 0.0, kMetricTolerance);
  EXPECT_TRUE(std::isfinite(m.step[0].rise_time)) << "X did step";
  // The running figures of the feedback are the same accumulators.
  const MoveProgress p = run.record->progress();
  EXPECT_NEAR(p.max_tracking_error[1], m.max_tracking_error[1], kMetricTolerance);
  const Sample& last = tee.all[p.sample_index - tee.all.front().index];  // the move's last sample
  ASSERT_EQ(last.index, p.sample_index);
  EXPECT_NEAR(p.error[1], last.reference[1] - last.position[1], kMetricTolerance);
}

TEST(HeldAxes, SaturationFlagIsSetExactlyWhileTheLawsOutputSitsAtItsLimit) {
  // Given the default PI (kp 1.2e7 V/m), When X steps 10 um (kp e = 124 V at the edge), Then the law's output sits
  // at 10 V for a while and SATURATED_X is raised in exactly those samples; Y, held near 5 V, never.
  LinearLoop loop = nominalLoop();
  TrajectoryControlLaw law(defaultGains(), kDcGain, ControllerMode::kFeedback);
  Tee tee;
  const Recorded run = play(loop, law, xStep(28e-6, ControllerMode::kFeedback), tee, 100);
  ASSERT_NE(run.move, nullptr);
  const double output_min = defaultGains()[0].gains.output_min, output_max = defaultGains()[0].gains.output_max;
  std::size_t at_limit = 0, flagged = 0;
  for (const Sample& s : tee.all) {
    const bool limit = s.command[0] >= output_max || s.command[0] <= output_min;
    const bool flag = (s.flags & xystage_driver::fault::kSaturatedX) != 0;
    at_limit += limit;
    flagged += flag;
    EXPECT_EQ(flag, limit) << "sample " << s.index << ", command " << s.command[0] << " V";
    EXPECT_FALSE(s.flags & xystage_driver::fault::kSaturatedY) << "sample " << s.index;
  }
  EXPECT_GT(at_limit, 10u) << "the step must drive the PI into its limit for the test to mean anything";
  EXPECT_EQ(flagged, at_limit);
}

TEST(HeldAxes, AHeldAxisOnItsRailIsReportedNotRegulated) {
  // Given Y resting at 0 V (the stage's state at bring-up: reference 0, output on the 0 V rail), When X steps, Then
  // the result and the feedback say "Y held at the 0 V rail: not regulated" and give Y no cross-coupling figure
  // (NaN), instead of an error that reads as a tracking figure; X keeps its figures.
  LinearLoop loop = nominalLoop();
  loop.setCoupling(kCoupling);
  TrajectoryControlLaw law(defaultGains(), kDcGain, ControllerMode::kFeedback);
  loop.setSteadyState({5.0, 0.0});
  loop.attach(&law);
  loop.run(4000);
  std::string why;
  auto move = builder().build(xStep(28e-6, ControllerMode::kFeedback), loop.measure().position, &why);
  ASSERT_NE(move, nullptr) << why;
  auto record = std::make_shared<MoveRecord>(move, kTs);
  Tee tee;
  tee.monitor.arm(record);
  law.play(move);
  loop.run(10, &tee);
  const MoveProgress early = record->progress();
  EXPECT_EQ(early.axis_note[1].rfind("Y held at the 0 V rail: not regulated", 0), 0u)
      << "the feedback says so from the first samples: " << early.axis_note[1];
  EXPECT_TRUE(std::isnan(early.max_tracking_error[1]));
  loop.run(move->totalSamples(), &tee);
  const MoveResult m = record->result();
  ASSERT_EQ(m.outcome, MoveOutcome::kSucceeded);
  EXPECT_EQ(m.axis_note[1], "Y held at the 0 V rail: not regulated (at the rail in 100.0 % of the window)");
  EXPECT_TRUE(std::isnan(m.max_tracking_error[1]));
  EXPECT_TRUE(std::isnan(m.rms_tracking_error[1]));
  EXPECT_DOUBLE_EQ(m.saturated_fraction[1], 1.0);
  EXPECT_EQ(m.axis_note[0], "") << "X is moving: its saturation during the step is no hold on a rail";
  EXPECT_TRUE(std::isfinite(m.max_tracking_error[0]));
  EXPECT_GT(m.saturated_fraction[0], 0.0) << "the step drives X's PI into its limit for a while";
  EXPECT_EQ(m.no_figure_reason, "");
  const MoveProgress p = record->progress();
  EXPECT_TRUE(std::isnan(p.max_tracking_error[1]));
  EXPECT_EQ(p.axis_note[1], m.axis_note[1]);
}

TEST(HeldAxes, ARegulatedHeldAxisHasNoNote) {
  LinearLoop loop = nominalLoop();
  TrajectoryControlLaw law(defaultGains(), kDcGain, ControllerMode::kFeedback);
  Tee tee;
  const Recorded run = play(loop, law, xStep(28e-6, ControllerMode::kFeedback), tee, 100);
  ASSERT_NE(run.move, nullptr);
  const MoveResult m = run.record->result();
  EXPECT_EQ(m.axis_note[1], "");
  EXPECT_DOUBLE_EQ(m.saturated_fraction[1], 0.0);
  EXPECT_TRUE(std::isfinite(m.max_tracking_error[1]));
}

TEST(MoveRecord, AMoveStoppedBeforeItsWindowHasNoFigureAndSaysWhy) {
  // Given a sine whose approach and settling come first, When it is held (cancel) during the approach, Then the result
  // has no window: sample_count 0, every figure NaN (never a zero error) and the reason.
  LinearLoop loop = nominalLoop();
  TrajectoryControlLaw law(defaultGains(), kDcGain, ControllerMode::kFeedback);
  loop.setSteadyState({5.0, 5.0});
  loop.attach(&law);
  loop.run(4000);
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kSine);
  r.axes = kAxisMaskX;
  r.mode = static_cast<int>(ControllerMode::kFeedback);
  r.offset = {20e-6, 0.0};
  r.amplitude = 2.5e-6;
  r.frequency = 10.0;
  std::string why;
  auto move = builder().build(r, loop.measure().position, &why);
  ASSERT_NE(move, nullptr) << why;
  ASSERT_GT(move->approach_samples, 100u);
  auto record = std::make_shared<MoveRecord>(move, kTs);
  Tee tee;
  tee.monitor.arm(record);
  law.play(move);
  loop.run(100, &tee);
  law.hold(ControllerMode::kFeedback);
  loop.run(10, &tee);
  const MoveResult m = record->result();
  EXPECT_EQ(m.outcome, MoveOutcome::kInterrupted);
  EXPECT_EQ(m.sample_count, 0u);
  for (int a = 0; a < 2; ++a) {
    EXPECT_TRUE(std::isnan(m.max_tracking_error[a])) << "axis " << a;
    EXPECT_TRUE(std::isnan(m.rms_tracking_error[a])) << "axis " << a;
    EXPECT_TRUE(std::isnan(m.saturated_fraction[a])) << "axis " << a;
  }
  EXPECT_TRUE(std::isnan(m.max_contour_error));
  EXPECT_TRUE(std::isnan(m.window_start));
  EXPECT_EQ(m.no_figure_reason.rfind("the move was stopped after 100 samples, before its metrics window opened", 0), 0u)
      << m.no_figure_reason;
}
