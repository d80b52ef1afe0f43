// TrajectoryBuilder: turns a TrajectoryRequest into the PreparedTrajectory the loop plays, off-line, checked against
// the travel, the amplifier range and the model's frequency range (trajectory.h). One builder per shape does the
// shape's own part (linear_shapes.h, path_trajectory.h, raster_trajectory.h, identification_trajectory.h); the
// hysteresis compensation comes last (hysteresis_compensation.h).
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>

#include "xystage_control/control/feedforward.h"
#include "xystage_control/hysteresis/prandtl_ishlinskii.h"
#include "xystage_control/trajectory/hysteresis_compensation.h"
#include "xystage_control/trajectory/trajectory.h"

namespace xystage_control {

class TrajectoryBuilder {
 public:
  TrajectoryBuilder(TrajectorySettings settings, std::array<InverseModel, 2> inverse);
  /// Turns hysteresis compensation on for `axis` (the model validated: ConfigError), or off with nullopt.
  void setHysteresis(int axis, std::optional<hysteresis::HysteresisModel> model);
  const std::optional<hysteresis::HysteresisModel>& hysteresis(int axis) const { return hysteresis_[axis]; }
  /// Where the loop applies the inverse (hysteresis_compensation.h; default the feedforward).
  void setHysteresisPath(HysteresisPath path) { hysteresis_path_ = path; }
  HysteresisPath hysteresisPath() const { return hysteresis_path_; }

  /// Validate `request` and, when valid, build the whole move from the stage's current position `from` (m).
  /// Returns nullptr and sets *why_not to what was wrong (which field, which value, which limit) otherwise.
  std::shared_ptr<PreparedTrajectory> build(const TrajectoryRequest& request, const AxisArray& from,
                                            std::string* why_not) const;

  const TrajectorySettings& settings() const { return settings_; }
  const InverseModel& inverse(int axis) const { return inverse_[axis]; }

 private:
  std::shared_ptr<PreparedTrajectory> buildLinear(const TrajectoryRequest& request, const AxisArray& from,
                                                  std::string* why_not) const;

  TrajectorySettings settings_;
  std::array<InverseModel, 2> inverse_;
  std::array<std::optional<hysteresis::HysteresisModel>, 2> hysteresis_;
  HysteresisPath hysteresis_path_ = HysteresisPath::kFeedforward;
};

}  // namespace xystage_control
