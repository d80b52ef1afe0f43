// TrajectoryBuilder (trajectory_builder.h): the checks every shape shares, the dispatch to the shape's builder,
// then the hysteresis compensation of the built move.
#include "xystage_control/trajectory/trajectory_builder.h"

#include <cmath>
#include <cstdint>
#include <utility>

#include "refusal_text.h"
#include "xystage_control/trajectory/hysteresis_compensation.h"
#include "xystage_control/trajectory/identification_trajectory.h"
#include "xystage_control/trajectory/linear_shapes.h"
#include "xystage_control/trajectory/path_trajectory.h"
#include "xystage_control/trajectory/raster_trajectory.h"
#include "xystage_control/trajectory/trigger_events.h"

namespace xystage_control {
namespace {

using refusal_text::fail;
using refusal_text::format;

/// The fields every shape but IDENTIFY shares: type, mode, axes, finite numbers, no negative count or duration, the
/// direction; and that the stage's position is known.
bool checkSharedFields(const TrajectoryRequest& r, const AxisArray& from, std::string* why_not) {
  if (r.type < 0 || r.type > static_cast<int>(Shape::kRaster)) {
    return fail(why_not,
                "type " + std::to_string(r.type) +
                    " is not a supported shape (STEP=0, STAIRCASE=1, SINE=2, TRIANGLE=3, CIRCLE=4, IDENTIFY=5, "
                    "PATH=6, RASTER=7)");
  }
  const Shape shape = static_cast<Shape>(r.type);
  if (r.mode != static_cast<int>(ControllerMode::kFeedback) &&
      r.mode != static_cast<int>(ControllerMode::kFeedforwardFeedback) &&
      r.mode != static_cast<int>(ControllerMode::kFeedforward)) {
    return fail(why_not, "mode " + std::to_string(r.mode) +
                             " cannot track a trajectory: use FEEDBACK=1, FEEDFORWARD_FEEDBACK=2 or FEEDFORWARD=3");
  }
  if (r.axes < 1 || r.axes > 3) {
    return fail(why_not, "axes " + std::to_string(r.axes) + " is not a valid mask (AXIS_X=1, AXIS_Y=2, AXIS_XY=3)");
  }
  if (shape == Shape::kCircle && r.axes != 3) {
    return fail(why_not, "CIRCLE needs axes = AXIS_XY (3), got " + std::to_string(r.axes));
  }
  const std::pair<const char*, double> scalars[] = {
      {"target[0]", r.target[0]},   {"target[1]", r.target[1]},        {"step_height", r.step_height},
      {"step_dwell", r.step_dwell}, {"duration", r.duration},          {"offset[0]", r.offset[0]},
      {"offset[1]", r.offset[1]},   {"amplitude", r.amplitude},        {"frequency", r.frequency},
      {"speed", r.speed},           {"approach_time", r.approach_time}};
  for (const auto& [name, value] : scalars) {
    if (!std::isfinite(value)) {
      return fail(why_not, std::string(name) + " is not a finite number");
    }
  }
  if (!std::isfinite(from[0]) || !std::isfinite(from[1])) {
    return fail(why_not, "the stage's current position is unknown (no valid sample yet)");
  }
  const std::pair<const char*, std::int64_t> counts[] = {{"step_count", r.step_count},
                                                         {"cycles", r.cycles},
                                                         {"settling_cycles", r.settling_cycles},
                                                         {"harmonics", r.harmonics}};
  for (const auto& [name, value] : counts) {
    if (value < 0) {
      return fail(why_not, std::string(name) + " must not be negative (got " + std::to_string(value) + ")");
    }
  }
  const std::pair<const char*, double> non_negative[] = {{"duration", r.duration},   {"approach_time", r.approach_time},
                                                         {"speed", r.speed},         {"step_dwell", r.step_dwell},
                                                         {"frequency", r.frequency}, {"amplitude", r.amplitude}};
  for (const auto& [name, value] : non_negative) {
    if (value < 0.0) {
      return fail(why_not, std::string(name) + format(" must not be negative (got %g)", value));
    }
  }
  if (r.direction < -1 || r.direction > 1) {
    return fail(why_not, "direction must be +1 (counter-clockwise), -1 (clockwise) or 0 (default +1), got " +
                             std::to_string(r.direction));
  }
  return true;
}

using ShapeBuilder = bool (*)(const TrajectoryRequest&, const TrajectorySettings&, LinearShape*, std::string*);

/// The builder of a level or periodic shape (nullptr for the shapes built elsewhere).
ShapeBuilder linearShapeBuilder(Shape shape) {
  switch (shape) {
    case Shape::kStep:
      return buildStep;
    case Shape::kStaircase:
      return buildStaircase;
    case Shape::kSine:
      return buildSine;
    case Shape::kTriangle:
      return buildTriangle;
    case Shape::kCircle:
      return buildCircle;
    case Shape::kIdentify:
    case Shape::kPath:
    case Shape::kRaster:
      break;
  }
  return nullptr;
}

}  // namespace

TrajectoryBuilder::TrajectoryBuilder(TrajectorySettings settings, std::array<InverseModel, 2> inverse)
    : settings_(std::move(settings)), inverse_(std::move(inverse)) {
  settings_.validate();
}

void TrajectoryBuilder::setHysteresis(int axis, std::optional<hysteresis::HysteresisModel> model) {
  if (model) model->validate();
  hysteresis_.at(axis) = std::move(model);
}

std::shared_ptr<PreparedTrajectory> TrajectoryBuilder::build(const TrajectoryRequest& r, const AxisArray& from,
                                                             std::string* why_not) const {
  std::shared_ptr<PreparedTrajectory> t = buildLinear(r, from, why_not);
  if (t == nullptr || !compensateHysteresis(t.get(), hysteresis_, from, settings_, why_not, hysteresis_path_)) return nullptr;
  if (!addTriggerEvents(r, settings_.sample_period, t.get(), why_not)) return nullptr;
  return t;
}

std::shared_ptr<PreparedTrajectory> TrajectoryBuilder::buildLinear(const TrajectoryRequest& r, const AxisArray& from,
                                                                   std::string* why_not) const {
  if (!r.input_error.empty()) {
    fail(why_not, r.input_error);
    return nullptr;
  }
  if (r.type == static_cast<int>(Shape::kIdentify)) return buildIdentification(r, from, settings_, inverse_, why_not);
  if (!checkSharedFields(r, from, why_not)) return nullptr;
  const Shape shape = static_cast<Shape>(r.type);
  if (shape == Shape::kPath) return buildPath(settings_, inverse_, r, from, why_not);
  if (shape == Shape::kRaster) return buildRaster(settings_, inverse_, r, from, why_not);

  LinearShape linear;
  linear.move = std::make_shared<PreparedTrajectory>();
  PreparedTrajectory& t = *linear.move;
  t.shape = shape;
  const ControllerMode mode = static_cast<ControllerMode>(r.mode);
  t.mode = {mode, mode};
  t.moving = {(r.axes & kAxisMaskX) != 0, (r.axes & kAxisMaskY) != 0};
  t.dc_gain = {inverse_[0].dcGain(), inverse_[1].dcGain()};
  if (!linearShapeBuilder(shape)(r, settings_, &linear, why_not)) return nullptr;
  return finishLinearShape(linear, r, settings_, inverse_, from, why_not);
}

}  // namespace xystage_control
