// What the driver does when the control law it was running goes away without the driver stopping (the controller
// nodelet unloaded, or its loader killed): decides, from periodic polls of "is a law attached", when the loss
// began, the rest-ramp command to give while it lasts, and when the stack is to be shut down. ROS-free; the
// driver nodelet polls it from a wall timer (never from the loop thread).
#pragma once

#include <algorithm>

#include "xystage_driver/sample.h"

namespace xystage_driver {

struct ControllerLossConfig {
  bool ramp_to_rest = false;  ///< false: hold the last command; true: ramp to rest_voltage over ramp_time
  double ramp_time = 0.5;     ///< s of loop time
  AxisArray rest_voltage{0.0, 0.0};
  double shutdown_after = 0.0;  ///< s of wall time after the loss at which the stack shuts down; 0 = never
};

class ControllerWatch {
 public:
  enum class Event { kNone, kLost, kReturned, kShutdown };

  explicit ControllerWatch(const ControllerLossConfig& config) : config_(config) {}

  /// One poll: `attached` as the loop says now, `wall` the wall clock (s), `loop_time` / `command` of the
  /// latest sample. Reports each change once; kShutdown once, shutdown_after s into a loss.
  Event poll(bool attached, double wall, double loop_time, const AxisArray& command) {
    if (attached) {
      const bool was_lost = lost_;
      seen_ = true;
      lost_ = false;
      shutdown_sent_ = false;
      return was_lost ? Event::kReturned : Event::kNone;
    }
    if (!seen_) return Event::kNone;  // no controller yet: an open-loop bring-up, nothing was lost
    if (!lost_) {
      lost_ = true;
      lost_wall_ = wall;
      lost_loop_time_ = loop_time;
      from_ = command;
      return Event::kLost;
    }
    if (config_.shutdown_after > 0.0 && !shutdown_sent_ && wall - lost_wall_ >= config_.shutdown_after) {
      shutdown_sent_ = true;
      return Event::kShutdown;
    }
    return Event::kNone;
  }

  bool lost() const { return lost_; }
  double lostSinceWall() const { return lost_wall_; }
  /// While lost and ramping: the command for loop time `loop_time`, linear from the command at the loss to
  /// rest_voltage, reached after ramp_time (and held there).
  AxisArray rampCommand(double loop_time) const {
    const double f =
        config_.ramp_time > 0.0 ? std::clamp((loop_time - lost_loop_time_) / config_.ramp_time, 0.0, 1.0) : 1.0;
    AxisArray v;
    for (int a = 0; a < kAxisCount; ++a) v[a] = from_[a] + (config_.rest_voltage[a] - from_[a]) * f;
    return v;
  }
  bool rampDone(double loop_time) const {
    return config_.ramp_time <= 0.0 || loop_time - lost_loop_time_ >= config_.ramp_time;
  }
  const ControllerLossConfig& config() const { return config_; }

 private:
  ControllerLossConfig config_;
  bool seen_ = false;
  bool lost_ = false;
  bool shutdown_sent_ = false;
  double lost_wall_ = 0.0;
  double lost_loop_time_ = 0.0;
  AxisArray from_{0.0, 0.0};
};

}  // namespace xystage_driver
