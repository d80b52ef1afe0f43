#!/usr/bin/python3
"""System test of the IDENTIFY goal (test/system/identify_goals.test brings up stage.launch in lockstep,
recording): open-loop excitations on X and Y and one closed-loop one go through the action, then the bag is read
back and checked with this file's own arithmetic, not the server's code: the voltages written to the amplifier
are bias + the excitation sample-exact (the square wave by its formula; the multisine and PRBS by what they must
be: periodic bit for bit, zero-mean about the bias, bounded by the amplitude, in-band / two-level), the other axis's
command stayed at its bias, and an invalid goal is refused naming its field."""
import os
import sys
import unittest

import numpy as np
import rospy
from actionlib_msgs.msg import GoalStatus

from xystage_bringup import goals, identify
from xystage_bringup.action_client import TrajectoryClient
from xystage_bringup.bagfile import read_recording
from xystage_bringup.recording import close_recording, wait_for_recorder
from xystage_bringup.report import analyse

NS = "/xystage"
TS = 5e-5
FEEDFORWARD = 3
EXACT = 0.0            # V: the written command is the prepared double, not an approximation of it
MEAN_TOLERANCE = 1e-9  # V: the mean of a zero-mean period about the bias, after summing 2000 doubles
REST = 0.05            # s at the working point before the excitation (the goal's duration)
OUT_OF_BAND = 1e-12    # fraction of a multisine period's energy allowed outside [band_min, band_max]
GOALS = [
    # name, goal: a 0.5 V square on X (each edge 1 V, what the driver's slew limit passes), Y held at 4 V
    ("square_x", goals.identify("x", "square", 0.5, (5.0, 4.0), (50.0, 2000.0), 0.02, cycles=4, settling_cycles=1, rest=REST)),
    ("multisine_y", goals.identify("y", "multisine", 2.0, (3.0, 5.0), (10.0, 2000.0), 0.1, cycles=3,
                                   settling_cycles=1, rest=REST)),
    ("prbs_x", goals.identify("x", "prbs", 0.4, (6.0, 5.0), (10.0, 2000.0), 0.05, cycles=3, settling_cycles=1,
                              seed=3, rest=REST)),
    ("closed_x", goals.identify("x", "multisine", 0.2e-6, band=(10.0, 500.0), period=0.1, cycles=3,
                                settling_cycles=1, mode="fb", offset=(18e-6, 18e-6), rest=REST)),
]
GOAL_TIMEOUT = 120.0


class IdentifyGoalsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("identify_goals_test", anonymous=True)
        cls.client = TrajectoryClient(NS + "/trajectory")
        cls.client.wait_for_server(90.0)
        cls.bag = rospy.get_param(NS + "/recorder/bag")
        wait_for_recorder(NS + "/recorder", NS + "/samples", 60.0)
        cls.outcomes = {name: cls.client.run(goal, GOAL_TIMEOUT) for name, goal in GOALS}
        over = goals.identify("x", "multisine", 1.0, (9.5, 5.0), (10.0, 2000.0), 0.1, cycles=2)
        cls.outcomes["over_range"] = cls.client.run(over, GOAL_TIMEOUT)
        both = goals.identify("xy", "multisine", 1.0, (5.0, 5.0), (10.0, 2000.0), 0.1, cycles=2)
        cls.outcomes["two_axes"] = cls.client.run(both, GOAL_TIMEOUT)
        samples_end = max(r.window_last_index + 1 for _, r in cls.outcomes.values() if r is not None)
        close_recording(NS + "/recorder", cls.bag, samples_end, 180.0)
        cls.recording = read_recording(cls.bag)

    @classmethod
    def tearDownClass(cls):
        if os.path.exists(cls.bag):
            os.remove(cls.bag)

    def excitation(self, name):
        """(goal, excited axis, SampleWindow of the excitation, SampleWindow of the rest before it)."""
        goal = dict(GOALS)[name]
        state, result = self.outcomes[name]
        self.assertEqual(state, GoalStatus.SUCCEEDED, f"{name}: {result.error_string if result else ''}")
        first, last = identify.excitation_span(goal, result, TS)
        rest = int(round(goal.duration / TS))
        return (goal, 0 if goal.axes == 1 else 1, self.recording.samples.window(first, last),
                self.recording.samples.window(first - rest, first - 1))

    def assert_other_axis_at_bias(self, goal, axis, window, rest):
        other = 1 - axis
        for part in (window, rest):
            np.testing.assert_allclose(part.command[other], goal.bias[other], rtol=0, atol=EXACT)
        samples = self.recording.samples
        start, stop = samples.span(int(window.index[0]), int(window.index[-1]))
        for modes in (samples.mode_x[start:stop], samples.mode_y[start:stop]):
            self.assertTrue(np.all(modes == FEEDFORWARD), "both axes in open loop during the excitation")
        np.testing.assert_allclose(rest.command[axis], goal.bias[axis], rtol=0, atol=EXACT,
                                   err_msg="the rest before the excitation sits at the bias")

    def test_square_wave_is_written_sample_exact(self):
        goal, axis, window, rest = self.excitation("square_x")
        n = int(round(goal.excitation_period / TS))
        one = np.where(np.arange(n) < n // 2, goal.excitation_amplitude, -goal.excitation_amplitude)
        expected = goal.bias[axis] + np.tile(one, goal.cycles)
        self.assertEqual(len(window), goal.cycles * n)
        np.testing.assert_allclose(window.command[axis], expected, rtol=0, atol=EXACT)
        self.assert_other_axis_at_bias(goal, axis, window, rest)

    def test_multisine_is_periodic_zero_mean_bounded_and_in_band(self):
        goal, axis, window, rest = self.excitation("multisine_y")
        n = int(round(goal.excitation_period / TS))
        u = window.command[axis]
        self.assertEqual(len(u), goal.cycles * n)
        periods = u.reshape(goal.cycles, n)
        for p in range(1, goal.cycles):
            np.testing.assert_array_equal(periods[p], periods[0], err_msg=f"period {p} differs from period 0")
        e = periods[0] - goal.bias[axis]
        self.assertLess(abs(e.mean()), MEAN_TOLERANCE)
        self.assertAlmostEqual(np.abs(e).max(), goal.excitation_amplitude, delta=1e-9)
        spectrum = np.abs(np.fft.rfft(e)) ** 2
        f = np.arange(spectrum.size) / goal.excitation_period
        outside = spectrum[(f < goal.band_min * (1 - 1e-9)) | (f > goal.band_max * (1 + 1e-9))].sum()
        self.assertLess(outside, OUT_OF_BAND * spectrum.sum())
        self.assert_other_axis_at_bias(goal, axis, window, rest)

    def test_prbs_takes_two_levels_and_repeats(self):
        goal, axis, window, rest = self.excitation("prbs_x")
        n = int(round(goal.excitation_period / TS))
        periods = window.command[axis].reshape(goal.cycles, n)
        for p in range(1, goal.cycles):
            np.testing.assert_array_equal(periods[p], periods[0])
        self.assertEqual(len(np.unique(periods[0])), 2, "a binary sequence")
        self.assertLessEqual(np.abs(periods[0] - goal.bias[axis]).max(), goal.excitation_amplitude + 1e-12)
        self.assert_other_axis_at_bias(goal, axis, window, rest)

    def test_closed_loop_reference_is_offset_plus_excitation_and_other_axis_is_regulated(self):
        goal, axis, window, _ = self.excitation("closed_x")
        n = int(round(goal.excitation_period / TS))
        r = window.reference[axis].reshape(goal.cycles, n)
        np.testing.assert_array_equal(r[1], r[0])
        self.assertLess(abs((r[0] - goal.offset[axis]).mean()), 1e-15)
        self.assertAlmostEqual(np.abs(r[0] - goal.offset[axis]).max(), goal.excitation_amplitude, delta=1e-15)
        # the other axis holds its reference in closed loop: its command moves (regulation), its reference not
        self.assertEqual(np.ptp(window.reference[1]), 0.0)
        self.assertGreater(np.ptp(window.command[1]), 0.0)

    def test_invalid_goals_are_refused_naming_the_field(self):
        for name, field in (("over_range", "bias[0] +- excitation_amplitude"), ("two_axes", "axes")):
            state, result = self.outcomes[name]
            self.assertIn(state, (GoalStatus.REJECTED, GoalStatus.ABORTED), name)
            self.assertEqual(result.error_code, result.INVALID_GOAL, name)
            self.assertIn(field, result.error_string, name)

    def test_bag_is_complete_and_server_metrics_match_the_samples(self):
        self.assertEqual(self.recording.samples.gaps, [])
        for analysis in analyse(self.recording):
            if analysis.record.succeeded:
                self.assertEqual(analysis.problems, [], analysis.description)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "identify_goals", IdentifyGoalsTest, sys.argv)
