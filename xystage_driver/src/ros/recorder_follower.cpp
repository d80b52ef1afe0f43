#include "recorder_follower.h"

#include <cmath>
#include <cstdint>

#include <ros/console.h>
#include <std_msgs/UInt64.h>

#include "xystage_driver/loop_timing.h"

namespace xystage_driver {

RecorderFollower::RecorderFollower(ros::NodeHandle& nh, const RecorderFollowing& config, double sample_period,
                                   SampleLoop& loop, const std::string& who) {
  const auto lead = static_cast<std::uint64_t>(std::llround(config.max_lead / sample_period));
  gate_ = std::make_shared<RecordingGate>(lead, static_cast<std::int64_t>(std::llround(config.stall_timeout * 1e9)));
  loop.followRecording(gate_);
  written_end_sub_ = nh.subscribe<std_msgs::UInt64>(
      "recorder/written_end", 10,
      [gate = gate_](const std_msgs::UInt64::ConstPtr& m) { gate->recorded(m->data, monotonicNanoseconds()); });
  // A recorder that exits (record stopped, crashed) leaves no publisher: run free again.
  gone_timer_ = nh.createWallTimer(ros::WallDuration(0.2), [this](const ros::WallTimerEvent&) {
    if (written_end_sub_.getNumPublishers() == 0) gate_->recorderGone();
  });
  ROS_INFO_NAMED(who, "%s: lockstep loop runs at most %g s of loop time ahead of %s (lockstep_recorder/max_lead)",
                 who.c_str(), config.max_lead, nh.resolveName("recorder/written_end").c_str());
}

}  // namespace xystage_driver
