#!/usr/bin/python3
"""System test of the whole stack as a user drives it (test/system/system_goals.test brings up stage.launch with
recording): every goal type from this separate client process and from the stage_client command, then the
recorder is stopped and the bag is checked: no sample gaps, and every result's metrics recomputed from
the recorded samples."""
import math
import os
import subprocess
import sys
import unittest

import roslib.packages
import rospy
from actionlib_msgs.msg import GoalStatus

from xystage_bringup import goals
from xystage_bringup.action_client import TrajectoryClient
from xystage_bringup.bagfile import read_recording
from xystage_bringup.recording import close_recording, wait_for_recorder
from xystage_bringup.report import analyse

NS = "/xystage"
C = goals.CENTRE
STAGE_CLIENT = roslib.packages.find_node("xystage_bringup", "stage_client")[0]
# (name, goal): one of every type and mode a user sends
GOALS = [
    ("step_xy", goals.step([C, C], "xy", "fb", duration=0.2)),     # first: off the 0 V end of both axes
    ("step", goals.step([15e-6, C], "x", "fb", duration=0.1)),
    ("staircase", goals.staircase([20e-6, 20e-6], 3e-9, 5, 0.02, "x", "fb")),
    ("sine_fb", goals.periodic("sine", 2.5e-6, 10.0, [C, C], "x", "fb", cycles=4, settling_cycles=1)),
    ("sine_fffb", goals.periodic("sine", 2.5e-6, 10.0, [C, C], "x", "ff+fb", cycles=4, settling_cycles=1)),
    ("sine_y", goals.periodic("sine", 2.0e-6, 5.0, [C, C], "y", "ff+fb", cycles=2, settling_cycles=1)),
    ("triangle", goals.periodic("triangle", 2.5e-6, 5.0, [C, C], "x", "ff+fb", cycles=3, settling_cycles=1,
                                harmonics=9)),
    ("circle", goals.circle(10e-6, 125.6e-6, centre=[C, C], mode="ff+fb", cycles=3, settling_cycles=1)),
]
GOAL_TIMEOUT = 120.0   # wall s, generous: lockstep runs many times faster than real time


class SystemGoalsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("system_goals_test", anonymous=True)
        cls.client = TrajectoryClient(NS + "/trajectory")
        cls.client.wait_for_server(90.0)
        cls.bag = rospy.get_param(NS + "/recorder/bag")
        wait_for_recorder(NS + "/recorder", NS + "/samples", 60.0)
        cls.outcomes = {}
        for name, goal in GOALS:
            cls.outcomes[name] = cls.client.run(goal, GOAL_TIMEOUT)
        invalid = goals.step([50e-6, C], "x", "fb")      # beyond the 41 um travel
        cls.outcomes["outside_travel"] = cls.client.run(invalid, GOAL_TIMEOUT)
        nan_goal = goals.periodic("sine", float("nan"), 1.0, [C, C], "x", "fb", cycles=1)
        cls.outcomes["nan_amplitude"] = cls.client.run(nan_goal, GOAL_TIMEOUT)
        cls.cli_ok = subprocess.run([STAGE_CLIENT, "--quiet", "sine", "--axes", "x", "--amplitude-um", "1",
                                     "--frequency", "20", "--cycles", "6", "--settling-cycles", "2", "--mode", "ff+fb"],
                                    capture_output=True, text=True, timeout=GOAL_TIMEOUT)
        cls.cli_bad = subprocess.run([STAGE_CLIENT, "--quiet", "step", "--target-um", "45", "20"],
                                     capture_output=True, text=True, timeout=GOAL_TIMEOUT)
        # stop the recorder once it has written every sample of every window, then read the bag back
        samples_end = max(r.window_last_index + 1 for _, r in cls.outcomes.values() if r is not None)
        close_recording(NS + "/recorder", cls.bag, samples_end, 180.0)
        cls.recording = read_recording(cls.bag)
        cls.analyses = {a.record.goal_id: a for a in analyse(cls.recording)}

    @classmethod
    def tearDownClass(cls):
        if os.path.exists(cls.bag):   # tens of MB per run in /tmp
            os.remove(cls.bag)

    def test_every_goal_type_succeeds(self):
        for name, _ in GOALS:
            state, result = self.outcomes[name]
            self.assertEqual(state, GoalStatus.SUCCEEDED, f"{name}: {result.error_string if result else ''}")
            self.assertEqual(result.error_code, 0, name)
            self.assertGreater(result.sample_count, 0, name)

    def test_goal_outside_travel_is_rejected_with_a_reason(self):
        state, result = self.outcomes["outside_travel"]
        self.assertIn(state, (GoalStatus.REJECTED, GoalStatus.ABORTED))
        self.assertEqual(result.error_code, result.INVALID_GOAL)
        self.assertTrue(result.error_string, "an invalid goal must say why")

    def test_nan_goal_is_rejected(self):
        state, result = self.outcomes["nan_amplitude"]
        self.assertIn(state, (GoalStatus.REJECTED, GoalStatus.ABORTED))
        self.assertEqual(result.error_code, result.INVALID_GOAL)

    def test_command_line_client_exit_codes(self):
        self.assertEqual(self.cli_ok.returncode, 0, self.cli_ok.stdout + self.cli_ok.stderr)
        self.assertIn("MTE", self.cli_ok.stdout)
        self.assertEqual(self.cli_bad.returncode, 3, self.cli_bad.stdout + self.cli_bad.stderr)   # 3: REFUSED
        self.assertTrue(self.cli_bad.stdout.startswith("REFUSED: "), self.cli_bad.stdout)

    def test_bag_holds_every_sample_without_gaps(self):
        samples = self.recording.samples
        self.assertEqual(samples.gaps, [], "the recording lost samples")
        self.assertEqual(samples.duplicates, 0)
        self.assertAlmostEqual(samples.period, 5e-5, delta=1e-12)
        first_move = min(a.record.result.trajectory_first_index for a in self.analyses.values() if a.record.succeeded)
        last_move = max(a.record.result.window_last_index for a in self.analyses.values() if a.record.succeeded)
        self.assertLessEqual(samples.first_index, first_move)
        self.assertGreaterEqual(samples.last_index, last_move)

    def test_every_recorded_goal_has_a_result(self):
        succeeded = [a for a in self.analyses.values() if a.record.succeeded]
        self.assertEqual(len(succeeded), len(GOALS) + 1)      # + the stage_client sine

    def test_result_metrics_match_the_recorded_samples(self):
        for analysis in self.analyses.values():
            if analysis.record.succeeded:
                self.assertEqual(analysis.problems, [], analysis.description)

    def test_tracking_is_in_the_paper_league(self):
        # loose bounds: a broken controller or a scaled unit (um vs m) fails them by orders of magnitude
        by_label = {a.description: a for a in self.analyses.values() if a.record.succeeded}
        fb = [a for a in by_label.values() if a.kind == "sine" and a.record.goal.mode == 1][0]
        fffb = [a for a in by_label.values() if a.kind == "sine" and a.record.goal.mode == 2
                and a.record.goal.frequency == 10.0][0]
        self.assertLess(fffb.tracking[0].mte, 0.5e-6)
        self.assertLess(fffb.tracking[0].mte, fb.tracking[0].mte, "feedforward must help at 10 Hz")
        circle = [a for a in by_label.values() if a.kind == "circle"][0]
        self.assertLess(circle.contour.max, 0.5e-6)
        step = [a for a in by_label.values() if a.kind == "step" and a.moving == [0]][0]
        self.assertTrue(math.isfinite(step.step[0].time_constant))

    def test_tf_carries_the_platform(self):
        import rosbag
        with rosbag.Bag(self.bag) as bag:
            frames = {t.child_frame_id for _, m, _ in bag.read_messages(topics=["/tf"]) for t in m.transforms}
        self.assertIn("xystage_platform", frames)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "system_goals", SystemGoalsTest, sys.argv)
