#include "xystage_control/supervision/goal_supervisor.h"

#include <cmath>
#include <cstdio>
#include <utility>

#include "xystage_driver/sample.h"
#include "xystage_driver/sample_loop.h"  // describeFaultFlags
#include "xystage_params/config_error.h"

namespace xystage_control {
namespace {
const char* const kAxisNames[2] = {"x", "y"};

GoalVerdict notReady(std::string reason) {
  return {GoalVerdict::End::kAborted, GoalCode::kNotReady, std::move(reason)};
}
}  // namespace

void SupervisorSettings::validate() const {
  using xystage_params::require;
  require(max_following_error >= 0.0 && std::isfinite(max_following_error), "max_following_error",
          "must be >= 0 m (0 = off)");
  require(following_error_periods >= 1, "following_error_periods", "must be >= 1");
  require(feedback_period > 0.0 && feedback_period <= 10.0, "feedback_period", "must be in (0, 10] s");
  require(no_progress_timeout > 0.0 && std::isfinite(no_progress_timeout), "no_progress_timeout", "must be > 0 s");
}

std::optional<GoalVerdict> checkReady(const Readiness& r, const std::string& loop_name) {
  if (r.attached && !r.loop_alive) {
    return notReady("the sample loop '" + loop_name +
                    "' is gone (the driver nodelet was unloaded); restart the "
                    "driver and the controller");
  }
  if (!r.attached || !r.law_running) {
    return notReady("the controller is not attached to a running sample loop (loop '" + loop_name +
                    "'), or the loop is in its safe state");
  }
  if (!r.have_sample) return notReady("no sample from the loop '" + loop_name + "' within 2 s");
  if (r.sample_flags & xystage_driver::fault::kSafeState) {
    return notReady("the loop is in its safe state (fault flags 0x" + std::to_string(r.sample_flags) +
                    "); call /xystage/driver/reset_fault first");
  }
  return std::nullopt;
}

GoalSupervisor::GoalSupervisor(const SupervisorSettings& settings, std::array<bool, 2> moving, double start_time)
    : settings_(settings), moving_(moving), last_progress_time_(start_time) {}

GoalSupervisor::Decision GoalSupervisor::check(const MoveProgress& p, double now, bool preempt_requested) {
  if (decision_ != Decision::kContinue) return decision_;
  if (preempt_requested) return decision_ = Decision::kPreempt;
  // Following error: the stage no longer follows the command (amplifier saturated or failed, actuator
  // blocked). Several feedback periods in a row, so that the transient of a step never counts.
  int worst = -1;
  for (int a = 0; a < 2; ++a) {
    if (settings_.max_following_error > 0.0 && moving_[a] && std::abs(p.error[a]) > settings_.max_following_error &&
        (worst < 0 || std::abs(p.error[a]) > std::abs(p.error[worst]))) {
      worst = a;
    }
  }
  over_limit_ = worst >= 0 ? over_limit_ + 1 : 0;
  if (over_limit_ >= settings_.following_error_periods) {
    char text[256];
    std::snprintf(text, sizeof(text),
                  "following error on %s: %.3g um, beyond max_following_error %.3g um for %.2f s of wall time "
                  "(amplifier saturated or failed, or the actuator blocked?); holding the reference",
                  kAxisNames[worst], p.error[worst] * 1e6, settings_.max_following_error * 1e6,
                  settings_.following_error_periods * settings_.feedback_period);
    reason_ = text;
    return decision_ = Decision::kFollowingError;
  }
  if (p.sample_index != last_index_) {
    last_index_ = p.sample_index;
    last_progress_time_ = now;
  } else if (now - last_progress_time_ > settings_.no_progress_timeout) {
    return decision_ = Decision::kNoProgress;
  }
  return Decision::kContinue;
}

GoalVerdict GoalSupervisor::verdict(MoveOutcome outcome, std::uint32_t fault_flags, bool loop_alive,
                                    const std::string& loop_name) const {
  if (decision_ == Decision::kPreempt || outcome == MoveOutcome::kInterrupted) {
    return {GoalVerdict::End::kCanceled, GoalCode::kPreempted,
            "preempted: holding at the reference of the last sample played"};
  }
  if (outcome != MoveOutcome::kFaulted) return {GoalVerdict::End::kSucceeded, GoalCode::kSuccess, ""};
  GoalVerdict v{GoalVerdict::End::kAborted, GoalCode::kFault, ""};
  if (decision_ == Decision::kFollowingError) {
    v.reason = reason_;
  } else if (fault_flags & xystage_driver::fault::kEStop) {
    v.reason = "the e-stop input was asserted during the move (" + xystage_driver::describeFaultFlags(fault_flags) +
               "): the loop holds its safe state; release the e-stop, then call " + loop_name + "/reset_fault";
  } else if (fault_flags & xystage_driver::fault::kSafeState) {
    v.reason = "the loop entered its safe state during the move (" + xystage_driver::describeFaultFlags(fault_flags) +
               "); call " + loop_name + "/reset_fault once the cause is gone";
  } else if (!loop_alive) {
    v.reason = "the loop stopped delivering samples during the move: the sample loop '" + loop_name +
               "' is gone (the driver nodelet was unloaded)";
  } else {
    v.reason = "the loop stopped delivering samples during the move";
  }
  return v;
}

}  // namespace xystage_control
