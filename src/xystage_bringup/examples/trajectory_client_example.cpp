// Minimal C++ user of the stage: draw one 10 um circle at 62.8 um/s (1 Hz) with feedforward + feedback and
// print the contour error. Build: part of xystage_bringup (target trajectory_client_example).
// Run with the stack up:  rosrun xystage_bringup trajectory_client_example
// Exit status 0 on success, 1 when the goal was refused or failed (the reason is logged).
#include <actionlib/client/simple_action_client.h>
#include <ros/ros.h>
#include <xystage_msgs/ControllerMode.h>
#include <xystage_msgs/TrajectoryAction.h>

int main(int argc, char** argv) {
  ros::init(argc, argv, "trajectory_client_example");
  // true: spin a thread for the client's callbacks
  actionlib::SimpleActionClient<xystage_msgs::TrajectoryAction> client("/xystage/trajectory", true);
  // Up to 30 s of wall time. actionlib counts its timeout in ROS time, and the simulator in lockstep runs ROS
  // time many times faster than the wall clock: ros::Duration(30) alone can pass in 2 s.
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(30.0);
  bool connected = client.waitForServer(ros::Duration(0.1));
  while (!connected && ros::WallTime::now() < deadline && ros::ok()) {
    connected = client.waitForServer(ros::Duration(0.1));
  }
  if (!connected) {
    ROS_ERROR("no action server /xystage/trajectory (is the stack up?)");
    return 1;
  }

  xystage_msgs::TrajectoryGoal goal;  // SI units: m, m/s, Hz, s
  goal.type = xystage_msgs::TrajectoryGoal::CIRCLE;
  goal.axes = xystage_msgs::TrajectoryGoal::AXIS_XY;
  goal.mode = xystage_msgs::ControllerMode::FEEDFORWARD_FEEDBACK;
  goal.offset = {20.5e-6, 20.5e-6};  // centre of the 41 um travel
  goal.amplitude = 10e-6;            // radius
  goal.speed = 62.8e-6;              // tangential speed -> 1 Hz
  goal.cycles = 3;                   // periods in all ...
  goal.settling_cycles = 1;          // ... the first one not in the metrics

  client.sendGoal(goal, actionlib::SimpleActionClient<xystage_msgs::TrajectoryAction>::SimpleDoneCallback(),
                  actionlib::SimpleActionClient<xystage_msgs::TrajectoryAction>::SimpleActiveCallback(),
                  [](const xystage_msgs::TrajectoryFeedbackConstPtr& feedback) {
                    ROS_INFO_THROTTLE(0.5, "%.0f %% done, error %.1f nm / %.1f nm", 100.0 * feedback->progress,
                                      feedback->error[0] * 1e9, feedback->error[1] * 1e9);
                  });
  client.waitForResult();  // no timeout: the server always finishes, aborts or is preempted
  const auto result = client.getResult();
  if (client.getState() != actionlib::SimpleClientGoalState::SUCCEEDED) {
    ROS_ERROR("goal %s: %s", client.getState().toString().c_str(), result->error_string.c_str());
    return 1;
  }
  ROS_INFO("contour error: max %.2f nm, rms %.2f nm; MTE x %.2f nm, y %.2f nm", result->max_contour_error * 1e9,
           result->rms_contour_error * 1e9, result->max_tracking_error[0] * 1e9, result->max_tracking_error[1] * 1e9);
  return 0;
}
