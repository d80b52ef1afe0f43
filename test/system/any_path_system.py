#!/usr/bin/python3
"""System test of the PATH and RASTER goals (test/system/any_path.test): sent through the action from this process, then
the recorder is stopped and the bag read back. The results' errors are recomputed here from the recorded samples
(own arithmetic, numpy), the played reference is checked against the user's samples and the raster's rectangle,
and refusals name the field and the sample index."""
import math
import os
import unittest

import numpy as np
import rospy
from actionlib_msgs.msg import GoalStatus
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from xystage_msgs.msg import TrajectoryResult

from xystage_bringup import goals
from xystage_bringup.action_client import TrajectoryClient
from xystage_bringup.bagfile import read_recording
from xystage_bringup.recording import close_recording, wait_for_recorder

NS = "/xystage"
TS = 5e-5
GOAL_TIMEOUT = 120.0      # wall s
SAME_NUMBER = 1e-12       # m: the server's metrics and ours from the same samples
KNOT_EXACT = 1e-15        # m: the spline passes through the user's samples (values ~2e-5 m)
LINE_FRACTION = 0.8       # central part of each trace in the raster's per-line metrics


def figure8():
    times = [0.01 * k for k in range(101)]
    window = [math.sin(math.pi * t) ** 2 for t in times]
    xs = [18.5e-6 + 4e-6 * w * math.sin(2 * math.pi * t) for t, w in zip(times, window)]
    ys = [18.3e-6 + 2e-6 * w * math.sin(4 * math.pi * t) for t, w in zip(times, window)]
    return times, xs, ys


RASTER = dict(fast_axis="y", line_rate=10.0, lines=5, origin=[16e-6, 8.3e-6], size=[4e-6, 20e-6])


class AnyPathTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("any_path_test", anonymous=True)
        cls.client = TrajectoryClient(NS + "/trajectory")
        cls.client.wait_for_server(90.0)
        cls.bag = rospy.get_param(NS + "/recorder/bag")
        wait_for_recorder(NS + "/recorder", NS + "/samples", 60.0)
        cls.path = goals.path(*figure8(), axes="xy", mode="ff+fb")
        cls.path_outcome = cls.client.run(cls.path, GOAL_TIMEOUT)
        cls.raster = goals.raster(**RASTER, mode="ff+fb")
        cls.raster_outcome = cls.client.run(cls.raster, GOAL_TIMEOUT)
        times, xs, ys = figure8()
        bad = list(times)
        bad[37] = bad[36]
        cls.refusals = {
            "time": cls.client.run(goals.path(bad, xs, ys), GOAL_TIMEOUT),
            "nan": cls.client.run(goals.path(times, xs[:50] + [float("nan")] + xs[51:], ys), GOAL_TIMEOUT),
            "travel": cls.client.run(goals.path([], [20e-6] * 300 + [42e-6] + [20e-6] * 99, [], axes="x"),
                                     GOAL_TIMEOUT),
            "raster_x_10hz": cls.client.run(goals.raster("x", 10.0, 4, [8.5e-6, 8.3e-6], [20e-6, 20e-6]),
                                            GOAL_TIMEOUT),
        }
        joint = goals.path([], [], [], axes="xy")
        joint.joint_trajectory = JointTrajectory(joint_names=["xystage_x_joint", "elbow"], points=[
            JointTrajectoryPoint(positions=[18e-6, 18e-6], time_from_start=rospy.Duration(0.0)),
            JointTrajectoryPoint(positions=[19e-6, 18e-6], time_from_start=rospy.Duration(0.1))])
        cls.refusals["joint_name"] = cls.client.run(joint, GOAL_TIMEOUT)
        end = max(r.window_last_index for _, r in (cls.path_outcome, cls.raster_outcome)) + 1
        end = max(end, max(cls.raster_outcome[1].retrace_first_index) + 1000)
        close_recording(NS + "/recorder", cls.bag, end, 180.0)
        cls.samples = read_recording(cls.bag).samples

    @classmethod
    def tearDownClass(cls):
        if os.path.exists(cls.bag):
            os.remove(cls.bag)

    def window(self, first, last):
        w = self.samples.window(first, last)
        self.assertEqual(len(w), last - first + 1, "every sample of the window is in the bag")
        return w

    def test_path_succeeds_and_its_metrics_are_those_of_the_recorded_samples(self):
        state, r = self.path_outcome
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string if r else "")
        w = self.window(r.window_first_index, r.window_last_index)
        error = w.reference - w.position
        for axis in (0, 1):
            self.assertAlmostEqual(np.max(np.abs(error[axis])), r.max_tracking_error[axis], delta=SAME_NUMBER)
            self.assertAlmostEqual(math.sqrt(np.mean(error[axis] ** 2)), r.rms_tracking_error[axis],
                                   delta=SAME_NUMBER)
        # A 4 um figure of eight in 1 s with FF+FB: tracked to tens of nm (every effect on in the simulator).
        self.assertLess(r.max_tracking_error[0], 100e-9)
        self.assertLess(r.max_tracking_error[1], 100e-9)
        # The window is the path (settling 0): it starts at the path's first sample and lasts its 1 s.
        self.assertAlmostEqual((r.window_last_index - r.window_first_index) * TS, 1.0, delta=TS / 2)

    def test_path_reference_passes_through_every_user_sample(self):
        _, r = self.path_outcome
        w = self.window(r.window_first_index, r.window_last_index)
        times, xs, ys = figure8()
        for t, x, y in zip(times, xs, ys):
            k = int(round(t / TS))
            self.assertAlmostEqual(w.reference[0][k], x, delta=KNOT_EXACT)
            self.assertAlmostEqual(w.reference[1][k], y, delta=KNOT_EXACT)

    def test_raster_lines_start_where_the_result_says_and_their_metrics_are_recomputed(self):
        state, r = self.raster_outcome
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string if r else "")
        lines = RASTER["lines"]
        self.assertEqual(len(r.line_first_index), lines)
        self.assertEqual(len(r.retrace_first_index), lines)
        trace = int(round(0.5 / RASTER["line_rate"] / TS))
        margin = int(round(0.5 * (1 - LINE_FRACTION) * trace))
        fast, slow = 1, 0
        length = RASTER["size"][fast]
        for j in range(lines):
            with self.subTest(line=j):
                first, retrace = r.line_first_index[j], r.retrace_first_index[j]
                self.assertEqual(retrace - first, trace)
                tips = self.window(first, retrace)
                self.assertAlmostEqual(tips.reference[fast][0], RASTER["origin"][fast], delta=1e-12)
                self.assertAlmostEqual(tips.reference[fast][-1], RASTER["origin"][fast] + length, delta=1e-12)
                level = RASTER["origin"][slow] + j * RASTER["size"][slow] / (lines - 1)
                self.assertAlmostEqual(tips.reference[slow][trace // 2], level, delta=1e-15)
                w = self.window(first + margin, first + trace - margin - 1)
                e = w.reference[fast] - w.position[fast]
                self.assertAlmostEqual(math.sqrt(np.mean(e ** 2)), r.line_rms_error[j], delta=SAME_NUMBER)
                self.assertAlmostEqual(np.max(np.abs(e)), r.line_max_error[j], delta=SAME_NUMBER)
                s = w.reference[slow] - w.position[slow]
                self.assertAlmostEqual(np.max(s) - np.min(s), r.line_straightness[j], delta=SAME_NUMBER)
                # The bar: trace RMS below 0.5 % of the line length over the linear part.
                self.assertLess(r.line_rms_error[j], 0.005 * length)

    def assert_refused(self, name, *parts):
        state, r = self.refusals[name]
        self.assertIn(state, (GoalStatus.REJECTED, GoalStatus.ABORTED), name)
        self.assertEqual(r.error_code, TrajectoryResult.INVALID_GOAL, name)
        for part in parts:
            self.assertIn(part, r.error_string, name)

    def test_bad_paths_are_refused_naming_the_field_and_the_sample(self):
        self.assert_refused("time", "path_time[37]", "sample 37", "strictly increase")
        self.assert_refused("nan", "path_x[50] (sample 50) is not a finite number")
        self.assert_refused("travel", "path_x", "sample 300", "travel")
        self.assert_refused("raster_x_10hz", "on x the fastest line rate for a 20 um line", "Hz")
        self.assert_refused("joint_name", "joint_trajectory.joint_names[1] = 'elbow'")


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "any_path", AnyPathTest)
