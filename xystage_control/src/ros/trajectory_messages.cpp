#include "trajectory_messages.h"

#include "xystage_control/trajectory/excitation.h"

namespace xystage_control {

namespace {

/// PATH from joint_trajectory (joints xystage_x_joint / xystage_y_joint, m, time_from_start); a mapping it cannot
/// make goes into r->input_error, which the builder reports as the refusal.
void fromJointTrajectory(const xystage_msgs::TrajectoryGoal& g, TrajectoryRequest* r) {
  const trajectory_msgs::JointTrajectory& jt = g.joint_trajectory;
  if (g.type != xystage_msgs::TrajectoryGoal::PATH) {
    r->input_error = "joint_trajectory has points but type is not PATH (6): only PATH goals read it";
    return;
  }
  if (!g.path_time.empty() || !g.path_x.empty() || !g.path_y.empty()) {
    r->input_error = "joint_trajectory and path_time / path_x / path_y are both given: use one of them";
    return;
  }
  int column[2] = {-1, -1};
  for (std::size_t i = 0; i < jt.joint_names.size(); ++i) {
    const std::string& name = jt.joint_names[i];
    const int axis = name == "xystage_x_joint" ? 0 : name == "xystage_y_joint" ? 1 : -1;
    if (axis < 0 || column[axis] >= 0) {
      r->input_error = "joint_trajectory.joint_names[" + std::to_string(i) + "] = '" + name + "' is " +
                       (axis < 0 ? "not xystage_x_joint or xystage_y_joint" : "given twice");
      return;
    }
    column[axis] = static_cast<int>(i);
  }
  for (int a = 0; a < 2; ++a) {
    const bool moving = (g.axes >> a) & 1;
    if (moving && column[a] < 0) {
      r->input_error = std::string("joint_trajectory has no ") + (a == 0 ? "xystage_x_joint" : "xystage_y_joint") +
                       " but axes moves " + (a == 0 ? "X" : "Y");
      return;
    }
  }
  r->path_time.clear();
  for (std::size_t k = 0; k < jt.points.size(); ++k) {
    const auto& p = jt.points[k];
    if (p.positions.size() != jt.joint_names.size()) {
      r->input_error = "joint_trajectory.points[" + std::to_string(k) + "] (sample " + std::to_string(k) + ") has " +
                       std::to_string(p.positions.size()) + " positions for " +
                       std::to_string(jt.joint_names.size()) + " joint_names";
      return;
    }
    r->path_time.push_back(p.time_from_start.toSec());
    if (g.axes & 1) r->path_x.push_back(p.positions[column[0]]);
    if (g.axes & 2) r->path_y.push_back(p.positions[column[1]]);
  }
}

}  // namespace
using identification::ExcitationKind;
static_assert(static_cast<int>(Shape::kIdentify) == xystage_msgs::TrajectoryGoal::IDENTIFY &&
                  static_cast<int>(ExcitationKind::kSquare) == xystage_msgs::TrajectoryGoal::EXCITATION_SQUARE &&
                  static_cast<int>(ExcitationKind::kSweptSine) == xystage_msgs::TrajectoryGoal::EXCITATION_SWEPT_SINE &&
                  static_cast<int>(ExcitationKind::kMultisine) == xystage_msgs::TrajectoryGoal::EXCITATION_MULTISINE &&
                  static_cast<int>(ExcitationKind::kPrbs) == xystage_msgs::TrajectoryGoal::EXCITATION_PRBS &&
                  static_cast<int>(ExcitationKind::kTriangle) == xystage_msgs::TrajectoryGoal::EXCITATION_TRIANGLE,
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
  r.path_time = g.path_time;
  r.path_x = g.path_x;
  r.path_y = g.path_y;
  r.path_settling_time = g.path_settling_time;
  r.raster_fast_axis = g.raster_fast_axis;
  r.raster_line_rate = g.raster_line_rate;
  r.raster_lines = g.raster_lines;
  r.raster_origin = {g.raster_origin[0], g.raster_origin[1]};
  r.raster_size = {g.raster_size[0], g.raster_size[1]};
  r.raster_slow_mode = g.raster_slow_mode;
  r.raster_turnaround = g.raster_turnaround;
  r.raster_pixels = g.raster_pixels;
  r.in_position_tolerance = g.in_position_tolerance;
  r.in_position_dwell = g.in_position_dwell;
  if (!g.joint_trajectory.points.empty()) fromJointTrajectory(g, &r);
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

ImageGoal toImageGoal(const xystage_msgs::TrajectoryGoal& g) {
  static_assert(xystage_msgs::TrajectoryGoal::IMAGE_BINNING_MEASURED == static_cast<int>(Binning::kMeasured) &&
                    xystage_msgs::TrajectoryGoal::IMAGE_BINNING_REFERENCE == static_cast<int>(Binning::kReference),
                "Binning must match Trajectory.action's constants");
  ImageGoal r;
  r.input = g.image_input;
  r.pixels = {g.image_pixels[0], g.image_pixels[1]};
  r.binning = g.image_binning;
  r.origin = {g.image_origin[0], g.image_origin[1]};
  r.size = {g.image_size[0], g.image_size[1]};
  return r;
}

LearningRequest toLearningRequest(const xystage_msgs::TrajectoryGoal& g) {
  static_assert(static_cast<int>(LearningRequest::kFromZero) == xystage_msgs::TrajectoryGoal::LEARN_FROM_ZERO &&
                    static_cast<int>(LearningRequest::kContinue) == xystage_msgs::TrajectoryGoal::LEARN_CONTINUE &&
                    static_cast<int>(LearningRequest::kPlaySaved) == xystage_msgs::TrajectoryGoal::LEARN_PLAY_SAVED,
                "LearningRequest::Mode must match Trajectory.action's constants");
  LearningRequest r;
  r.mode = g.learning_mode;
  r.passes = g.learning_passes;
  r.save = g.save_learned;
  r.learning_gain = g.learning_gain;
  return r;
}

xystage_msgs::TrajectoryFeedback toFeedback(const MoveProgress& p, int pass, const PassSummary* last) {
  xystage_msgs::TrajectoryFeedback f = toFeedback(p);
  f.learning_pass = static_cast<std::uint32_t>(pass);
  for (int a = 0; a < 2 && last; ++a) {
    f.pass_rms_error[a] = last->rms_error[a];
    f.pass_max_error[a] = last->max_error[a];
  }
  return f;
}

void fillLearningResult(const LearningGoal& learning, xystage_msgs::TrajectoryResult* r) {
  r->learning_passes_run = static_cast<std::uint32_t>(learning.passes().size());
  r->learning_best_pass = static_cast<std::uint32_t>(learning.bestPass());
  for (const PassSummary& p : learning.passes()) {
    r->pass_rms_error_x.push_back(p.rms_error[0]);
    r->pass_rms_error_y.push_back(p.rms_error[1]);
    r->pass_max_error_x.push_back(p.max_error[0]);
    r->pass_max_error_y.push_back(p.max_error[1]);
    r->pass_rolled_back.push_back(p.rolled_back);
    r->pass_learning_gain.push_back(p.learning_gain);
  }
  r->learning_status = learning.status();
  r->learning_key = learning.key();
  r->learning_file = learning.file();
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
    f.axis_note[a] = p.axis_note[a];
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
    r->saturated_fraction[a] = m.saturated_fraction[a];
    r->axis_note[a] = m.axis_note[a];
  }
  r->no_figure_reason = m.no_figure_reason;
  r->max_contour_error = m.max_contour_error;
  r->rms_contour_error = m.rms_contour_error;
  r->line_first_index = m.line_first_index;
  r->retrace_first_index = m.retrace_first_index;
  r->line_rms_error = m.line_rms_error;
  r->line_max_error = m.line_max_error;
  r->line_straightness = m.line_straightness;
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
