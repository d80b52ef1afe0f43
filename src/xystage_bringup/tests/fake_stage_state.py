#!/usr/bin/python3
"""Test stand-in for the driver's decimated outputs: publishes <ns>/state and <ns>/joint_states of a
10 um circle at 4 Hz whose measured position lags the reference, for ~goal_duration s (0: forever; then
idle, resting where the goal ended) (ONLY for viz tests and screenshots
without the driver; the real stack never starts it)."""
import math

import rospy
from sensor_msgs.msg import JointState
from xystage_msgs.msg import StageState

if __name__ == "__main__":
    rospy.init_node("fake_stage_state")
    rate_hz = float(rospy.get_param("~rate", 200.0))
    radius = float(rospy.get_param("~radius", 10e-6))
    frequency = float(rospy.get_param("~frequency", 4.0))
    lag = float(rospy.get_param("~lag", 1e-4))             # s, how far the measurement trails
    goal_duration = float(rospy.get_param("~goal_duration", 0.0))   # s the goal lasts, then idle; 0 = forever
    state_pub = rospy.Publisher("state", StageState, queue_size=10)
    joint_pub = rospy.Publisher("joint_states", JointState, queue_size=10)
    centre = 20.5e-6
    k = 0
    rate = rospy.Rate(rate_hz)
    while not rospy.is_shutdown():
        idle = goal_duration > 0 and k / rate_hz >= goal_duration
        t = min(k / rate_hz, goal_duration) if idle else k / rate_hz   # idle: the stage rests where the goal ended
        phi, phi_lag = 2 * math.pi * frequency * t, 2 * math.pi * frequency * (t - lag)
        state = StageState()
        state.header.stamp = rospy.Time.now()
        state.header.frame_id = "xystage_base"
        state.sample_index = k * 100
        state.sample_period = 5e-5
        state.reference = [centre + radius * math.cos(phi), centre + radius * math.sin(phi)]
        state.position = [centre + 0.998 * radius * math.cos(phi_lag), centre + 0.998 * radius * math.sin(phi_lag)]
        state.error = [r - p for r, p in zip(state.reference, state.position)]
        state.mode = [2, 2]
        state.active_goal = "" if idle else "fake-circle"
        state_pub.publish(state)
        joints = JointState()
        joints.header.stamp = state.header.stamp
        joints.name = ["xystage_x_joint", "xystage_y_joint"]
        joints.position = list(state.position)
        joint_pub.publish(joints)
        k += 1
        rate.sleep()
