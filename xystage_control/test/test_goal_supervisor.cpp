// GoalSupervisor (tier 1): each supervision rule and the outcome mapping, with explicit times and errors.
#include <gtest/gtest.h>

#include "xystage_control/supervision/goal_supervisor.h"
#include "xystage_driver/sample.h"

namespace xystage_control {
namespace {

using Decision = GoalSupervisor::Decision;

constexpr double kPeriod = 0.1;    // s between checks, as the nodelet's default feedback_period
constexpr double kLimit = 5.0e-6;  // m, max_following_error
const std::string kLoop = "/xystage/driver";

SupervisorSettings settings() {
  SupervisorSettings s;
  s.max_following_error = kLimit;
  s.feedback_period = kPeriod;
  return s;
}

/// A snapshot with `error` on x (m) and sample `index`.
MoveProgress snapshot(double error_x, std::uint64_t index, double error_y = 0.0) {
  MoveProgress p;
  p.error = {error_x, error_y};
  p.sample_index = index;
  return p;
}

TEST(GoalSupervisor, OnePeriodBeyondTheFollowingErrorLimitDoesNotAbortTwoInARowDo) {
  GoalSupervisor s(settings(), {true, false}, 0.0);
  EXPECT_EQ(s.check(snapshot(6e-6, 100), 0.1, false), Decision::kContinue);   // one period over: a step's transient
  EXPECT_EQ(s.check(snapshot(1e-6, 200), 0.2, false), Decision::kContinue);   // back inside: the count restarts
  EXPECT_EQ(s.check(snapshot(-6e-6, 300), 0.3, false), Decision::kContinue);  // |error| counts, sign does not
  EXPECT_EQ(s.check(snapshot(-7e-6, 400), 0.4, false), Decision::kFollowingError);
  // The reason names the axis, the error and the limit in um, and the wall time it lasted.
  EXPECT_NE(s.reason().find("following error on x: -7 um"), std::string::npos) << s.reason();
  EXPECT_NE(s.reason().find("max_following_error 5 um for 0.20 s"), std::string::npos) << s.reason();
  // Final: later calls repeat the decision.
  EXPECT_EQ(s.check(snapshot(0.0, 500), 0.5, false), Decision::kFollowingError);
}

TEST(GoalSupervisor, ErrorExactlyAtTheLimitDoesNotCount) {
  GoalSupervisor s(settings(), {true, true}, 0.0);
  for (int k = 1; k <= 10; ++k) {
    EXPECT_EQ(s.check(snapshot(kLimit, 100 * k, -kLimit), k * kPeriod, false), Decision::kContinue) << "check " << k;
  }
}

TEST(GoalSupervisor, FollowingErrorIsCheckedOnMovingAxesOnlyAndNamesTheWorstOne) {
  GoalSupervisor held_x(settings(), {false, true}, 0.0);
  for (int k = 1; k <= 5; ++k) {
    EXPECT_EQ(held_x.check(snapshot(50e-6, 100 * k), k * kPeriod, false), Decision::kContinue) << "x holds";
  }
  GoalSupervisor both(settings(), {true, true}, 0.0);
  both.check(snapshot(6e-6, 100, 9e-6), 0.1, false);
  EXPECT_EQ(both.check(snapshot(6e-6, 200, 9e-6), 0.2, false), Decision::kFollowingError);
  EXPECT_NE(both.reason().find("on y: 9 um"), std::string::npos) << both.reason();
}

TEST(GoalSupervisor, ZeroLimitSwitchesTheFollowingErrorCheckOff) {
  SupervisorSettings off = settings();
  off.max_following_error = 0.0;
  GoalSupervisor s(off, {true, true}, 0.0);
  for (int k = 1; k <= 5; ++k) EXPECT_EQ(s.check(snapshot(1e-3, 100 * k), k * kPeriod, false), Decision::kContinue);
}

TEST(GoalSupervisor, StalledSampleIndexAbortsOnlyAfterTheWatchdogTime) {
  constexpr double kStart = 1000.0;  // s, any monotonic origin
  GoalSupervisor s(settings(), {true, false}, kStart);
  EXPECT_EQ(s.check(snapshot(0.0, 42), kStart + 1.0, false), Decision::kContinue);  // last progress at +1 s
  EXPECT_EQ(s.check(snapshot(0.0, 42), kStart + 5.9, false), Decision::kContinue);
  EXPECT_EQ(s.check(snapshot(0.0, 42), kStart + 6.0, false), Decision::kContinue) << "exactly 5 s: not yet";
  EXPECT_EQ(s.check(snapshot(0.0, 42), kStart + 6.001, false), Decision::kNoProgress);
}

TEST(GoalSupervisor, NoSampleAtAllCountsFromTheStartOfTheMove) {
  GoalSupervisor s(settings(), {true, false}, 10.0);
  EXPECT_EQ(s.check(snapshot(0.0, 0), 14.9, false), Decision::kContinue);
  EXPECT_EQ(s.check(snapshot(0.0, 0), 15.1, false), Decision::kNoProgress);
}

TEST(GoalSupervisor, NewSamplesKeepTheWatchdogQuiet) {
  GoalSupervisor s(settings(), {true, false}, 0.0);
  for (int k = 1; k <= 200; ++k) {  // 20 s of wall time, every check with a new index
    ASSERT_EQ(s.check(snapshot(0.0, 2000 * k), k * kPeriod, false), Decision::kContinue) << "check " << k;
  }
}

TEST(GoalSupervisor, PreemptWinsOverAFollowingErrorInTheSamePeriod) {
  GoalSupervisor s(settings(), {true, false}, 0.0);
  s.check(snapshot(6e-6, 100), 0.1, false);
  EXPECT_EQ(s.check(snapshot(6e-6, 200), 0.2, true), Decision::kPreempt);
}

TEST(GoalSupervisor, VerdictPreemptedCancelsEvenIfTheMoveCompletedMeanwhile) {
  GoalSupervisor s(settings(), {true, false}, 0.0);
  s.check(snapshot(0.0, 100), 0.1, true);
  const GoalVerdict v = s.verdict(MoveOutcome::kSucceeded, 0, true, kLoop);
  EXPECT_EQ(v.end, GoalVerdict::End::kCanceled);
  EXPECT_EQ(v.code, GoalCode::kPreempted);
  EXPECT_EQ(v.reason, "preempted: holding at the reference of the last sample played");
  // A move replaced inside the loop (MoveOutcome::kInterrupted) is PREEMPTED too.
  GoalSupervisor t(settings(), {true, false}, 0.0);
  EXPECT_EQ(t.verdict(MoveOutcome::kInterrupted, 0, true, kLoop).code, GoalCode::kPreempted);
}

TEST(GoalSupervisor, VerdictSuccessHasNoReason) {
  GoalSupervisor s(settings(), {true, false}, 0.0);
  const GoalVerdict v = s.verdict(MoveOutcome::kSucceeded, 0, true, kLoop);
  EXPECT_EQ(v.end, GoalVerdict::End::kSucceeded);
  EXPECT_EQ(v.code, GoalCode::kSuccess);
  EXPECT_EQ(v.reason, "");
}

TEST(GoalSupervisor, VerdictFaultGivesOneOfThreeReasons) {
  namespace fault = xystage_driver::fault;
  // 1. following error: its own reason, whatever the loop's flags.
  GoalSupervisor following(settings(), {true, false}, 0.0);
  following.check(snapshot(8e-6, 100), 0.1, false);
  following.check(snapshot(8e-6, 200), 0.2, false);
  GoalVerdict v = following.verdict(MoveOutcome::kFaulted, fault::kSafeState | fault::kSensorNan, true, kLoop);
  EXPECT_EQ(v.code, GoalCode::kFault);
  EXPECT_EQ(v.end, GoalVerdict::End::kAborted);
  EXPECT_EQ(v.reason, following.reason());
  // 2. safe state: the reason names the fault flags and the reset service.
  GoalSupervisor safe(settings(), {true, false}, 0.0);
  v = safe.verdict(MoveOutcome::kFaulted, fault::kSafeState | fault::kSensorNan, true, kLoop);
  EXPECT_EQ(v.code, GoalCode::kFault);
  EXPECT_NE(v.reason.find("safe state during the move (SENSOR_NAN|SAFE_STATE)"), std::string::npos) << v.reason;
  EXPECT_NE(v.reason.find("call /xystage/driver/reset_fault"), std::string::npos) << v.reason;
  // 3. no samples: with the driver still there, and with the driver gone.
  GoalSupervisor stalled(settings(), {true, false}, 0.0);
  EXPECT_EQ(stalled.check(snapshot(0.0, 0), 5.5, false), Decision::kNoProgress);
  v = stalled.verdict(MoveOutcome::kFaulted, 0, true, kLoop);
  EXPECT_EQ(v.reason, "the loop stopped delivering samples during the move");
  v = stalled.verdict(MoveOutcome::kFaulted, 0, false, kLoop);
  EXPECT_EQ(v.code, GoalCode::kFault);
  EXPECT_NE(v.reason.find("'/xystage/driver' is gone"), std::string::npos) << v.reason;
}

TEST(GoalSupervisor, VerdictOfAGoalStoppedByTheEStopNamesTheEStopAndWhatToDo) {
  namespace fault = xystage_driver::fault;
  GoalSupervisor s(settings(), {true, false}, 0.0);
  const GoalVerdict v = s.verdict(MoveOutcome::kFaulted, fault::kSafeState | fault::kEStop, true, kLoop);
  EXPECT_EQ(v.code, GoalCode::kFault);
  EXPECT_EQ(v.end, GoalVerdict::End::kAborted);
  EXPECT_NE(v.reason.find("the e-stop input was asserted during the move (ESTOP|SAFE_STATE)"), std::string::npos)
      << v.reason;
  EXPECT_NE(v.reason.find("release the e-stop, then call /xystage/driver/reset_fault"), std::string::npos) << v.reason;
}

TEST(CheckReady, NamesWhatIsMissingInOrder) {
  Readiness r;  // nothing attached yet
  auto v = checkReady(r, kLoop);
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->code, GoalCode::kNotReady);
  EXPECT_EQ(v->end, GoalVerdict::End::kAborted);
  EXPECT_NE(v->reason.find("not attached to a running sample loop (loop '/xystage/driver')"), std::string::npos);
  r.attached = true;  // attached, but the driver has gone since
  v = checkReady(r, kLoop);
  ASSERT_TRUE(v.has_value());
  EXPECT_NE(v->reason.find("'/xystage/driver' is gone"), std::string::npos) << v->reason;
  r.loop_alive = true;  // law not running (the loop holds its safe state)
  v = checkReady(r, kLoop);
  ASSERT_TRUE(v.has_value());
  EXPECT_NE(v->reason.find("or the loop is in its safe state"), std::string::npos) << v->reason;
  r.law_running = true;
  v = checkReady(r, kLoop);
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->reason, "no sample from the loop '/xystage/driver' within 2 s");
  r.have_sample = true;
  r.sample_flags = xystage_driver::fault::kSafeState;
  v = checkReady(r, kLoop);
  ASSERT_TRUE(v.has_value());
  EXPECT_NE(v->reason.find("reset_fault first"), std::string::npos) << v->reason;
  r.sample_flags = xystage_driver::fault::kSaturatedX;  // saturation alone does not stop a goal
  EXPECT_FALSE(checkReady(r, kLoop).has_value());
}

}  // namespace
}  // namespace xystage_control
