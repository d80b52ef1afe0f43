#!/usr/bin/python3
"""Minimal Python user of the stage: draw one 10 um circle at 62.8 um/s (1 Hz) with feedforward + feedback
and print the contour error. Run with the stack up:  rosrun xystage_bringup trajectory_client_example.py
Exit status 0 on success, 1 when the goal was refused or failed (the reason is printed)."""
import sys
import time

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from xystage_msgs.msg import ControllerMode, TrajectoryAction, TrajectoryGoal

if __name__ == "__main__":
    rospy.init_node("trajectory_client_example_py")
    client = actionlib.SimpleActionClient("/xystage/trajectory", TrajectoryAction)
    # Up to 30 s of wall time. actionlib counts its timeout in ROS time, and the simulator in lockstep runs
    # ROS time many times faster than the wall clock: rospy.Duration(30) alone can pass in 2 s.
    deadline = time.monotonic() + 30.0
    connected = client.wait_for_server(rospy.Duration(0.1))
    while not connected and time.monotonic() < deadline and not rospy.is_shutdown():
        connected = client.wait_for_server(rospy.Duration(0.1))
    if not connected:
        rospy.logerr("no action server /xystage/trajectory (is the stack up?)")
        sys.exit(1)

    goal = TrajectoryGoal()               # SI units: m, m/s, Hz, s
    goal.type = TrajectoryGoal.CIRCLE
    goal.axes = TrajectoryGoal.AXIS_XY
    goal.mode = ControllerMode.FEEDFORWARD_FEEDBACK
    goal.offset = [20.5e-6, 20.5e-6]      # centre of the 41 um travel
    goal.amplitude = 10e-6                # radius
    goal.speed = 62.8e-6                  # tangential speed -> 1 Hz
    goal.cycles = 3                       # periods in all ...
    goal.settling_cycles = 1              # ... the first one not in the metrics

    client.send_goal(goal, feedback_cb=lambda f: rospy.loginfo_throttle(
        0.5, "%.0f %% done, error %.1f nm / %.1f nm", 100 * f.progress, f.error[0] * 1e9, f.error[1] * 1e9))
    client.wait_for_result()              # no timeout: the server always finishes, refuses, aborts or is preempted
    result = client.get_result()
    if client.get_state() != GoalStatus.SUCCEEDED:
        rospy.logerr("goal %s: %s", client.get_goal_status_text() or client.get_state(), result.error_string)
        sys.exit(1)
    rospy.loginfo("contour error: max %.2f nm, rms %.2f nm; MTE x %.2f nm, y %.2f nm", result.max_contour_error * 1e9,
                  result.rms_contour_error * 1e9, result.max_tracking_error[0] * 1e9, result.max_tracking_error[1] * 1e9)
