// The policy that supervises one Trajectory goal while the loop plays it, without ROS and without clocks:
// the action thread passes in what it saw (progress snapshots from the MoveMonitor, wall time, the preempt
// flag) once per feedback period, and gets back what to do. Also the mapping from how a goal ended to the
// action result's error_code and error_string. Every rule is unit-tested with numbers (test_goal_supervisor).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "xystage_control/supervision/move_monitor.h"

namespace xystage_control {

/// Trajectory.action's result codes (xystage_msgs::TrajectoryResult; the nodelet static_asserts they match).
enum class GoalCode : std::uint8_t { kSuccess = 0, kInvalidGoal = 1, kPreempted = 2, kFault = 3, kNotReady = 4 };

/// How the action server ends the goal, and what the result says.
struct GoalVerdict {
  enum class End { kSucceeded, kCanceled, kAborted };
  End end = End::kSucceeded;
  GoalCode code = GoalCode::kSuccess;
  std::string reason;  ///< error_string ("" on success)
};

struct SupervisorSettings {
  double max_following_error = 5.0e-6;  ///< m; 0 = the check is off
  int following_error_periods = 2;      ///< consecutive feedback periods beyond the limit that abort the move
  double feedback_period = 0.1;         ///< s of wall time between two check() calls (for the reason text)
  double no_progress_timeout = 5.0;     ///< s of wall time without a new sample index that abort the move

  /// Throws xystage_params::ConfigError naming the field: max_following_error >= 0 m (0 = off),
  /// following_error_periods >= 1, feedback_period in (0, 10] s, no_progress_timeout > 0 s.
  void validate() const;
};

/// Before a goal is taken: NOT_READY with a reason, or nothing when the goal may run.
struct Readiness {
  bool attached = false;           ///< the controller attached its law to the loop (LoopLink::attached)
  bool loop_alive = false;         ///< the driver still owns the loop (the weak handle locks)
  bool law_running = false;        ///< the loop runs the law (false while the loop is in its safe state)
  bool have_sample = false;        ///< a sample arrived within the wait
  std::uint32_t sample_flags = 0;  ///< fault:: bits of that sample
};
std::optional<GoalVerdict> checkReady(const Readiness& r, const std::string& loop_name);

class GoalSupervisor {
 public:
  enum class Decision {
    kContinue,        ///< keep waiting for the move
    kPreempt,         ///< cancel or newer goal: hold where the reference is, then end as PREEMPTED
    kFollowingError,  ///< hold the reference and end as FAULT (reason())
    kNoProgress,      ///< the loop stopped delivering samples: end as FAULT
  };

  /// `moving`: the axes the move drives (only those are checked for following error); `start_time`: wall
  /// time (s, any monotonic origin) when the move was handed to the loop.
  GoalSupervisor(const SupervisorSettings& settings, std::array<bool, 2> moving, double start_time);

  /// One feedback period: `progress` as seen at wall time `now` (s), `preempt_requested` from the server.
  /// The first decision other than kContinue is final; later calls repeat it.
  Decision check(const MoveProgress& progress, double now, bool preempt_requested);

  /// The verdict for the move's end. `outcome`: the MoveRecord's; `fault_flags`: the loop's at the end;
  /// `loop_alive`: whether the driver still owns the loop.
  GoalVerdict verdict(MoveOutcome outcome, std::uint32_t fault_flags, bool loop_alive,
                      const std::string& loop_name) const;

  Decision decision() const { return decision_; }
  /// Why kFollowingError was decided ("" otherwise).
  const std::string& reason() const { return reason_; }

 private:
  SupervisorSettings settings_;
  std::array<bool, 2> moving_;
  Decision decision_ = Decision::kContinue;
  std::string reason_;
  int over_limit_ = 0;  // consecutive periods with an error beyond the limit
  std::uint64_t last_index_ = 0;
  double last_progress_time_;
};

}  // namespace xystage_control
