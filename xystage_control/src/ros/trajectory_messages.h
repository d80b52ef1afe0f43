// Conversions between the Trajectory action's messages and the control core's types (field by field, SI).
#pragma once

#include <cstdint>

#include <actionlib/server/action_server.h>

#include "xystage_control/learning/learning_goal.h"
#include "xystage_control/supervision/goal_supervisor.h"
#include "xystage_control/supervision/move_monitor.h"
#include "xystage_control/supervision/scan_imaging.h"
#include "xystage_control/trajectory/trajectory.h"
#include "xystage_msgs/TrajectoryAction.h"

namespace xystage_control {

TrajectoryRequest toRequest(const xystage_msgs::TrajectoryGoal& goal);
LearningRequest toLearningRequest(const xystage_msgs::TrajectoryGoal& goal);
ImageGoal toImageGoal(const xystage_msgs::TrajectoryGoal& goal);
xystage_msgs::TrajectoryFeedback toFeedback(const MoveProgress& progress);
/// The same during pass `pass` (1-based) of a learning goal, with the last finished pass's errors (none: zeros).
xystage_msgs::TrajectoryFeedback toFeedback(const MoveProgress& progress, int pass, const PassSummary* last);
/// The metrics part of the result; `missed`: deadlines missed during the move.
void fillResult(const MoveResult& move, std::uint64_t missed, xystage_msgs::TrajectoryResult* result);
/// The learning part of the result: per-pass arrays, passes run, best pass, status, key, file.
void fillLearningResult(const LearningGoal& learning, xystage_msgs::TrajectoryResult* result);
/// End the goal as the verdict says (succeeded / canceled = PREEMPTED / aborted), with its code and reason.
void endGoal(actionlib::ServerGoalHandle<xystage_msgs::TrajectoryAction>& handle, const GoalVerdict& verdict,
             xystage_msgs::TrajectoryResult result);

}  // namespace xystage_control
