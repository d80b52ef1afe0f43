// A controller that goes away while the driver runs: StageState shows CONTROLLER_LOST, the output holds (or
// ramps to rest through the open-loop hand-off) and, after ~controller_loss/shutdown_after s, the stack shuts
// down. ControllerWatch decides; this class applies its decisions to the loop and the publisher and logs them.
#pragma once

#include <string>

#include "xystage_driver/controller_watch.h"
#include "xystage_driver/driver_config.h"
#include "xystage_driver/ros/ros_sample_publisher.h"
#include "xystage_driver/sample_loop.h"

namespace xystage_driver {

class ControllerLossHandler {
 public:
  /// The ramp goes to loop.rest_voltage over loop.stop_ramp_time (controller_loss/action: ramp).
  ControllerLossHandler(const ExposureConfig& exposure, const LoopConfig& loop, const std::string& who);

  /// One wall-timer tick (a ROS thread), every kPeriod s: also the step of the rest ramp.
  void poll(SampleLoop& loop, RosSamplePublisher& publisher);

  static constexpr double kPeriod = 0.002;  ///< s

  bool lost() const { return watch_.lost(); }
  double lostSinceWall() const { return watch_.lostSinceWall(); }
  bool rampsToRest() const { return watch_.config().ramp_to_rest; }

 private:
  void logLost(const Sample& s) const;

  ControllerWatch watch_;
  std::string who_;
  bool ramp_done_ = false;
};

}  // namespace xystage_driver
