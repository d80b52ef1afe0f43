#!/usr/bin/python3
"""System test of iterative learning control (test/system/learning.test), with its own actionlib client: a 10 Hz 5 um p-p
FF+FB sine learned over 5 passes (the error falls; the result's last pass is recomputed here from the recorded
samples with numpy), the correction saved in this run's directory and played once at the learned level, a cancel
during pass 2 (PREEMPTED with the one pass before it, its correction still saved), and learning goals the controller refuses before anything
moves."""
import math
import os
import shutil
import unittest

import actionlib
import numpy as np
import rospy
from actionlib_msgs.msg import GoalStatus
from xystage_msgs.msg import ControllerMode, TrajectoryAction, TrajectoryGoal, TrajectoryResult

from xystage_bringup.bagfile import read_recording
from xystage_bringup.recording import close_recording, wait_for_recorder

NS = "/xystage"
GOAL_TIMEOUT = 120.0   # wall s
SAME_NUMBER = 1e-12    # m: the server's metrics and ours from the same samples
LEARNED_FACTOR = 3.0   # the last of 5 passes' RMS error at least this much below the first's (measured: ~6x)
PLAYED_LEVEL = 1.5     # the saved correction played once: within this factor of the last learned pass's RMS error
PASSES = 5
FIRST_PASS_SPREAD = 0.25   # relative: two first passes of the same goal from different starts


def sine(passes=PASSES, mode=TrajectoryGoal.LEARN_FROM_ZERO, save=True, frequency=10.0, gain=0.0,
         controller=ControllerMode.FEEDFORWARD_FEEDBACK):
    """X: 20.5 um +- 2.5 um at `frequency`, 5 periods of which 2 settle (0.5 s a pass at 10 Hz)."""
    g = TrajectoryGoal(type=TrajectoryGoal.SINE, axes=TrajectoryGoal.AXIS_X, mode=controller)
    g.offset = [20.5e-6, 20.5e-6]
    g.amplitude = 2.5e-6
    g.frequency = frequency
    g.cycles = 5
    g.settling_cycles = 2
    g.learning_passes = passes
    g.learning_mode = mode
    g.save_learned = save
    g.learning_gain = gain
    return g


class LearningTest(unittest.TestCase):
    @classmethod
    def run_goal(cls, goal, on_feedback=None):
        cls.client.send_goal(goal, feedback_cb=on_feedback)
        if not cls.client.wait_for_result(rospy.Duration(GOAL_TIMEOUT)):
            raise AssertionError("no result within %.0f s" % GOAL_TIMEOUT)
        return cls.client.get_state(), cls.client.get_result()

    @classmethod
    def setUpClass(cls):
        rospy.init_node("learning_test", anonymous=True)
        cls.directory = rospy.get_param(NS + "/controller/learning/directory")
        cls.max_passes = rospy.get_param(NS + "/controller/learning/max_passes")
        cls.client = actionlib.SimpleActionClient(NS + "/trajectory", TrajectoryAction)
        if not cls.client.wait_for_server(rospy.Duration(90.0)):
            raise AssertionError("no trajectory action server")
        cls.bag = rospy.get_param(NS + "/recorder/bag")
        wait_for_recorder(NS + "/recorder", NS + "/samples", 60.0)
        cls.feedback = []
        cls.learned = cls.run_goal(sine(), cls.feedback.append)
        cls.played = cls.run_goal(sine(mode=TrajectoryGoal.LEARN_PLAY_SAVED, passes=0, save=False))

        def cancel_in_pass_2(f):
            if f.learning_pass == 2 and f.progress > 0.3 and not cls.cancelled:
                cls.cancelled = f
                cls.client.cancel_goal()
        cls.cancelled = None
        cls.cancel = cls.run_goal(sine(save=True), cancel_in_pass_2)
        cls.refused = {
            "gain": cls.run_goal(sine(gain=1.5)),
            "feedback": cls.run_goal(sine(controller=ControllerMode.FEEDBACK)),
            "too_many": cls.run_goal(sine(passes=cls.max_passes + 1)),
            "nothing_saved": cls.run_goal(sine(mode=TrajectoryGoal.LEARN_PLAY_SAVED, frequency=11.0)),
        }
        close_recording(NS + "/recorder", cls.bag, cls.learned[1].window_last_index + 1, 180.0)
        cls.samples = read_recording(cls.bag).samples

    @classmethod
    def tearDownClass(cls):
        if os.path.exists(cls.bag):
            os.remove(cls.bag)
        shutil.rmtree(cls.directory, ignore_errors=True)

    def test_five_passes_reduce_the_error_and_the_last_pass_is_the_recorded_one(self):
        state, r = self.learned
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string)
        self.assertEqual(r.learning_passes_run, PASSES, r.learning_status)
        self.assertEqual(len(r.pass_rms_error_x), PASSES)
        first, last = r.pass_rms_error_x[0], r.pass_rms_error_x[-1]
        self.assertLess(last * LEARNED_FACTOR, first, "RMS error per pass (nm): %s" %
                        [round(e * 1e9, 3) for e in r.pass_rms_error_x])
        # The result's metrics are the last pass's, taken over its window of the recorded samples.
        self.assertEqual(r.rms_tracking_error[0], last)
        self.assertEqual(r.max_tracking_error[0], r.pass_max_error_x[-1])
        w = self.samples.window(r.window_first_index, r.window_last_index)
        self.assertEqual(len(w), r.window_last_index - r.window_first_index + 1, "every sample of the window is in "
                         "the bag")
        e = w.reference[0] - w.position[0]
        self.assertAlmostEqual(math.sqrt(np.mean(e ** 2)), last, delta=SAME_NUMBER)
        self.assertAlmostEqual(np.max(np.abs(e)), r.pass_max_error_x[-1], delta=SAME_NUMBER)
        # The window is one pass's 3 measured periods (0.3 s of 20 kHz samples).
        self.assertEqual(r.sample_count, 6000)

    def test_feedback_names_the_pass_and_the_previous_pass_errors(self):
        _, r = self.learned
        passes = sorted({f.learning_pass for f in self.feedback})
        self.assertEqual(passes, list(range(1, PASSES + 1)))
        during_3 = [f for f in self.feedback if f.learning_pass == 3 and f.progress < 1.0]
        self.assertTrue(during_3)
        self.assertEqual(during_3[-1].pass_rms_error[0], r.pass_rms_error_x[1])

    def test_the_best_correction_is_saved_under_the_goal_key(self):
        _, r = self.learned
        self.assertRegex(r.learning_key, "^[0-9a-f]{16}$")
        for ext in (".yaml", ".bin"):
            self.assertTrue(os.path.isfile(os.path.join(self.directory, r.learning_key + ext)), r.learning_status)
        self.assertEqual(r.learning_file, os.path.join(self.directory, r.learning_key + ".yaml"))
        self.assertIn("saved", r.learning_status)

    def test_playing_the_saved_correction_starts_at_the_learned_level(self):
        state, r = self.played
        _, learned = self.learned
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string)
        self.assertEqual(r.learning_key, learned.learning_key)
        self.assertEqual(r.learning_passes_run, 1)
        best = min(learned.pass_rms_error_x)
        self.assertLess(r.rms_tracking_error[0], PLAYED_LEVEL * best,
                        "played %.3f nm, learned best %.3f nm, first pass %.3f nm" %
                        (r.rms_tracking_error[0] * 1e9, best * 1e9, learned.pass_rms_error_x[0] * 1e9))

    def test_cancel_during_pass_2_ends_preempted_with_the_first_pass(self):
        state, r = self.cancel
        self.assertIsNotNone(self.cancelled, "no feedback of pass 2 came")
        self.assertEqual(state, GoalStatus.PREEMPTED, r.error_string)
        self.assertEqual(r.error_code, TrajectoryResult.PREEMPTED)
        self.assertEqual(r.learning_passes_run, 1)
        self.assertEqual(len(r.pass_rms_error_x), 1)
        self.assertIn("saved pass 1's correction", r.learning_status, "the best so far is saved when asked")
        # The same goal from zero: its first pass is near the first pass of the learned run (another start, another
        # hysteresis state).
        self.assertAlmostEqual(r.pass_rms_error_x[0], self.learned[1].pass_rms_error_x[0],
                               delta=FIRST_PASS_SPREAD * self.learned[1].pass_rms_error_x[0])

    def assert_refused(self, name, *parts):
        state, r = self.refused[name]
        self.assertEqual(state, GoalStatus.ABORTED, name)
        self.assertEqual(r.error_code, TrajectoryResult.INVALID_GOAL, name)
        for part in parts:
            self.assertIn(part, r.error_string, name)
        self.assertEqual(r.sample_count, 0, name + ": nothing moved")

    def test_impossible_learning_goals_are_refused_before_moving(self):
        self.assert_refused("gain", "learning_gain", "must be in (0, 1]")
        self.assert_refused("feedback", "FEEDBACK plays no feedforward")
        self.assert_refused("too_many", "learning_passes %d exceeds learning/max_passes %d" %
                            (self.max_passes + 1, self.max_passes))
        self.assert_refused("nothing_saved", "no usable learned correction", "key ", self.directory)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "learning", LearningTest)
