#include "controller_loss_handler.h"

#include <cmath>
#include <cstdio>

#include <ros/console.h>
#include <ros/init.h>
#include <ros/wall_timer.h>


namespace xystage_driver {

namespace {
ControllerLossConfig lossConfig(const ExposureConfig& e, const LoopConfig& loop) {
  ControllerLossConfig c;
  c.ramp_to_rest = e.controller_loss_action == "ramp";
  c.ramp_time = loop.stop_ramp_time;
  c.rest_voltage = loop.rest_voltage;
  c.shutdown_after = e.controller_loss_shutdown_after;
  return c;
}
}  // namespace

ControllerLossHandler::ControllerLossHandler(const ExposureConfig& exposure, const LoopConfig& loop,
                                             const std::string& who)
    : watch_(lossConfig(exposure, loop)), who_(who) {}

void ControllerLossHandler::poll(SampleLoop& loop, RosSamplePublisher& publisher) {
  if (!loop.running()) return;
  const Sample s = loop.latestSample();
  const double wall = ros::WallTime::now().toSec();
  const ControllerLossConfig& c = watch_.config();
  switch (watch_.poll(loop.controllerAttached(), wall, s.time, s.command)) {
    case ControllerWatch::Event::kLost:
      publisher.setStateFlags(fault::kControllerLost);
      logLost(s);
      // The ramp is a function of loop time: a lockstep loop that pauses while idle runs it.
      if (c.ramp_to_rest) loop.requestSamples(static_cast<std::uint64_t>(std::ceil(c.ramp_time / loop.samplePeriod())) + 1);
      break;
    case ControllerWatch::Event::kReturned:
      publisher.setStateFlags(0);
      ROS_INFO_NAMED(who_, "%s: a control law is attached again", who_.c_str());
      break;
    case ControllerWatch::Event::kShutdown:
      ROS_FATAL_NAMED(who_,
                      "%s: no control law attached for %.1f s (~controller_loss/shutdown_after): shutting the "
                      "stack down",
                      who_.c_str(), c.shutdown_after);
      std::fprintf(stderr, "%s: no control law attached for %.1f s: shutting the stack down\n", who_.c_str(),
                   c.shutdown_after);
      ros::requestShutdown();  // the manager process ends; stage.launch marks it required
      break;
    case ControllerWatch::Event::kNone:
      break;
  }
  // The driver's own command, through the open-loop hand-off (the loop follows commands newer than the detach).
  if (watch_.lost() && c.ramp_to_rest && !ramp_done_) {
    std::string why;
    loop.setVoltageCommand(watch_.rampCommand(s.time), &why);
    ramp_done_ = watch_.rampDone(s.time);
  }
  if (!watch_.lost()) ramp_done_ = false;
}

void ControllerLossHandler::logLost(const Sample& s) const {
  const ControllerLossConfig& c = watch_.config();
  char then[96] = "";
  if (c.shutdown_after > 0.0) {
    std::snprintf(then, sizeof then, "; the stack shuts down in %.1f s unless a controller attaches", c.shutdown_after);
  }
  ROS_ERROR_NAMED(who_,
                  "%s: the control law detached while the driver runs (controller unloaded?); output %s from "
                  "%.3f / %.3f V%s",
                  who_.c_str(), c.ramp_to_rest ? "ramps to rest" : "held", s.command[0], s.command[1], then);
}

}  // namespace xystage_driver
