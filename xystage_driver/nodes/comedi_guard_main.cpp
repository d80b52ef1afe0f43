// comedi_guard: the guard process of the comedi bring-up (comedi_guard.h). ROS only to read, once, the driver's
// configuration from the parameter server (~driver: the driver's name, default "driver" in this node's
// namespace) and its own ~timeout, ~poll_period, ~stop_wait; then the ROS-free ComediGuard runs on its own, so a
// dead master does not matter. Logs go to stderr as well (rosout may be gone with the manager).
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <exception>

#include <ros/ros.h>

#include "xystage_driver/comedi_guard.h"
#include "xystage_driver/ros/ros_params.h"
#include "xystage_params/ros/ros_param_tree.h"

namespace {
std::atomic<bool> stop_requested{false};
void onSignal(int) { stop_requested.store(true); }
}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "guard", ros::init_options::NoSigintHandler);
  ros::NodeHandle nh, pnh("~");
  struct sigaction action {};
  action.sa_handler = onSignal;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  const std::string name = ros::this_node::getName();
  auto log = [&](const std::string& line) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), line.c_str());
    ROS_WARN("%s: %s", name.c_str(), line.c_str());
  };
  try {
    const std::string driver = ros::names::resolve(pnh.param<std::string>("driver", nh.resolveName("driver")));
    xystage_driver::DriverConfig config =
        xystage_driver::loadDriverConfig(xystage_params::fetchParamTree(nh, driver), xystage_params::relativeName(nh, driver));
    if (config.backend != "comedi") {
      log("the driver's backend is '" + config.backend + "', not comedi: nothing to guard");
      return 0;
    }
    xystage_driver::GuardConfig guard;
    guard.timeout = pnh.param("timeout", guard.timeout);
    guard.poll_period = pnh.param("poll_period", guard.poll_period);
    guard.stop_wait = pnh.param("stop_wait", config.loop.stop_ramp_time + 1.5);
    guard.rest_voltage = config.loop.rest_voltage;
    xystage_driver::ComediGuard guardian(guard, config.comedi);
    std::string why;
    if (!guardian.open(&why)) {
      log("refusing to start: " + why);
      return 1;
    }
    log("guarding " + config.comedi.device_file + " through " + guardian.heartbeatFile() + " (timeout " +
        std::to_string(guard.timeout) + " s)");
    // Armed. Say so (~armed, for launch checks and tests), then leave the ROS graph: the guard listens on no port
    // (a ROS node's XML-RPC slave API would let anyone who reaches it shut the guard down), and a lost master
    // cannot touch it.
    pnh.setParam("armed", true);
    ros::shutdown();
    guardian.run(stop_requested, log);
  } catch (const std::exception& e) {
    log(std::string("refusing to start: ") + e.what());
    return 1;
  }
  return 0;
}
