// Start-up homing: once the controller has attached, the stage goes from where the loop left it (at bring-up both
// commands sit on their 0 V rail, where an axis is not regulated) smoothly to home/position, unless a goal came
// first. A wall timer waits for the first sample (the move starts from the measured position).
#pragma once

#include <atomic>
#include <string>

#include <ros/node_handle.h>
#include <ros/wall_timer.h>

#include "controller_config.h"
#include "xystage_control/law/trajectory_control_law.h"
#include "xystage_control/supervision/move_monitor.h"

namespace xystage_control {

class StartupHome {
 public:
  /// `config`, `law` and `monitor` outlive this object; `param` names home/position in the messages.
  StartupHome(const ControllerConfig& config, TrajectoryControlLaw* law, const MoveMonitor* monitor, std::string param)
      : config_(config), law_(law), monitor_(monitor), param_(std::move(param)) {}

  /// After attaching: go home at the first sample, when home/at_start says so.
  void start(ros::NodeHandle& nh);
  /// A goal arrived (any thread): homing is not wanted any more.
  void goalArrived() { goal_seen_.store(true); }
  void stop() { timer_.stop(); }

 private:
  void goHome(const ros::WallTimerEvent&);

  const ControllerConfig& config_;
  TrajectoryControlLaw* law_;
  const MoveMonitor* monitor_;
  std::string param_;
  ros::WallTimer timer_;
  std::atomic<bool> goal_seen_{false};
};

}  // namespace xystage_control
