// Runs xystage_driver/DriverNodelet as a stand-alone node (same parameters, private namespace = node name).
#include <nodelet/loader.h>
#include <ros/ros.h>

int main(int argc, char** argv) {
  ros::init(argc, argv, "driver");
  nodelet::Loader loader(false);
  nodelet::M_string remappings(ros::names::getRemappings());
  nodelet::V_string my_argv(argv + 1, argv + argc);
  if (!loader.load(ros::this_node::getName(), "xystage_driver/DriverNodelet", remappings, my_argv)) {
    ROS_FATAL("could not load xystage_driver/DriverNodelet");
    return 1;
  }
  ros::AsyncSpinner spinner(2);
  spinner.start();
  ros::waitForShutdown();
  return 0;
}
