#!/usr/bin/python3
"""stage_report on the learned goals and the open-loop hysteresis row (issue 14 item 3), from a synthetic bag
whose errors are known in closed form: a 10 Hz FF+FB sine, the same sine learned (per-pass arrays in the result,
the window = the last pass, whose error the bag carries), a learned triangle, and a feedforward triangle whose
position lags the reference by a known dead band (a parallelogram loop of known width). Also metrics.loop_width
on its own. Runs under rostest (tests/report_synthetic.test)."""
import math
import os
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import synthetic_bag as syn  # noqa: E402
from xystage_bringup import metrics  # noqa: E402
from xystage_bringup.bagfile import read_recording  # noqa: E402
from xystage_bringup.report import analyse, format_report, summary  # noqa: E402
from xystage_msgs.msg import ControllerMode, TrajectoryGoal  # noqa: E402

NM, UM = 1e-9, 1e-6
X0, Y0 = 20.5 * UM, 20.5 * UM
FFB_ERROR = 16 * NM                          # FF+FB sine: error amplitude (MTE; RMSTE / sqrt 2)
PASS_RMS = [11.3, 4.0, 2.1, 1.6, 1.8]        # nm, ILC sine RMSTE per pass; best pass 4
LAST_ERROR = PASS_RMS[-1] * math.sqrt(2) * NM   # the last pass's error amplitude in the bag
TRIANGLE_PASS_RMS = [20.0, 5.0, 1.5]         # nm
TRIANGLE_ERROR = 1.5 * math.sqrt(2) * NM
DEAD_BAND = 0.8 * UM                         # hysteresis row: position = reference -+ DEAD_BAND / 2
LOOP_AMPLITUDE = 16 * UM
KINDS = {"table6_sine_10hz_ffb": "sine", "ilc_sine_10hz_ffb": "sine", "ilc_triangle_5hz_ffb": "triangle",
         "hyst_open_loop_triangle": "hysteresis"}
TOLERANCE_NM = 1e-6
# loop_width averages each branch per bin: the rising and falling samples of a bin sit up to one sample step apart
# in x, which moves the gap by up to that step (relative: step / dead band)
LOOP_WIDTH_RELATIVE = 1e-3
LOOP_WIDTH_REPORT_RELATIVE = 1e-2   # the report's row: 100 samples a bin, 3.2 nm steps on a 0.8 um band


def periodic_goal(label, shape, mode, amplitude, frequency, learning_passes=0):
    goal = TrajectoryGoal()
    goal.type, goal.axes, goal.mode = shape, TrajectoryGoal.AXIS_X, mode
    goal.offset, goal.amplitude, goal.frequency = [X0, Y0], amplitude, frequency
    goal.cycles, goal.settling_cycles, goal.harmonics = 5, 0, 9
    goal.learning_passes, goal.label = learning_passes, label
    return goal


def triangle_wave(k, period):
    phase = (k % period) / period
    return np.where(phase < 0.5, 4 * phase - 1, 3 - 4 * phase)   # -1 .. 1 .. -1


def add_periodic(run, goal, error_amplitude, samples, reference, **result_fields):
    """Samples of `goal` with X error `error_amplitude` sin(2 pi 50 Hz t) (400 samples a period: exact MTE and
    RMS over whole periods), Y held exactly; the goal and its result over all of them."""
    k = np.arange(samples)
    error = error_amplitude * np.sin(2 * math.pi * 50.0 * k * syn.TS)
    first = run.add((reference, np.full(samples, Y0)), (reference - error, np.full(samples, Y0)))
    run.add_goal(goal, first, first, first + samples - 1, max_tracking_error=[error_amplitude, 0.0],
                 rms_tracking_error=[error_amplitude / math.sqrt(2), 0.0], **result_fields)


def learning_fields(rms_nm, best, status):
    rms = [v * NM for v in rms_nm]
    return dict(learning_passes_run=len(rms), learning_best_pass=best, pass_rms_error_x=rms,
                pass_max_error_x=[v * math.sqrt(2) for v in rms], pass_rms_error_y=[0.0] * len(rms),
                pass_max_error_y=[0.0] * len(rms), pass_rolled_back=[False] * (len(rms) - 1) + [True],
                pass_learning_gain=[0.5] * len(rms), learning_status=status)


def build_run(wrong_last_pass=False):
    run = syn.SyntheticRun()
    n = 10000   # 0.5 s: 5 periods of 10 Hz
    k = np.arange(n)
    sine = X0 + 2.5 * UM * np.sin(2 * math.pi * 10.0 * k * syn.TS)
    run.add((np.full(200, X0), np.full(200, Y0)), (np.full(200, X0), np.full(200, Y0)))
    add_periodic(run, periodic_goal("table6_sine_10hz_ffb", TrajectoryGoal.SINE, ControllerMode.FEEDFORWARD_FEEDBACK,
                                    2.5 * UM, 10.0), FFB_ERROR, n, sine)
    fields = learning_fields(PASS_RMS, 4, "stopped: no improvement for 2 passes")
    if wrong_last_pass:
        fields["pass_rms_error_x"][-1] *= 2
    add_periodic(run, periodic_goal("ilc_sine_10hz_ffb", TrajectoryGoal.SINE, ControllerMode.FEEDFORWARD_FEEDBACK,
                                    2.5 * UM, 10.0, 5), LAST_ERROR, n, sine, **fields)
    triangle = X0 + 2.5 * UM * triangle_wave(k, 4000)   # 5 Hz
    add_periodic(run, periodic_goal("ilc_triangle_5hz_ffb", TrajectoryGoal.TRIANGLE,
                                    ControllerMode.FEEDFORWARD_FEEDBACK, 2.5 * UM, 5.0, 3), TRIANGLE_ERROR, n, triangle,
                 **learning_fields(TRIANGLE_PASS_RMS, 3, "max passes reached"))
    # open loop: position = reference - DEAD_BAND / 2 rising, + DEAD_BAND / 2 falling
    m = 40000
    reference = X0 + LOOP_AMPLITUDE * triangle_wave(np.arange(m), 20000)
    rising = np.concatenate([[True], np.diff(reference) > 0])
    position = reference + np.where(rising, -DEAD_BAND / 2, DEAD_BAND / 2)
    first = run.add((reference, np.full(m, Y0)), (position, np.full(m, Y0)))
    goal = periodic_goal("hyst_open_loop_triangle", TrajectoryGoal.TRIANGLE, ControllerMode.FEEDFORWARD,
                         LOOP_AMPLITUDE, 1.0)
    run.add_goal(goal, first, first, first + m - 1, max_tracking_error=[DEAD_BAND / 2, 0.0],
                 rms_tracking_error=[DEAD_BAND / 2, 0.0])
    run.add((np.full(200, X0), np.full(200, Y0)), (np.full(200, X0), np.full(200, Y0)))
    return run


class LoopWidthCases:
    """metrics.loop_width on loops of known width (run with the report's cases: one rostest class)."""

    def test_a_parallelogram_loop_has_the_width_of_its_dead_band_over_the_output_range(self):
        x = triangle_wave(np.arange(200000), 100000)
        rising = np.concatenate([[True], np.diff(x) > 0])
        d = 0.1
        y = x + np.where(rising, -d / 2, d / 2)
        expected = d / float(np.ptp(y))   # ~ d / (2 + d)
        self.assertAlmostEqual(metrics.loop_width(x, y), expected, delta=LOOP_WIDTH_RELATIVE * expected)
        self.assertAlmostEqual(expected, d / (2 + d), delta=1e-4)

    def test_a_loop_free_response_has_zero_width_and_a_still_input_gives_zero(self):
        x = triangle_wave(np.arange(200000), 100000)
        self.assertAlmostEqual(metrics.loop_width(x, 3 * x + 1), 0.0, delta=LOOP_WIDTH_RELATIVE * 0.1)
        self.assertEqual(metrics.loop_width(np.ones(100), np.arange(100.0)), 0.0)

    def test_a_lagging_sine_loop_has_the_width_of_its_phase(self):
        # y = sin(t - phi) against x = sin t: at x = 0 the branches are sin(+-phi) apart, over a range of 2
        t = np.linspace(0, 4 * math.pi, 200001)
        phi = 0.2
        width = metrics.loop_width(np.sin(t), np.sin(t - phi), bins=400)
        self.assertAlmostEqual(width, math.sin(phi), delta=LOOP_WIDTH_RELATIVE * math.sin(phi))


class LearningReportTest(LoopWidthCases, unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix="xystage_report_learning_")
        path = os.path.join(cls.directory, "learning.bag")
        build_run().write(path)
        cls.recording = read_recording(path)
        cls.analyses = analyse(cls.recording, KINDS)
        cls.text = format_report(cls.recording, cls.analyses)

    def test_every_goal_agrees_with_its_result_and_the_last_pass_with_the_bag(self):
        for a in self.analyses:
            self.assertEqual(a.problems, [], a.label)
        ilc = self.analyses[1]
        self.assertAlmostEqual(ilc.tracking[0].rmste / NM, PASS_RMS[-1], delta=TOLERANCE_NM)

    def test_table_vi_has_an_ilc_row_beside_ff_fb(self):
        table = self.text.split("Table VI")[1].split("\n\n")[0]
        ffb = [line for line in table.splitlines() if "FF+FB" in line and line.startswith("10")]
        ilc = [line for line in table.splitlines() if " ILC " in line and line.startswith("10")]
        self.assertEqual(len(ffb), 1, table)
        self.assertEqual(len(ilc), 1, table)
        self.assertIn(f"{FFB_ERROR / UM:.4f}", ffb[0])                 # MTE um
        self.assertIn(f"{LAST_ERROR / UM:.4f}", ilc[0])
        cut = 100 * (1 - LAST_ERROR / FFB_ERROR)
        self.assertIn(f"10 Hz: ILC cuts MTE by {cut:.0f} % and RMSTE by {cut:.0f} % against FF+FB", self.text)

    def test_the_error_per_pass_is_printed_with_the_best_pass_and_the_bag_last_pass(self):
        section = self.text.split("ILC ilc_sine_10hz_ffb: error per pass")[1].split("\n\n")[0]
        lines = section.splitlines()   # rest of the heading, status, header, rule, rows
        rows = [line.split() for line in lines[4:]]
        self.assertEqual([r[0] for r in rows], ["1", "2", "3", "4", "5", "bag"])
        self.assertEqual([float(r[2]) for r in rows[:5]], PASS_RMS)        # RMSTE x per pass
        self.assertIn("best", lines[4 + 3])
        self.assertIn("rolled back", lines[4 + 4])
        self.assertEqual(float(rows[5][2]), PASS_RMS[-1])                  # recomputed from the bag
        self.assertIn("best pass 4 of 5", section)

    def test_the_triangle_table_has_ilc_and_the_range_fraction(self):
        table = self.text.split("Eq. 42: triangle tracking")[1].split("\n\n")[0]
        row = [line for line in table.splitlines() if line.startswith("ilc_triangle_5hz_ffb")][0]
        self.assertIn("ILC", row)
        self.assertIn(f"{100 * TRIANGLE_ERROR / math.sqrt(2) / (5 * UM):.3f}", row)   # RMSTE % of 5 um p-p

    def test_the_hysteresis_row_prints_the_loop_width_of_the_feedforward_triangle(self):
        expected = DEAD_BAND / (2 * LOOP_AMPLITUDE + DEAD_BAND)
        loop = self.analyses[3]
        self.assertAlmostEqual(loop.loop_width, expected, delta=LOOP_WIDTH_REPORT_RELATIVE * expected)
        row = self.text.split("Open-loop hysteresis")[1].split("\n\n")[0].splitlines()[-1]
        self.assertIn(f"{100 * loop.loop_width:.2f}", row)
        self.assertIn("FF", row)

    def test_summary_carries_the_passes_and_the_loop_width(self):
        goals = summary(self.recording, self.analyses)["goals"]
        self.assertEqual(goals[1]["learning"]["best_pass"], 4)
        np.testing.assert_allclose([p[0] for p in goals[1]["learning"]["pass_rmste"]], np.array(PASS_RMS) * NM,
                                   rtol=0, atol=1e-18)
        self.assertNotIn("learning", goals[0])
        self.assertEqual(goals[3]["loop_width"], self.analyses[3].loop_width)

    def test_the_passes_are_plotted_and_ilc_is_a_curve_of_the_sine_figure(self):
        from xystage_bringup.plots import write_plots
        written = [os.path.basename(p) for p in write_plots(self.analyses, os.path.join(self.directory, "plots"))]
        self.assertIn("ilc_sine_10hz_ffb_passes.png", written)
        self.assertIn("ilc_triangle_5hz_ffb_passes.png", written)
        self.assertIn("fig25_sine_5um_fb_vs_ffb.png", written)
        self.assertIn("triangle_5um_5hz_ilc.png", written)

    def test_a_last_pass_array_that_disagrees_with_the_bag_is_flagged(self):
        path = os.path.join(self.directory, "wrong.bag")
        build_run(wrong_last_pass=True).write(path)
        ilc = analyse(read_recording(path), KINDS)[1]
        self.assertEqual(len(ilc.problems), 1, ilc.problems)
        self.assertIn("X last pass RMSTE: recomputed 1.80 nm, pass_*_error 3.60 nm", ilc.problems[0])


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "report_learning_synthetic", LearningReportTest)
