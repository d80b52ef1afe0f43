// Tier-1 tests of the control law on linear plants: bumpless attach and mode switches, the hand-offs, the
// metrics of MoveMonitor against an independent recomputation, and no allocation in update().
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "linear_loop.h"
#include "test_config.h"
#include "xystage_driver/testing/counting_allocator.h"  // defines operator new for this binary

using namespace xystage_control;
using namespace xystage_control::testing;
using xystage_driver::DiscreteStateSpace;

using xystage_driver::testing::g_allocations;
using xystage_driver::testing::g_count_allocations;

namespace {
const AxisArray kDcGain{3.715e-6, 3.664e-6};

LinearLoop nominalLoop() {
  return LinearLoop(DiscreteStateSpace::zeroOrderHold(gxx(), kTs), DiscreteStateSpace::zeroOrderHold(gyy(), kTs), kTs);
}

/// The "true" plant for these tests differs from the nominal model: 5 % more DC gain on X, 4 % less on Y.
LinearLoop mismatchedLoop() {
  auto scaled = [](xystage_driver::TransferFunction tf, double k) {
    std::vector<double> num = tf.numerator();
    for (double& c : num) c *= k;
    return xystage_driver::TransferFunction(num, tf.denominator());
  };
  return LinearLoop(DiscreteStateSpace::zeroOrderHold(scaled(gxx(), 1.05), kTs),
                    DiscreteStateSpace::zeroOrderHold(scaled(gyy(), 0.96), kTs), kTs);
}

TrajectoryRequest sine10Hz(ControllerMode mode) {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kSine);
  r.axes = kAxisMaskX;
  r.mode = static_cast<int>(mode);
  r.offset = {20e-6, 20e-6};
  r.amplitude = 2.5e-6;
  r.frequency = 10.0;
  return r;
}

struct Run {
  MoveResult result;
  std::shared_ptr<PreparedTrajectory> move;
};

Run runMove(LinearLoop& loop, TrajectoryControlLaw& law, const TrajectoryRequest& r) {
  MoveMonitor monitor;
  std::string why;
  xystage_driver::Sample latest;
  auto move = builder().build(r, loop.measure().position, &why);
  EXPECT_NE(move, nullptr) << why;
  if (!move) return {};
  auto record = std::make_shared<MoveRecord>(move, kTs);
  monitor.arm(record);
  law.play(move);
  loop.run(move->totalSamples() + 10, &monitor);
  return {record->result(), move};
}
}  // namespace

TEST(TrajectoryControlLaw, AttachIsBumplessAndHoldsTheLastVoltage) {
  LinearLoop loop = nominalLoop();
  loop.setSteadyState({5.0, 5.0});
  TrajectoryControlLaw law(defaultGains(), kDcGain);
  loop.attach(&law);
  loop.run(100);
  EXPECT_NEAR(loop.command()[0], 5.0, 1e-12);
  // A hold in FEEDBACK: the PID takes over from 5 V without a jump.
  law.hold(ControllerMode::kFeedback);
  loop.run(1);
  EXPECT_NEAR(loop.command()[0], 5.0, 1e-6);
  loop.run(2000);
  // Holds where it was: 5 V through the discretised Gxx (its DC gain is Eq. 37's within 1e-4).
  EXPECT_NEAR(loop.measure().position[0], 5.0 * 3.715e-6, 2e-9);
}

TEST(TrajectoryControlLaw, FeedbackStartModeHoldsThePositionFromTheLastVoltage) {
  // Given a law made to start in FEEDBACK, When it is attached to a stage resting at 5 V, Then its first command is
  // the 5 V (bumpless) and it then holds the position it found, in closed loop.
  LinearLoop loop = nominalLoop();
  loop.setSteadyState({5.0, 5.0});
  const double start = loop.measure().position[0];
  TrajectoryControlLaw law(defaultGains(), kDcGain, ControllerMode::kFeedback);
  loop.attach(&law);
  loop.run(1);
  EXPECT_NEAR(loop.command()[0], 5.0, 1e-9);
  loop.run(4000);
  EXPECT_NEAR(loop.measure().position[0], start, 1e-12);
  xystage_driver::ControlOutput out;
  law.update(loop.measure(), kTs, out);
  EXPECT_EQ(out.mode[0], ControllerMode::kFeedback);
  EXPECT_NEAR(out.reference[0], start, 1e-15);
}

TEST(TrajectoryControlLaw, FeedforwardCutsTenHertzErrorsOnAMismatchedPlant) {
  // Given a true plant 5 % off the nominal model, When a 5 um p-p 10 Hz sine is tracked with FB and with FF+FB,
  // Then the feedforward cuts MTE and RMSTE by >= 70 % (Table VI's claim), from metrics of the sample stream.
  std::array<MoveResult, 2> results;
  int i = 0;
  for (ControllerMode mode : {ControllerMode::kFeedback, ControllerMode::kFeedforwardFeedback}) {
    LinearLoop loop = mismatchedLoop();
    loop.setSteadyState({5.0, 5.0});
    TrajectoryControlLaw law(defaultGains(), kDcGain);
    loop.attach(&law);
    results[i++] = runMove(loop, law, sine10Hz(mode)).result;
  }
  ASSERT_EQ(results[0].outcome, MoveOutcome::kSucceeded);
  ASSERT_EQ(results[1].outcome, MoveOutcome::kSucceeded);
  EXPECT_EQ(results[0].sample_count, 10000u);
  EXPECT_LT(results[1].max_tracking_error[0], 0.3 * results[0].max_tracking_error[0]);
  EXPECT_LT(results[1].rms_tracking_error[0], 0.3 * results[0].rms_tracking_error[0]);
  // Linear loop, so FF+FB leaves only (mismatch 5 %) / |1 + L(10 Hz)| of the sine: well under 10 nm.
  EXPECT_LT(results[1].max_tracking_error[0], 10e-9);
}

TEST(TrajectoryControlLaw, MetricsMatchAnIndependentRecomputationFromTheSamples) {
  LinearLoop loop = nominalLoop();
  loop.setSteadyState({5.0, 5.0});
  TrajectoryControlLaw law(defaultGains(), kDcGain);
  loop.attach(&law);
  std::string why;
  auto move = builder().build(sine10Hz(ControllerMode::kFeedback), loop.measure().position, &why);
  ASSERT_NE(move, nullptr) << why;
  // Record every sample ourselves, and let the monitor compute.
  struct Recorder : xystage_driver::SampleObserver {
    std::vector<xystage_driver::Sample> all;
    void onSamples(const xystage_driver::Sample* s, std::size_t n, std::uint64_t) override {
      all.insert(all.end(), s, s + n);
    }
  };
  struct Tee : xystage_driver::SampleObserver {
    MoveMonitor* monitor = nullptr;
    Recorder* recorder = nullptr;
    void onSamples(const xystage_driver::Sample* s, std::size_t n, std::uint64_t lost) override {
      monitor->onSamples(s, n, lost);
      recorder->onSamples(s, n, lost);
    }
  };
  MoveMonitor monitor;
  Recorder recorder;
  Tee tee;
  tee.monitor = &monitor;
  tee.recorder = &recorder;
  auto record = std::make_shared<MoveRecord>(move, kTs);
  monitor.arm(record);
  law.play(move);
  const std::uint64_t first = loop.index();
  loop.run(move->totalSamples() + 500, &tee);
  const MoveResult r = record->result();
  ASSERT_EQ(r.outcome, MoveOutcome::kSucceeded);
  EXPECT_EQ(r.trajectory_first_index, first);
  EXPECT_EQ(r.window_first_index, first + move->approach_samples + move->settling_samples);
  EXPECT_EQ(r.window_last_index, first + move->totalSamples() - 1);
  EXPECT_NEAR(r.window_start, 1.0, 1e-12);  // 10 settling cycles of 10 Hz
  EXPECT_NEAR(r.window_end, 1.5 - kTs, 1e-12);
  double max_abs = 0.0, sum = 0.0;
  std::size_t n = 0;
  for (const auto& s : recorder.all) {
    if (s.index < r.window_first_index || s.index > r.window_last_index) continue;
    const double e = s.reference[0] - s.position[0];
    max_abs = std::max(max_abs, std::abs(e));
    sum += e * e;
    ++n;
  }
  EXPECT_EQ(n, r.sample_count);
  EXPECT_NEAR(r.max_tracking_error[0], max_abs, 1e-15);
  EXPECT_NEAR(r.rms_tracking_error[0], std::sqrt(sum / n), 1e-15);
  EXPECT_GT(max_abs, 1e-9);  // FB alone at 10 Hz does leave an error: the test can fail
}

TEST(TrajectoryControlLaw, ModeSwitchAndRetuneAreBumpless) {
  LinearLoop loop = nominalLoop();
  loop.setSteadyState({5.0, 5.0});
  TrajectoryControlLaw law(defaultGains(), kDcGain);
  loop.attach(&law);
  law.hold(ControllerMode::kFeedback);
  loop.run(4000);
  const double before = loop.command()[0];
  law.hold(ControllerMode::kFeedforwardFeedback);  // FB -> FF+FB: the static FF appears, the integral gives it back
  loop.run(1);
  EXPECT_NEAR(loop.command()[0], before, 1e-4);
  auto gains = defaultGains();
  gains[0].gains.kp *= 2.0;
  gains[0].gains.ki *= 2.0;
  law.setGains(gains);
  const std::uint64_t acknowledged = law.acknowledgedGains();
  loop.run(1);
  EXPECT_GT(law.acknowledgedGains(), acknowledged);
  EXPECT_NEAR(loop.command()[0], before, 1e-4);
}

TEST(TrajectoryControlLaw, PreemptHoldsWhereTheReferenceWasAndMarksTheEnd) {
  LinearLoop loop = nominalLoop();
  loop.setSteadyState({5.0, 5.0});
  TrajectoryControlLaw law(defaultGains(), kDcGain);
  loop.attach(&law);
  std::string why;
  auto move = builder().build(sine10Hz(ControllerMode::kFeedforwardFeedback), loop.measure().position, &why);
  ASSERT_NE(move, nullptr) << why;
  MoveMonitor monitor;
  auto record = std::make_shared<MoveRecord>(move, kTs);
  monitor.arm(record);
  law.play(move);
  loop.run(move->approach_samples + 3000, &monitor);
  xystage_driver::Sample last;
  ASSERT_TRUE(monitor.latest(&last));
  law.hold(ControllerMode::kFeedforwardFeedback);
  loop.run(4000, &monitor);
  EXPECT_EQ(move->end_index.load(), static_cast<std::int64_t>(last.index + 1));
  EXPECT_EQ(record->result().outcome, MoveOutcome::kInterrupted);
  EXPECT_EQ(record->result().samples_seen, move->approach_samples + 3000);
  xystage_driver::Sample held;
  ASSERT_TRUE(monitor.latest(&held));
  EXPECT_NEAR(held.reference[0], last.reference[0], 1e-9);  // the hold keeps (one sample later) the reference
  EXPECT_NEAR(held.position[0], held.reference[0], 2e-9);
}

namespace {
/// The reference of every sample of a move against the prepared one at (index - start): what the law played.
class ReferenceCheck final : public xystage_driver::SampleObserver {
 public:
  explicit ReferenceCheck(std::shared_ptr<const PreparedTrajectory> move) : move_(std::move(move)) {}
  void onSamples(const xystage_driver::Sample* samples, std::size_t count, std::uint64_t) override {
    const std::int64_t start = move_->start_index.load();
    for (std::size_t i = 0; i < count; ++i) {
      const xystage_driver::Sample& s = samples[i];
      if (start < 0 || s.index < static_cast<std::uint64_t>(start)) continue;
      const std::uint64_t k = s.index - static_cast<std::uint64_t>(start);
      if (k < move_->approach_samples || k >= move_->totalSamples()) continue;
      ++checked;
      worst = std::max(worst, std::abs(s.reference[0] - move_->reference[0][k - move_->approach_samples]));
      skipped += s.skipped_before;
    }
  }
  std::uint64_t checked = 0, skipped = 0;
  double worst = 0.0;  // m

 private:
  std::shared_ptr<const PreparedTrajectory> move_;
};

class Tee final : public xystage_driver::SampleObserver {
 public:
  Tee(xystage_driver::SampleObserver& a, xystage_driver::SampleObserver& b) : a_(a), b_(b) {}
  void onSamples(const xystage_driver::Sample* samples, std::size_t count, std::uint64_t lost) override {
    a_.onSamples(samples, count, lost);
    b_.onSamples(samples, count, lost);
  }

 private:
  xystage_driver::SampleObserver &a_, &b_;
};
}  // namespace

TEST(TrajectoryControlLaw, SkippedSlotsKeepTheMoveOnItsWallClockScheduleWithSaneTracking) {
  // Given the 10 Hz FF+FB sine on the nominal plant, When the loop skips 3 slots before every 50th sample (6 % of
  // the slots: far more than the 1-2 % of deadlines a loaded machine misses), Then each sample's reference is the
  // prepared reference at its index (the move advanced through the skipped slots, so it ends at the same index as
  // without skips), and the PID, integrating and differentiating over the elapsed 4 Ts, keeps the tracking error
  // under 1 nm RMS and 10 nm max.
  std::array<MoveResult, 2> results;
  for (int run = 0; run < 2; ++run) {
    LinearLoop loop = nominalLoop();
    loop.setSteadyState({5.0, 5.0});
    TrajectoryControlLaw law(defaultGains(), kDcGain);
    loop.attach(&law);
    if (run == 1) loop.skipSlots(50, 3);
    std::string why;
    auto move = builder().build(sine10Hz(ControllerMode::kFeedforwardFeedback), loop.measure().position, &why);
    ASSERT_NE(move, nullptr) << why;
    auto record = std::make_shared<MoveRecord>(move, kTs);
    MoveMonitor monitor;
    monitor.arm(record);
    ReferenceCheck check(move);
    Tee tee(monitor, check);
    law.play(move);
    loop.run(move->totalSamples() + 10, &tee);
    results[run] = record->result();
    ASSERT_EQ(results[run].outcome, MoveOutcome::kSucceeded) << "run " << run;
    // The window ends at the move's last planned index (or up to 3 before it, when that slot was skipped).
    const std::uint64_t planned_last = results[run].trajectory_first_index + move->totalSamples() - 1;
    EXPECT_LE(results[run].window_last_index, planned_last) << "run " << run;
    EXPECT_GE(results[run].window_last_index + 3, planned_last) << "run " << run;
    EXPECT_GT(check.checked, move->properSamples() / 2) << "run " << run;
    EXPECT_LT(check.worst, 1e-15) << "run " << run << ": references are the prepared ones at the sample's index";
    EXPECT_EQ(check.skipped > 0, run == 1) << "run " << run;
  }
  EXPECT_LT(results[1].samples_seen, results[0].samples_seen) << "the skipped slots were not run";
  // Without skips the nominal plant is inverted exactly (error ~1e-20 m); each skip leaves a transient of tens of
  // pm (the output held 4 Ts). A reference that did not advance through the skips would lag by 30 ms: um errors.
  constexpr double kSaneRms = 1e-9, kSaneMax = 10e-9;  // m
  EXPECT_LT(results[1].rms_tracking_error[0], kSaneRms);
  EXPECT_LT(results[1].max_tracking_error[0], kSaneMax);
}

TEST(TrajectoryControlLaw, TellsThePausingLoopWhenItNeedsTimeAndStartsAMoveAtTheIndexItNames) {
  // Given a law holding after attach, Then it is idle; When a move is offered, Then it is busy (the move waits in
  // the hand-off) and stays busy while the move plays, and idle again the sample after its last one.
  using xystage_driver::TimeDemand;
  LinearLoop loop = nominalLoop();
  loop.setSteadyState({5.0, 5.0});
  TrajectoryControlLaw law(defaultGains(), kDcGain, ControllerMode::kFeedback);
  loop.attach(&law);
  loop.run(10);
  EXPECT_EQ(law.demand(10), TimeDemand::kIdle);
  std::string why;
  TrajectoryRequest step;
  step.type = static_cast<int>(Shape::kStep);
  step.axes = kAxisMaskX;
  step.mode = static_cast<int>(ControllerMode::kFeedback);
  step.target = {20e-6, 20e-6};
  step.duration = 0.01;
  auto move = builder().build(step, loop.measure().position, &why);
  ASSERT_NE(move, nullptr) << why;
  law.play(move);
  EXPECT_EQ(law.demand(10), TimeDemand::kBusy) << "a move waits in the hand-off";
  loop.run(1);
  EXPECT_EQ(move->start_index.load(), 10);
  const std::uint64_t last = 10 + move->totalSamples() - 1;
  loop.run(move->totalSamples() - 1);  // up to and with its last sample
  EXPECT_EQ(law.demand(last + 1), TimeDemand::kBusy) << "the sample that ends the move still runs";
  loop.run(1);
  EXPECT_EQ(law.demand(last + 2), TimeDemand::kIdle);

  // When the next move is reserved for index S = last + 1000, Then the law is busy before S and waits for the
  // hand-off at S (a lockstep loop does not run S); When the move comes with start_at = S early (at S - 500), Then
  // the law holds until S and the move's first sample is exactly S.
  const std::int64_t S = static_cast<std::int64_t>(last) + 1000;
  law.reserveStart(S);
  EXPECT_EQ(law.demand(last + 2), TimeDemand::kBusy);
  loop.run(static_cast<std::size_t>(S - 500 - static_cast<std::int64_t>(last + 2)));
  auto next = builder().build(step, loop.measure().position, &why);
  ASSERT_NE(next, nullptr) << why;
  next->start_at = S;
  law.play(next);
  loop.run(1);  // polled at S - 500: deferred
  EXPECT_EQ(next->start_index.load(), -1);
  EXPECT_EQ(law.demand(static_cast<std::uint64_t>(S - 499)), TimeDemand::kBusy) << "a deferred move needs time";
  loop.run(499);
  EXPECT_EQ(next->start_index.load(), -1) << "not before S";
  loop.run(1);
  EXPECT_EQ(next->start_index.load(), S);
  EXPECT_EQ(law.demand(static_cast<std::uint64_t>(S + 1)), TimeDemand::kBusy);
  loop.run(next->totalSamples() + 1);
  EXPECT_EQ(law.demand(loop.measure().index), TimeDemand::kIdle) << "the reservation was served by the move";

  // A reservation nobody serves: busy up to it, a wait for the hand-off at it; a hold (a cancel) ends it.
  const std::uint64_t now = loop.measure().index;
  law.reserveStart(static_cast<std::int64_t>(now) + 3);
  EXPECT_EQ(law.demand(now + 2), TimeDemand::kBusy);
  EXPECT_EQ(law.demand(now + 3), TimeDemand::kWaitForHandoff);
  law.hold(ControllerMode::kFeedback);
  loop.run(1);
  EXPECT_EQ(law.demand(now + 3), TimeDemand::kIdle);
}

TEST(TrajectoryControlLaw, AMoveOfferedAfterItsStartIndexStartsAtOnceAndItsDelayIsTheDifference) {
  // Real-time pacing: the loop ran past the reserved index before the update ended; the move starts when it comes.
  LinearLoop loop = nominalLoop();
  loop.setSteadyState({5.0, 5.0});
  TrajectoryControlLaw law(defaultGains(), kDcGain, ControllerMode::kFeedback);
  loop.attach(&law);
  law.reserveStart(100);
  loop.run(350);
  std::string why;
  TrajectoryRequest step;
  step.type = static_cast<int>(Shape::kStep);
  step.axes = kAxisMaskX;
  step.mode = static_cast<int>(ControllerMode::kFeedback);
  step.target = {20e-6, 20e-6};
  step.duration = 0.01;
  auto move = builder().build(step, loop.measure().position, &why);
  ASSERT_NE(move, nullptr) << why;
  move->start_at = 100;
  law.play(move);
  loop.run(1);
  EXPECT_EQ(move->start_index.load(), 350);
  EXPECT_EQ(move->start_index.load() - move->start_at, 250);
}

TEST(TrajectoryControlLaw, UpdateDoesNotAllocate) {
  LinearLoop loop = nominalLoop();
  loop.setSteadyState({5.0, 5.0});
  TrajectoryControlLaw law(defaultGains(), kDcGain);
  loop.attach(&law);
  std::string why;
  auto move = builder().build(sine10Hz(ControllerMode::kFeedforwardFeedback), loop.measure().position, &why);
  ASSERT_NE(move, nullptr);
  law.play(move);
  law.setGains(defaultGains());
  g_allocations = 0;
  xystage_driver::ControlOutput out;
  g_count_allocations = true;
  for (int k = 0; k < 30000; ++k) law.update(loop.measure(), kTs, out);
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0u);
  // The counter works: an allocation under the flag is seen.
  g_count_allocations = true;
  void* p = ::operator new(16);
  g_count_allocations = false;
  ::operator delete(p);
  EXPECT_EQ(g_allocations.load(), 1u);
}

TEST(MoveRecord, CapturesTheErrorOfEverySampleOfTheTrajectoryProperAndCountsTheMissingOnes) {
  // Given a learning pass's record (capture on) of a 10 Hz FF+FB sine, When the samples of its approach and of the
  // trajectory proper arrive with 3 slots skipped, Then properError() holds r - y at each sample of the trajectory
  // proper (0 at the 3), missingSamples() is 3, and consume() allocated nothing.
  constexpr double kRoundOff = 1e-20;  // m: r - (r - e) at r = 20 um is e within a few ulps of 2e-5 m
  std::string why;
  auto move = builder().build(sine10Hz(ControllerMode::kFeedforwardFeedback), {20e-6, 20e-6}, &why);
  ASSERT_NE(move, nullptr) << why;
  const std::uint64_t start = 1000;
  move->start_index.store(static_cast<std::int64_t>(start));
  MoveRecord record(move, kTs, true);
  ASSERT_EQ(record.properError()[0].size(), move->properSamples());
  EXPECT_TRUE(record.properError()[1].empty()) << "a held axis has no error to learn from";
  const std::size_t approach = move->approach_samples;
  const std::set<std::size_t> skipped{approach + 10, approach + 11, approach + 500};  // samples of the move
  auto errorAt = [](std::size_t k) { return 1e-9 * std::sin(0.001 * static_cast<double>(k)); };
  g_allocations = 0;
  g_count_allocations = true;
  for (std::size_t k = 0; k < move->totalSamples(); ++k) {
    if (skipped.count(k)) continue;
    xystage_driver::Sample s{};
    s.index = start + k;
    s.reference = {20e-6, 20e-6};
    s.position = {20e-6 - errorAt(k), 20e-6};
    record.consume(s, 0);
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations, 0u);
  EXPECT_TRUE(record.done());
  EXPECT_EQ(record.missingSamples(), 3u);
  for (std::size_t k = approach; k < move->totalSamples(); ++k) {
    const double expected = skipped.count(k) ? 0.0 : errorAt(k);
    ASSERT_NEAR(record.properError()[0][k - approach], expected, kRoundOff) << "sample " << k - approach;
  }
  MoveRecord plain(move, kTs);
  EXPECT_TRUE(plain.properError()[0].empty()) << "without capture nothing is allocated";
  EXPECT_EQ(plain.missingSamples(), 0u);
}
