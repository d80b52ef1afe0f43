#include "driver_clock.h"

#include <cmath>

#include <ros/console.h>

namespace xystage_driver {

DriverClock::DriverClock(const LoopConfig& loop, double clock_period, const std::string& who) {
  const bool lockstep = loop.pacing == Pacing::kLockstep;
  decimation_ = lockstep ? static_cast<std::uint32_t>(std::round(clock_period / loop.sample_period)) : 0;
  origin_ = lockstep ? ros::Time(0, 0) : ros::Time::now();
  if (lockstep && !ros::Time::isSimTime()) {
    ROS_WARN_NAMED(who,
                   "%s: lockstep pacing publishes /clock, but use_sim_time is false: other nodes will not follow "
                   "the simulated time (set /use_sim_time true)",
                   who.c_str());
  }
}

}  // namespace xystage_driver
