#include "trajectory_messages.h"

#include "xystage_control/identification/excitation.h"

namespace xystage_control {

using identification::ExcitationKind;
static_assert(static_cast<int>(Shape::kIdentify) == xystage_msgs::TrajectoryGoal::IDENTIFY &&
                  static_cast<int>(ExcitationKind::kSquare) == xystage_msgs::TrajectoryGoal::EXCITATION_SQUARE &&
                  static_cast<int>(ExcitationKind::kSweptSine) == xystage_msgs::TrajectoryGoal::EXCITATION_SWEPT_SINE &&
                  static_cast<int>(ExcitationKind::kMultisine) == xystage_msgs::TrajectoryGoal::EXCITATION_MULTISINE &&
                  static_cast<int>(ExcitationKind::kPrbs) == xystage_msgs::TrajectoryGoal::EXCITATION_PRBS,
              "Shape and ExcitationKind must match Trajectory.action's constants");

TrajectoryRequest toRequest(const xystage_msgs::TrajectoryGoal& g) {
  TrajectoryRequest r;
  r.type = g.type;
  r.axes = g.axes;
  r.mode = g.mode;
  r.target = {g.target[0], g.target[1]};
  r.step_height = g.step_height;
  r.step_count = g.step_count;
  r.step_dwell = g.step_dwell;
  r.duration = g.duration;
  r.offset = {g.offset[0], g.offset[1]};
  r.amplitude = g.amplitude;
  r.frequency = g.frequency;
  r.speed = g.speed;
  r.direction = g.direction;
  r.cycles = g.cycles;
  r.settling_cycles = g.settling_cycles;
  r.harmonics = g.harmonics;
  r.approach_time = g.approach_time;
  r.excitation = g.excitation;
  r.excitation_amplitude = g.excitation_amplitude;
  r.bias = {g.bias[0], g.bias[1]};
  r.band_min = g.band_min;
  r.band_max = g.band_max;
  r.excitation_period = g.excitation_period;
  r.crest_factor = g.crest_factor;
  r.seed = g.seed;
  return r;
}

xystage_msgs::TrajectoryFeedback toFeedback(const MoveProgress& p) {
  xystage_msgs::TrajectoryFeedback f;
  f.progress = p.progress;
  f.elapsed = p.elapsed;
  f.sample_index = p.sample_index;
  for (int a = 0; a < 2; ++a) {
    f.error[a] = p.error[a];
    f.max_tracking_error[a] = p.max_tracking_error[a];
    f.rms_tracking_error[a] = p.rms_tracking_error[a];
  }
  return f;
}

void fillResult(const MoveResult& m, std::uint64_t missed, xystage_msgs::TrajectoryResult* r) {
  r->trajectory_first_index = m.trajectory_first_index;
  r->window_first_index = m.window_first_index;
  r->window_last_index = m.window_last_index;
  r->window_start = m.window_start;
  r->window_end = m.window_end;
  r->sample_count = m.sample_count;
  r->missed_deadlines = missed;
  r->lost_samples = m.lost_samples;
  for (int a = 0; a < 2; ++a) {
    r->max_tracking_error[a] = m.max_tracking_error[a];
    r->rms_tracking_error[a] = m.rms_tracking_error[a];
    r->rise_time[a] = m.step[a].rise_time;
    r->overshoot[a] = m.step[a].overshoot;
    r->settling_time[a] = m.step[a].settling_time;
    r->steady_state_error[a] = m.step[a].steady_state_error;
    r->time_constant[a] = m.step[a].time_constant;
  }
  r->max_contour_error = m.max_contour_error;
  r->rms_contour_error = m.rms_contour_error;
}

void endGoal(actionlib::ServerGoalHandle<xystage_msgs::TrajectoryAction>& handle, const GoalVerdict& v,
             xystage_msgs::TrajectoryResult r) {
  static_assert(static_cast<int>(GoalCode::kSuccess) == xystage_msgs::TrajectoryResult::SUCCESS &&
                    static_cast<int>(GoalCode::kInvalidGoal) == xystage_msgs::TrajectoryResult::INVALID_GOAL &&
                    static_cast<int>(GoalCode::kPreempted) == xystage_msgs::TrajectoryResult::PREEMPTED &&
                    static_cast<int>(GoalCode::kFault) == xystage_msgs::TrajectoryResult::FAULT &&
                    static_cast<int>(GoalCode::kNotReady) == xystage_msgs::TrajectoryResult::NOT_READY,
                "GoalCode must match Trajectory.action's error codes");
  r.error_code = static_cast<std::uint8_t>(v.code);
  r.error_string = v.reason;
  switch (v.end) {
    case GoalVerdict::End::kSucceeded:
      handle.setSucceeded(r);
      break;
    case GoalVerdict::End::kCanceled:
      handle.setCanceled(r, v.reason);
      break;  // ACTIVE/PREEMPTING -> PREEMPTED
    case GoalVerdict::End::kAborted:
      handle.setAborted(r, v.reason);
      break;
  }
}

}  // namespace xystage_control
