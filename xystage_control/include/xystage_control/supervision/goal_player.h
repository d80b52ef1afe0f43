// One move of a goal played to its end, as every goal's move is: the monitor armed on it, the law given it, the goal
// supervisor asked every feedback period (following error, watchdog, preempt), a controlled hold on a preempt or a
// following error, and the goal's verdict. ROS-free: the action server gives its preempt flag, whether the process is
// shutting down and its feedback publisher as callbacks.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "xystage_control/law/trajectory_control_law.h"
#include "xystage_control/supervision/goal_supervisor.h"
#include "xystage_control/supervision/loop_link.h"
#include "xystage_control/supervision/move_monitor.h"
#include "xystage_control/supervision/preempt_hold.h"
#include "xystage_control/supervision/scan_imaging.h"

namespace xystage_control {

class GoalPlayer {
 public:
  struct Hooks {
    std::function<bool()> preempt_requested;            ///< a cancel or a newer goal has arrived
    std::function<bool()> shutting_down;                ///< the process is going down: stop as on a preempt
    std::function<void(const MoveProgress&)> feedback;  ///< every feedback period while not preempted
    /// Every feedback period, after feedback (may be empty): e.g. to publish the images as they build.
    std::function<void(MoveRecord&)> period;
  };
  struct Played {
    GoalVerdict verdict;
    MoveResult result;                   ///< the move's metrics
    std::shared_ptr<MoveRecord> record;  ///< its samples (with the per-sample error when captured)
    std::uint64_t missed_deadlines = 0;  ///< the loop's, while the move played
  };

  /// Every pointer outlives this object.
  GoalPlayer(TrajectoryControlLaw* law, MoveMonitor* monitor, LoopLink* link, PreemptHold* preempt,
             SupervisorSettings settings, std::string loop_name, double sample_period)
      : law_(law),
        monitor_(monitor),
        link_(link),
        preempt_(preempt),
        settings_(settings),
        loop_name_(std::move(loop_name)),
        sample_period_(sample_period) {}

  /// Plays `move` to its end, or until the supervisor ends it. `capture`: record its per-sample error (a learning
  /// pass). `image`: form the image it plans from the move's samples (nullptr: none).
  Played play(const std::shared_ptr<PreparedTrajectory>& move, bool capture, const Hooks& hooks,
              const ImagePlan* image = nullptr);

 private:
  TrajectoryControlLaw* law_;
  MoveMonitor* monitor_;
  LoopLink* link_;
  PreemptHold* preempt_;
  SupervisorSettings settings_;
  std::string loop_name_;
  double sample_period_;
};

}  // namespace xystage_control
