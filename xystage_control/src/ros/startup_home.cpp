#include "startup_home.h"

#include <memory>

#include <ros/console.h>

namespace xystage_control {

void StartupHome::start(ros::NodeHandle& nh) {
  if (config_.home.at_start) timer_ = nh.createWallTimer(ros::WallDuration(0.05), &StartupHome::goHome, this);
}

void StartupHome::goHome(const ros::WallTimerEvent&) {
  xystage_driver::Sample now{};
  if (!monitor_->latest(&now)) return;  // no sample yet
  timer_.stop();
  if (goal_seen_.load()) return;
  std::string why;
  const std::shared_ptr<PreparedTrajectory> move = config_.builder->build(homeRequest(config_.home), now.position, &why);
  if (!move) {
    ROS_ERROR("controller: not going home: %s", why.c_str());
    return;
  }
  law_->play(move);
  ROS_INFO(
      "controller: going home to (%.3f, %.3f) um from (%.3f, %.3f) um in %.3f s (param %s; launch arg "
      "home:=false stays where the loop starts)",
      config_.home.position[0] * 1e6, config_.home.position[1] * 1e6, now.position[0] * 1e6, now.position[1] * 1e6,
      move->totalSamples() * config_.sample_period, param_.c_str());
}

}  // namespace xystage_control
