// The driver's time on ROS: what loop time 0 is in ROS time, and how often /clock advances.
// Lockstep: loop time is sim time (the driver publishes /clock, so every node follows it with use_sim_time).
// Real time: the wall clock at start-up is loop time 0 and there is no /clock.
#pragma once

#include <cstdint>
#include <string>

#include <ros/time.h>

#include "xystage_driver/loop_config.h"

namespace xystage_driver {

class DriverClock {
 public:
  /// Decides origin and /clock decimation for `loop` (clock_period: s between /clock messages in lockstep);
  /// warns, naming `who`, when lockstep runs without use_sim_time. Call after ros::init (reads ros::Time).
  DriverClock(const LoopConfig& loop, double clock_period, const std::string& who);

  /// ROS time of loop time 0.
  ros::Time origin() const { return origin_; }
  /// Every n-th sample advances /clock; 0 = no /clock.
  std::uint32_t decimation() const { return decimation_; }

 private:
  ros::Time origin_;
  std::uint32_t decimation_ = 0;
};

}  // namespace xystage_driver
