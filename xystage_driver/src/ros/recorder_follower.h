// Lockstep with a recorder: the loop runs at most recorder_gate.max_lead of loop time ahead of what the
// recorder reports written (`recorder/written_end`, RecordingGate); a recorder that exits leaves no publisher
// and the loop runs free again.
#pragma once

#include <memory>
#include <string>

#include <ros/node_handle.h>
#include <ros/subscriber.h>
#include <ros/wall_timer.h>

#include "xystage_driver/driver_config.h"
#include "xystage_driver/recording_gate.h"
#include "xystage_driver/sample_loop.h"

namespace xystage_driver {

class RecorderFollower {
 public:
  /// Attaches a RecordingGate to `loop` and follows `recorder/written_end` in nh's namespace.
  RecorderFollower(ros::NodeHandle& nh, const RecorderFollowing& config, double sample_period, SampleLoop& loop,
                   const std::string& who);

 private:
  std::shared_ptr<RecordingGate> gate_;  // the recorder's progress, read by the pacer
  ros::Subscriber written_end_sub_;
  ros::WallTimer gone_timer_;
};

}  // namespace xystage_driver
