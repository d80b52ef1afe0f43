#!/usr/bin/python3
"""Tests of stage_identify's core (xystage_bringup.identify) without a stack: the run plan and its goals, and the
run files written from a synthetic sample series whose every value is known: the CSV holds exactly the played
excitation's samples (transient periods first, nothing of the rest before them), the YAML the fit's keys."""
import math
import os
import shutil
import sys
import tempfile
import unittest

import numpy as np
import yaml
from xystage_msgs.msg import SampleBlock, TrajectoryResult

from xystage_bringup import goals, identify
from xystage_bringup.samples import SampleSeries

TS = 5e-5
PERIOD = 0.01      # s: 200 samples
N = 200


def series(first, count, u, y, r):
    """A SampleSeries of `count` samples from loop index `first`; u, y, r: functions of the index, per axis."""
    blocks = []
    for start in range(first, first + count, 100):
        b = SampleBlock()
        b.first_index, b.sample_period, b.count = start, TS, min(100, first + count - start)
        idx = range(start, start + b.count)
        b.command_x, b.command_y = [u(k)[0] for k in idx], [u(k)[1] for k in idx]
        b.position_x, b.position_y = [y(k)[0] for k in idx], [y(k)[1] for k in idx]
        b.reference_x, b.reference_y = [r(k)[0] for k in idx], [r(k)[1] for k in idx]
        b.feedforward_x = b.feedforward_y = [0.0] * b.count
        b.mode_x = b.mode_y = bytes([3] * b.count)
        b.flags = [0] * b.count
        blocks.append(b)
    return SampleSeries.from_blocks(blocks)


class IdentifyFilesTest(unittest.TestCase):
    def setUp(self):
        self.out = tempfile.mkdtemp(prefix="identify_files_")

    def tearDown(self):
        shutil.rmtree(self.out, ignore_errors=True)

    def test_plan_has_one_run_per_axis_and_amplitude(self):
        runs = identify.plan(["x", "y"], [1.0, 2.5], identify.ExcitationSettings())
        self.assertEqual([r.name for r in runs], ["x_multisine_1V", "x_multisine_2p5V", "y_multisine_1V",
                                                   "y_multisine_2p5V"])
        goal = runs[1].goal
        self.assertEqual(goal.type, goals.TYPES["identify"])
        self.assertEqual(goal.axes, goals.AXES["x"])
        self.assertEqual(goal.mode, goals.MODES["ff"])
        self.assertEqual(goal.excitation_amplitude, 2.5)
        self.assertEqual((goal.band_min, goal.band_max, goal.excitation_period), (1.0, 2000.0, 1.0))
        self.assertEqual((goal.cycles, goal.settling_cycles), (5, 1))
        with self.assertRaisesRegex(ValueError, "axes"):
            identify.plan(["z"], [1.0], identify.ExcitationSettings())
        with self.assertRaisesRegex(ValueError, "amplitudes"):
            identify.plan(["x"], [0.0], identify.ExcitationSettings())

    def run_files(self, mode):
        goal = goals.identify("y", "square", 0.5, (4.0, 6.0), (100.0, 2000.0), PERIOD, cycles=3, settling_cycles=1,
                              mode=mode)
        first = 1000          # the excitation's first loop index; the rest and approach before it
        def u(k):
            return (4.0, 6.0 + (0.5 if (k - first) % N < N // 2 else -0.5) if k >= first else 6.0)
        def y(k):
            return (1e-6 + 1e-12 * k, 2e-5 + 3e-9 * math.sin(k))
        def r(k):
            return (1.5e-5, 1.6e-5 + 1e-9 * (k % 7))
        samples = series(first - 400, 400 + 3 * N + 300, u, y, r)
        result = TrajectoryResult()
        result.window_first_index = first + N          # the measured periods: after one transient period
        result.window_last_index = first + 3 * N - 1
        paths = identify.write_run(self.out, "y_square", goal, result, samples)
        return goal, first, u, y, r, paths, result, samples

    def test_open_loop_run_file_is_the_played_excitation(self):
        goal, first, u, y, _, paths, _, _ = self.run_files("ff")
        data = identify.read_run_csv(paths[0])
        self.assertEqual(list(data), ["index", "u_x", "u_y", "y_x", "y_y"])
        np.testing.assert_array_equal(data["index"], np.arange(first, first + 3 * N))
        for column, value in (("u_x", lambda k: u(k)[0]), ("u_y", lambda k: u(k)[1]), ("y_x", lambda k: y(k)[0]),
                              ("y_y", lambda k: y(k)[1])):
            np.testing.assert_array_equal(data[column], [value(k) for k in range(first, first + 3 * N)],
                                          err_msg=column)
        with open(paths[1]) as f:
            run = yaml.safe_load(f)
        self.assertEqual(run, {"excited_axis": "y", "loop": "open", "amplitude": 0.5, "bias": [4.0, 6.0],
                               "excitation": {"kind": "square", "sample_period": TS, "amplitude": 0.5,
                                              "f_min": 100.0, "f_max": 2000.0, "period": PERIOD, "periods": 3,
                                              "transient_periods": 1, "crest_factor": 0.0, "seed": 1}})

    def test_closed_loop_run_file_adds_the_references(self):
        _, first, _, _, r, paths, _, _ = self.run_files("fb")
        data = identify.read_run_csv(paths[0])
        self.assertEqual(list(data)[-2:], ["r_x", "r_y"])
        np.testing.assert_array_equal(data["r_y"], [r(k)[1] for k in range(first, first + 3 * N)])
        with open(paths[1]) as f:
            self.assertEqual(yaml.safe_load(f)["loop"], "closed")

    def test_a_window_that_is_not_the_goals_periods_is_refused(self):
        goal, _, _, _, _, _, result, samples = self.run_files("ff")
        result.window_last_index -= 1
        with self.assertRaisesRegex(ValueError, "cycles x period"):
            identify.write_run(self.out, "bad", goal, result, samples)

    def test_the_fit_takes_the_largest_amplitude_of_each_axis(self):
        runs = identify.plan(["x", "y"], [1.0, 4.0, 2.0], identify.ExcitationSettings())
        for run in runs:
            run.files = ["a.csv", "a.yaml"]
        runs[1].files = []   # x at 4 V failed
        self.assertEqual(identify.pick_for_fit(runs, "x").amplitude, 2.0)
        self.assertEqual(identify.pick_for_fit(runs, "y").amplitude, 4.0)

    def test_the_hysteresis_triangles_are_never_the_plant_fits_run(self):
        amplitude = identify.triangle_amplitude(5.0)
        self.assertEqual(amplitude, 5.0)   # 0 .. 10 V
        self.assertEqual(identify.triangle_amplitude(7.0), 3.0)
        with self.assertRaisesRegex(ValueError, "no room"):
            identify.triangle_amplitude(10.0)
        runs = (identify.plan(["x"], [1.0, 2.0], identify.ExcitationSettings()) +
                identify.plan(["x"], [amplitude], identify.hysteresis_settings(5.0)))
        for run in runs:
            run.files = ["a.csv", "a.yaml"]
        self.assertEqual(runs[-1].name, "x_triangle_5V")
        self.assertEqual(runs[-1].goal.excitation_period, 10.0)
        self.assertEqual(identify.pick_for_fit(runs, "x", "multisine").amplitude, 2.0)
        self.assertEqual(identify.pick_for_fit(runs, "x").name, "x_triangle_5V")   # any kind: the largest


if __name__ == "__main__":
    import rosunit
    rosunit.unitrun("xystage_bringup", "identify_files", IdentifyFilesTest, sys.argv)
