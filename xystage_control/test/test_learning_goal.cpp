// Tier-1 tests of LearningGoal (learning/learning_goal.h), the learning side of one Trajectory goal, on synthetic pass
// records (no loop, no ROS): what is refused before anything moves, a pass with missing samples played but not
// learned from (and said so), the next pass learning again, and what is saved.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include "xystage_control/learning/learning_goal.h"
#include "test_config.h"

using namespace xystage_control;
using namespace xystage_control::testing;

namespace {

TrajectoryRequest sine10Hz() {
  TrajectoryRequest r;
  r.type = static_cast<int>(Shape::kSine);
  r.axes = kAxisMaskX;
  r.mode = static_cast<int>(ControllerMode::kFeedforwardFeedback);
  r.offset = {20e-6, 20e-6};
  r.amplitude = 2.5e-6;
  r.frequency = 10.0;
  r.cycles = 3;
  r.settling_cycles = 1;
  return r;
}

LearningSetup setup(const std::string& directory) {
  LearningSetup s;
  s.sample_period = kTs;
  s.plants = {gxx(), gyy()};
  s.gains = defaultGains();
  s.options.max_passes = 5;
  s.directory = directory;
  return s;
}

std::shared_ptr<PreparedTrajectory> build() {
  std::string why;
  auto move = builder().build(sine10Hz(), {20e-6, 20e-6}, &why);
  EXPECT_NE(move, nullptr) << why;
  return move;
}

/// A pass of `move` as the loop would have recorded it: r - y = `error` (m, a 10 Hz sine) on every sample, except the
/// `skip` samples from the middle of the trajectory proper on, which never came.
std::unique_ptr<MoveRecord> playedPass(const std::shared_ptr<PreparedTrajectory>& move, double error,
                                       std::size_t skip = 0, std::int64_t start = 1000) {
  move->start_index.store(start);
  auto record = std::make_unique<MoveRecord>(move, kTs, true);
  const std::size_t gap = move->approach_samples + move->properSamples() / 2;
  for (std::size_t k = 0; k < move->totalSamples(); ++k) {
    if (k >= gap && k < gap + skip) continue;
    xystage_driver::Sample s{};
    s.index = static_cast<std::uint64_t>(start) + k;
    s.reference = {20e-6, 20e-6};
    s.position = {20e-6 - error * std::sin(2.0 * M_PI * 10.0 * kTs * static_cast<double>(k)), 20e-6};
    record->consume(s, 0);
  }
  EXPECT_TRUE(record->done());
  return record;
}

std::string tempDirectory() {
  char pattern[] = "/tmp/test_learning_goal_XXXXXX";
  const char* d = ::mkdtemp(pattern);
  return d ? d : "/tmp";
}

}  // namespace

TEST(LearningGoal, RefusesBeforeMovingWhatItCannotDo) {
  const auto move = build();
  const LearningSetup s = setup(tempDirectory());
  std::string why;
  LearningRequest r;
  r.passes = s.options.max_passes + 1;
  EXPECT_EQ(LearningGoal::start(r, *move, s, &why), nullptr);
  EXPECT_EQ(why, "learning_passes 6 exceeds learning/max_passes 5 (the controller's config, controller.yaml)");
  r.passes = 0;
  r.save = true;
  EXPECT_EQ(LearningGoal::start(r, *move, s, &why), nullptr);
  EXPECT_NE(why.find("learning_passes must be > 0"), std::string::npos) << why;
  r.passes = 2;
  r.learning_gain = 1.5;
  EXPECT_EQ(LearningGoal::start(r, *move, s, &why), nullptr);
  EXPECT_NE(why.find("learning_gain 1.5 refused"), std::string::npos) << why;
  // PLAY_SAVED ignores learning_passes (it plays once), so a large count is not what refuses it: the missing file is.
  LearningRequest play;
  play.mode = LearningRequest::kPlaySaved;
  play.passes = 1000;
  EXPECT_EQ(LearningGoal::start(play, *move, s, &why), nullptr);
  EXPECT_NE(why.find("no usable learned correction"), std::string::npos) << why;
}

TEST(LearningGoal, APassWithMissingSamplesIsPlayedButNotLearnedFromAndTheNextOneLearnsAgain) {
  // Given a 3-pass FF+FB goal, When pass 1 is whole, pass 2 lost 20 samples and pass 3 is whole, Then passes 1 and 3
  // are learned from and pass 2 is not; the status names pass 2 and its 20 samples; the best pass saved is a
  // learned one; and the result's pass list holds all three.
  const std::string dir = tempDirectory();
  const LearningSetup s = setup(dir);
  LearningRequest r;
  r.passes = 3;
  r.save = true;
  std::string why;
  auto first = build();
  auto goal = LearningGoal::start(r, *first, s, &why);
  ASSERT_NE(goal, nullptr) << why;
  const double errors[3] = {4e-9, 1e-9, 2e-9};  // m: pass 2 would look best, but it is not learned from
  const std::size_t skipped[3] = {0, 20, 0};
  for (int pass = 0; pass < 3; ++pass) {
    ASSERT_FALSE(goal->finished()) << pass;
    auto move = build();
    ASSERT_TRUE(goal->prepare(*move, &why)) << why;
    const auto record = playedPass(move, errors[pass], skipped[pass]);
    EXPECT_EQ(record->missingSamples(), skipped[pass]);
    goal->finishPass(*record, record->result());
  }
  EXPECT_TRUE(goal->finished());
  ASSERT_EQ(goal->passes().size(), 3u);
  EXPECT_TRUE(goal->passes()[0].learned);
  EXPECT_FALSE(goal->passes()[1].learned);
  EXPECT_TRUE(goal->passes()[2].learned);
  // The metrics of every pass are its own, the missing one's too.
  EXPECT_NEAR(goal->passes()[1].rms_error[0], errors[1] / std::sqrt(2.0), 0.02 * errors[1]);
  const std::string status = goal->status();
  EXPECT_NE(status.find("pass 2 had 20 missing samples"), std::string::npos) << status;
  EXPECT_NE(status.find("not learned from"), std::string::npos) << status;
  EXPECT_EQ(goal->bestPass(), 3) << "pass 2 is not in the learned history, so the best is 3 (2 nm against 4 nm)";
  goal->saveIfAsked();
  EXPECT_NE(goal->status().find("saved pass 3's correction"), std::string::npos) << goal->status();
  EXPECT_EQ(goal->file(), dir + "/" + goal->key() + ".yaml");
  EXPECT_EQ(::access(goal->file().c_str(), R_OK), 0) << goal->file();
}

namespace {

/// A player whose passes play `move` as the loop would have recorded it with an error of `error` m, whose pass
/// `aborted_pass` (1-based, 0 = none) ends by a fault, and whose rebuilds fail from pass `failed_rebuild` on.
struct FakePlayer {
  double error = 2e-9;
  int aborted_pass = 0;
  int failed_rebuild = 0;
  int preempt_after = 0;  ///< a preempt arrives after this pass (0 = none)
  int plays = 0, finished = 0, rebuilds = 0;
  std::vector<bool> had_last;

  PassPlayer player() {
    PassPlayer p;
    p.play = [this](const std::shared_ptr<PreparedTrajectory>& move, int pass, const PassSummary* last) {
      ++plays;
      EXPECT_EQ(pass, plays);
      had_last.push_back(last != nullptr);
      PlayedPass played;
      played.record = playedPass(move, error);
      if (pass == aborted_pass) {
        played.verdict = {GoalVerdict::End::kAborted, GoalCode::kFault, "FAULT: sensor"};
      } else {
        played.result = played.record->result();
      }
      return played;
    };
    p.finished = [this](int pass, const PassSummary&, const MoveRecord&) { EXPECT_EQ(pass, ++finished); };
    p.preempt_requested = [this] { return preempt_after > 0 && finished >= preempt_after; };
    p.rebuild = [this](std::string* why) -> std::shared_ptr<PreparedTrajectory> {
      ++rebuilds;
      if (failed_rebuild > 0 && rebuilds >= failed_rebuild) {
        *why = "x axis: outside the travel";
        return nullptr;
      }
      return build();
    };
    return p;
  }
};

std::unique_ptr<LearningGoal> startGoal(const std::string& dir, std::int64_t passes, bool save,
                                        std::shared_ptr<PreparedTrajectory>* first) {
  LearningRequest r;
  r.passes = passes;
  r.save = save;
  std::string why;
  *first = build();
  auto goal = LearningGoal::start(r, **first, setup(dir), &why);
  EXPECT_NE(goal, nullptr) << why;
  if (goal) EXPECT_TRUE(goal->prepare(**first, &why)) << why;
  return goal;
}

}  // namespace

TEST(LearningGoal, PlayPassesPlaysTheRequestedPassesRebuildingBetweenThemAndSaves) {
  // Given a 3-pass goal asked to save, When every pass plays to its end, Then three passes are played (the first
  // without a summary before it, the others with one), the goal is rebuilt twice, every pass is reported and
  // learned from, the goal succeeds and the best correction is saved.
  const std::string dir = tempDirectory();
  std::shared_ptr<PreparedTrajectory> first;
  auto goal = startGoal(dir, 3, true, &first);
  ASSERT_NE(goal, nullptr);
  FakePlayer fake;
  const GoalVerdict v = goal->playPasses(first, fake.player());
  EXPECT_EQ(v.code, GoalCode::kSuccess) << v.reason;
  EXPECT_EQ(fake.plays, 3);
  EXPECT_EQ(fake.finished, 3);
  EXPECT_EQ(fake.rebuilds, 2);
  EXPECT_EQ(fake.had_last, (std::vector<bool>{false, true, true}));
  ASSERT_EQ(goal->passes().size(), 3u);
  for (const PassSummary& p : goal->passes()) EXPECT_TRUE(p.learned);
  EXPECT_NE(goal->status().find("saved pass"), std::string::npos) << goal->status();
  EXPECT_EQ(::access(goal->file().c_str(), R_OK), 0) << goal->file();
}

TEST(LearningGoal, PlayPassesEndsOnAFaultAPreemptOrAGoalThatCannotBeBuiltAgain) {
  const std::string dir = tempDirectory();
  std::shared_ptr<PreparedTrajectory> first;
  {
    // A pass that does not end by itself ends the goal with its verdict; nothing more is played.
    auto goal = startGoal(dir, 3, false, &first);
    ASSERT_NE(goal, nullptr);
    FakePlayer fake;
    fake.aborted_pass = 2;
    const GoalVerdict v = goal->playPasses(first, fake.player());
    EXPECT_EQ(v.code, GoalCode::kFault);
    EXPECT_EQ(v.reason, "FAULT: sensor");
    EXPECT_EQ(fake.plays, 2);
    EXPECT_EQ(goal->passes().size(), 1u);
  }
  {
    // A preempt after pass 1 cancels the goal before pass 2 is built.
    auto goal = startGoal(dir, 3, false, &first);
    ASSERT_NE(goal, nullptr);
    FakePlayer fake;
    fake.preempt_after = 1;
    const GoalVerdict v = goal->playPasses(first, fake.player());
    EXPECT_EQ(v.end, GoalVerdict::End::kCanceled);
    EXPECT_EQ(v.code, GoalCode::kPreempted);
    EXPECT_EQ(v.reason, "preempted (cancelled or replaced by a newer goal) after learning pass 1");
    EXPECT_EQ(fake.plays, 1);
    EXPECT_EQ(fake.rebuilds, 0);
  }
  {
    // A goal that cannot be built again stops the passes; the ones played stand and the goal succeeds.
    auto goal = startGoal(dir, 3, false, &first);
    ASSERT_NE(goal, nullptr);
    FakePlayer fake;
    fake.failed_rebuild = 2;
    const GoalVerdict v = goal->playPasses(first, fake.player());
    EXPECT_EQ(v.code, GoalCode::kSuccess) << v.reason;
    EXPECT_EQ(fake.plays, 2);
    EXPECT_NE(goal->status().find("stopped before pass 3: x axis: outside the travel"), std::string::npos)
        << goal->status();
  }
}

TEST(LearningGoal, EachPassStartsAtTheLoopIndexTheGoalFixesAndALateStartIsReported) {
  // Given a 3-pass goal with learning/pass_pause 0.25 s (5000 samples) whose first pass starts at loop index 1000,
  // When the passes play, Then before each rebuild the goal reserves the next start, last sample + 1 + 5000, and
  // the rebuilt move names it (start_at); When pass 3 starts 321 samples late (a real-time loop ran on while the
  // update was computed), Then its summary and the status say so, and the reservations end with the last pass.
  const std::string dir = tempDirectory();
  LearningRequest r;
  r.passes = 3;
  LearningSetup s = setup(dir);
  s.options.pass_pause = 0.25;
  std::string why;
  std::shared_ptr<PreparedTrajectory> first = build();
  auto goal = LearningGoal::start(r, *first, s, &why);
  ASSERT_NE(goal, nullptr) << why;
  ASSERT_TRUE(goal->prepare(*first, &why)) << why;
  const std::int64_t total = static_cast<std::int64_t>(first->totalSamples());
  std::vector<std::int64_t> reserved, start_at, started;
  PassPlayer p;
  p.play = [&](const std::shared_ptr<PreparedTrajectory>& move, int pass, const PassSummary*) {
    start_at.push_back(move->start_at);
    const std::int64_t start = move->start_at < 0 ? 1000 : move->start_at + (pass == 3 ? 321 : 0);
    started.push_back(start);
    PlayedPass played;
    played.record = playedPass(move, 2e-9, 0, start);
    played.result = played.record->result();
    return played;
  };
  p.finished = [](int, const PassSummary&, const MoveRecord&) {};
  p.preempt_requested = [] { return false; };
  p.rebuild = [](std::string*) { return build(); };
  p.reserve = [&](std::int64_t index) { reserved.push_back(index); };
  const GoalVerdict v = goal->playPasses(first, p);
  EXPECT_EQ(v.code, GoalCode::kSuccess) << v.reason;
  const std::int64_t second = 1000 + total + 5000;
  const std::int64_t third = second + total + 5000;  // from where pass 2 really started
  EXPECT_EQ(reserved, (std::vector<std::int64_t>{second, third}));
  EXPECT_EQ(start_at, (std::vector<std::int64_t>{-1, second, third}));
  EXPECT_EQ(started, (std::vector<std::int64_t>{1000, second, third + 321}));
  ASSERT_EQ(goal->passes().size(), 3u);
  EXPECT_EQ(goal->passes()[1].start_delay, 0);
  EXPECT_EQ(goal->passes()[2].start_delay, 321);
  EXPECT_NE(goal->status().find("pass 3 started 321 samples (0.016 s) late"), std::string::npos) << goal->status();
}

TEST(LearningGoal, APassThatCannotBeBuiltAgainEndsItsReservation) {
  // Otherwise a lockstep loop would wait at the reserved index for a pass that never comes.
  const std::string dir = tempDirectory();
  std::shared_ptr<PreparedTrajectory> first;
  auto goal = startGoal(dir, 3, false, &first);
  ASSERT_NE(goal, nullptr);
  FakePlayer fake;
  fake.failed_rebuild = 1;
  PassPlayer p = fake.player();
  std::vector<std::int64_t> reserved;
  p.reserve = [&](std::int64_t index) { reserved.push_back(index); };
  goal->playPasses(first, p);
  ASSERT_EQ(reserved.size(), 2u);
  EXPECT_GT(reserved[0], 1000);
  EXPECT_EQ(reserved[1], -1);
}
