// A user's node handing the stage a path as the standard trajectory_msgs/JointTrajectory (joints xystage_x_joint,
// xystage_y_joint, positions in m, time_from_start) in a PATH goal, and printing the metrics. Run with the stack up:
//   rosrun xystage_bringup path_client_example
#include <cmath>

#include <actionlib/client/simple_action_client.h>
#include <ros/ros.h>
#include <trajectory_msgs/JointTrajectory.h>
#include <xystage_msgs/ControllerMode.h>
#include <xystage_msgs/TrajectoryAction.h>

int main(int argc, char** argv) {
  ros::init(argc, argv, "path_client_example");
  ros::NodeHandle node;
  ros::Time::waitForValid();  // under lockstep (/use_sim_time) the clock is 0 until the first /clock
  actionlib::SimpleActionClient<xystage_msgs::TrajectoryAction> client("/xystage/trajectory", true);
  // Up to 30 s of wall time: the simulator in lockstep runs ROS time many times faster than the wall clock.
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(30.0);
  bool connected = client.waitForServer(ros::Duration(0.1));
  while (!connected && ros::WallTime::now() < deadline && ros::ok()) {
    connected = client.waitForServer(ros::Duration(0.1));
  }
  if (!connected) {
    ROS_ERROR("no action server /xystage/trajectory (is the stack up?)");
    return 1;
  }

  // A 1 s figure of eight about (18.5, 18.3) um, 4 um x 2 um, one point per 10 ms, at rest at both ends; the
  // server interpolates it to the 20 kHz loop with a clamped cubic spline.
  trajectory_msgs::JointTrajectory path;
  path.joint_names = {"xystage_x_joint", "xystage_y_joint"};
  for (int k = 0; k <= 100; ++k) {
    const double t = 0.01 * k, window = std::pow(std::sin(M_PI * t), 2);
    trajectory_msgs::JointTrajectoryPoint p;
    p.positions = {18.5e-6 + 4e-6 * window * std::sin(2 * M_PI * t), 18.3e-6 + 2e-6 * window * std::sin(4 * M_PI * t)};
    p.time_from_start = ros::Duration(t);
    path.points.push_back(p);
  }
  xystage_msgs::TrajectoryGoal goal;
  goal.type = xystage_msgs::TrajectoryGoal::PATH;
  goal.axes = xystage_msgs::TrajectoryGoal::AXIS_XY;
  goal.mode = xystage_msgs::ControllerMode::FEEDFORWARD_FEEDBACK;
  goal.joint_trajectory = path;

  client.sendGoal(goal);
  client.waitForResult();
  const auto result = client.getResult();
  if (client.getState() != actionlib::SimpleClientGoalState::SUCCEEDED) {
    ROS_ERROR("goal %s: %s", client.getState().toString().c_str(), result->error_string.c_str());
    return 1;
  }
  ROS_INFO("path: MTE x %.2f nm, y %.2f nm; RMSTE x %.2f nm, y %.2f nm over %.3f..%.3f s", result->max_tracking_error[0] * 1e9,
           result->max_tracking_error[1] * 1e9, result->rms_tracking_error[0] * 1e9,
           result->rms_tracking_error[1] * 1e9, result->window_start, result->window_end);
  return 0;
}
