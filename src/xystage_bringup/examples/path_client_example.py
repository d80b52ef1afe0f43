#!/usr/bin/python3
"""Minimal Python user of the PATH and RASTER goals: send a path as (t, x, y) arrays in SI units, then a short
raster, and print their metrics. Run with the stack up:  rosrun xystage_bringup path_client_example.py
Exit status 0 on success, 1 when a goal was refused or failed (the reason is printed)."""
import math
import sys
import time

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from xystage_msgs.msg import ControllerMode, TrajectoryAction, TrajectoryGoal


def run(client, goal):
    client.send_goal(goal)
    client.wait_for_result()              # the server always finishes, refuses, aborts or is preempted
    result = client.get_result()
    if client.get_state() != GoalStatus.SUCCEEDED:
        rospy.logerr("goal %s: %s", client.get_goal_status_text() or client.get_state(), result.error_string)
        sys.exit(1)
    return result


if __name__ == "__main__":
    rospy.init_node("path_client_example_py")
    # Under lockstep (/use_sim_time) ROS time is 0 until the first /clock: wait for it, so that the server timeout
    # below counts from now and not from time 0.
    while not rospy.is_shutdown() and rospy.get_rostime().is_zero():
        rospy.rostime.wallsleep(0.01)
    client = actionlib.SimpleActionClient("/xystage/trajectory", TrajectoryAction)
    # Up to 30 s of wall time: the simulator in lockstep runs ROS time many times faster than the wall clock.
    deadline = time.monotonic() + 30.0
    connected = client.wait_for_server(rospy.Duration(0.1))
    while not connected and time.monotonic() < deadline and not rospy.is_shutdown():
        connected = client.wait_for_server(rospy.Duration(0.1))
    if not connected:
        rospy.logerr("no action server /xystage/trajectory (is the stack up?)")
        sys.exit(1)

    goal = TrajectoryGoal()               # SI units: m, s, Hz
    goal.type = TrajectoryGoal.PATH
    goal.axes = TrajectoryGoal.AXIS_XY
    goal.mode = ControllerMode.FEEDFORWARD_FEEDBACK
    goal.path_time = [0.01 * k for k in range(101)]                       # 1 s, a point per 10 ms
    window = [math.sin(math.pi * t) ** 2 for t in goal.path_time]         # at rest at both ends
    goal.path_x = [18.5e-6 + 4e-6 * w * math.sin(2 * math.pi * t) for t, w in zip(goal.path_time, window)]
    goal.path_y = [18.3e-6 + 2e-6 * w * math.sin(4 * math.pi * t) for t, w in zip(goal.path_time, window)]
    result = run(client, goal)
    rospy.loginfo("path: MTE x %.2f nm, y %.2f nm; RMSTE x %.2f nm, y %.2f nm", result.max_tracking_error[0] * 1e9,
                  result.max_tracking_error[1] * 1e9, result.rms_tracking_error[0] * 1e9,
                  result.rms_tracking_error[1] * 1e9)

    raster = TrajectoryGoal()
    raster.type = TrajectoryGoal.RASTER
    raster.axes = TrajectoryGoal.AXIS_XY
    raster.mode = ControllerMode.FEEDFORWARD_FEEDBACK
    raster.raster_fast_axis = 1           # Y: no integrator, fast lines are cheap in volts
    raster.raster_line_rate = 10.0        # Hz
    raster.raster_lines = 5
    raster.raster_origin = [16e-6, 8.3e-6]
    raster.raster_size = [4e-6, 20e-6]    # 4 um slow (X) x 20 um fast (Y)
    result = run(client, raster)
    for j, (first, rms) in enumerate(zip(result.line_first_index, result.line_rms_error)):
        rospy.loginfo("line %d: trace from sample %d, RMS error %.2f nm (central 80 %%)", j, first, rms * 1e9)
