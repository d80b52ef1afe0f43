#!/usr/bin/python3
"""System test of hysteresis compensation through ROS (test/system/hysteresis_compensation.test): the controller was
started with stage.launch's hysteresis_file argument; an open-loop FEEDFORWARD triangle on X at 0.5 Hz over 32 um
(the experiment suite's hyst_open_loop_triangle goal at the rate the fixture was identified at) must leave a loop of
position against reference below 1 % of the range. The samples of the result's metrics window are taken from the
published sample blocks (contiguous: a gap fails the test), the loop width with this file's own arithmetic."""
import sys
import threading
import time
import unittest

import actionlib
import numpy as np
import rospy
from xystage_msgs.msg import ControllerMode, SampleBlock, TrajectoryAction, TrajectoryGoal, TrajectoryResult
from loop_arithmetic import loop_width  # this folder: the tests' own arithmetic

NS = "/xystage"
FREQUENCY = 0.5           # Hz, the fixture's identification rate
MAX_LOOP_WIDTH = 0.01     # the bar; measured 0.31 % here, about 15 % without the model
MIN_RANGE = 30e-6         # m: the 32 um p-p goal moved (a stage that did not move has no loop either)
GOAL_TIMEOUT = 90.0       # s wall


class HysteresisCompensationTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("hysteresis_compensation_test", anonymous=True)
        cls.blocks, cls.lock = [], threading.Lock()

        def keep(block):
            with cls.lock:
                cls.blocks.append((block.first_index, np.asarray(block.reference_x), np.asarray(block.position_x)))
        cls.subscriber = rospy.Subscriber(NS + "/samples", SampleBlock, keep, queue_size=100000)
        client = actionlib.SimpleActionClient(NS + "/trajectory", TrajectoryAction)
        if not client.wait_for_server(rospy.Duration(60.0)):
            raise AssertionError("no trajectory action server")
        goal = TrajectoryGoal(type=TrajectoryGoal.TRIANGLE, axes=TrajectoryGoal.AXIS_X,
                              mode=ControllerMode.FEEDFORWARD)
        goal.offset = [18.6e-6, 18.3e-6]
        goal.amplitude = 16e-6
        goal.frequency = FREQUENCY
        goal.cycles = 2
        goal.settling_cycles = 1
        goal.harmonics = 9
        client.send_goal(goal)
        if not client.wait_for_result(rospy.Duration(GOAL_TIMEOUT)):
            raise AssertionError("no result within %.0f s" % GOAL_TIMEOUT)
        cls.result = client.get_result()
        # the window's last block may still be on its way (wall time: a lockstep loop that pauses while idle stops
        # ROS time, and the driver publishes the last block when it pauses)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and not cls.covered():
            time.sleep(0.1)

    @classmethod
    def covered(cls):
        with cls.lock:
            return any(first + ref.size > cls.result.window_last_index for first, ref, _ in cls.blocks)

    def test_the_controller_took_the_file_from_the_launch_argument(self):
        path = rospy.get_param(NS + "/controller/feedforward/hysteresis_file")
        self.assertTrue(path.endswith("test/system/fixtures/hysteresis_x_0p5hz.yaml"), path)

    def test_the_compensated_open_loop_triangle_leaves_a_loop_below_one_percent(self):
        r = self.result
        self.assertEqual(r.error_code, TrajectoryResult.SUCCESS, r.error_string)
        first, last = r.window_first_index, r.window_last_index
        with self.lock:
            blocks = sorted(self.blocks, key=lambda b: b[0])
        index = np.concatenate([np.arange(b[0], b[0] + b[1].size) for b in blocks])
        ref, pos = np.concatenate([b[1] for b in blocks]), np.concatenate([b[2] for b in blocks])
        inside = (index >= first) & (index <= last)
        self.assertEqual(int(inside.sum()), last - first + 1, "samples of the window missing from the topic")
        self.assertTrue(np.all(np.diff(index[inside]) == 1), "a gap in the window")
        ref, pos = ref[inside], pos[inside]
        self.assertGreater(np.ptp(pos), MIN_RANGE)
        width = loop_width(ref, pos)
        print(f"loop width of the compensated 0.5 Hz FF triangle: {100 * width:.3f} % of {1e6 * np.ptp(pos):.2f} um "
              f"(MTE {1e9 * np.abs(ref - pos).max():.0f} nm)")
        self.assertLess(width, MAX_LOOP_WIDTH)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "hysteresis_compensation", HysteresisCompensationTest, sys.argv)
