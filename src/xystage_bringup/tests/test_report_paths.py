#!/usr/bin/python3
"""stage_report on PATH and RASTER goals (issue 13), from a synthetic bag whose errors are known in closed form:
a PATH with a sine error after a settling part the window leaves out, and a RASTER whose lines each carry their
own error inside the central 80 % of the trace and a much larger one outside it (so that a wrong window shows).
Runs under rostest (tests/report_synthetic.test)."""
import math
import os
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import synthetic_bag as syn  # noqa: E402
from xystage_bringup import goals  # noqa: E402
from xystage_bringup.bagfile import read_recording  # noqa: E402
from xystage_bringup.report import analyse, format_report, summary  # noqa: E402

NM, UM = 1e-9, 1e-6
X0, Y0 = 10 * UM, 12 * UM
PATH_ERROR = 7 * NM             # sine error amplitude over the PATH's window
PATH_SETTLING_ERROR = 300 * NM  # error during the settling part (not in the window)
LINE_RATE = 10.0                # Hz: trace = retrace = 1000 samples, central 80 % = samples 100..899 of the trace
LINES = 4
LINE_LENGTH = 10 * UM           # fast axis X
LINE_ERRORS = np.array([3.0, 11.0, 5.0, 2.0]) * NM      # fast-axis error amplitude per line; the worst is line 1
STRAIGHTNESS = np.array([4.0, 1.0, 6.0, 2.0]) * NM      # slow-axis error range per line over the central part
OUTSIDE_ERROR = 500 * NM        # fast and slow error outside the central part of each trace
PERIODS = 4                     # periods of the fast error within the central part


def build_run(wrong_line=None):
    """(run, path first index, raster first index). `wrong_line`: the server's line RMS doubled on that line."""
    run = syn.SyntheticRun()
    n = int(round(0.01 / syn.TS))
    run.add((np.full(n, X0), np.full(n, Y0)), (np.full(n, X0), np.full(n, Y0)))
    # PATH: 0.05 s settling with a large error, then 0.2 s with a sine error e: MTE e, RMSTE e / sqrt(2)
    settle, body = int(round(0.05 / syn.TS)), int(round(0.2 / syn.TS))
    k = np.arange(settle + body)
    reference = X0 + 2 * UM * np.sin(2 * math.pi * 5.0 * k * syn.TS)
    error = np.where(k < settle, PATH_SETTLING_ERROR, PATH_ERROR * np.sin(2 * math.pi * 50.0 * k * syn.TS))
    first = run.add((reference, np.full(k.size, Y0)), (reference - error, np.full(k.size, Y0)))
    path = goals.path([], reference.tolist(), [], axes="x", settling_time=settle * syn.TS)
    path.label = "stage_client_path"
    run.add_goal(path, first, first + settle, first + settle + body - 1,
                 max_tracking_error=[PATH_ERROR, 0.0], rms_tracking_error=[PATH_ERROR / math.sqrt(2), 0.0])
    # RASTER: X fast triangle, Y staircase; trace j = samples [2jh, (2j+1)h), retrace [(2j+1)h, (2j+2)h)
    h = int(round(0.5 / LINE_RATE / syn.TS))
    margin = int(round(0.1 * h))
    rx, ry, px, py = [], [], [], []
    for j in range(LINES):
        up = X0 + LINE_LENGTH * np.arange(h) / h
        fast_ref = np.concatenate([up, up[::-1] + LINE_LENGTH / h])
        slow_ref = np.full(2 * h, Y0 + j * 1 * UM)
        c = np.arange(2 * h) - margin                     # sample within the central part
        central = (c >= 0) & (c < h - 2 * margin)
        fast_err = np.where(central, LINE_ERRORS[j] * np.sin(2 * math.pi * PERIODS * c / (h - 2 * margin)),
                            OUTSIDE_ERROR)
        slow_err = np.where(central, STRAIGHTNESS[j] * c / (h - 2 * margin - 1), OUTSIDE_ERROR)
        rx.append(fast_ref), ry.append(slow_ref), px.append(fast_ref - fast_err), py.append(slow_ref - slow_err)
    first = run.add((np.concatenate(rx), np.concatenate(ry)), (np.concatenate(px), np.concatenate(py)))
    raster = goals.raster("x", LINE_RATE, LINES, [X0, Y0], [LINE_LENGTH, (LINES - 1) * UM])
    raster.label = "stage_client_raster"
    rms = (LINE_ERRORS / math.sqrt(2)).tolist()
    if wrong_line is not None:
        rms[wrong_line] *= 2
    total = 2 * h * LINES
    run.add_goal(raster, first, first, first + total - 1,
                 line_first_index=[first + 2 * j * h for j in range(LINES)],
                 retrace_first_index=[first + (2 * j + 1) * h for j in range(LINES)],
                 line_rms_error=rms, line_max_error=LINE_ERRORS.tolist(), line_straightness=STRAIGHTNESS.tolist(),
                 max_tracking_error=[OUTSIDE_ERROR, OUTSIDE_ERROR],
                 rms_tracking_error=[float(np.sqrt(np.mean((np.concatenate(rx) - np.concatenate(px)) ** 2))),
                                     float(np.sqrt(np.mean((np.concatenate(ry) - np.concatenate(py)) ** 2)))])
    run.add((np.full(n, X0), np.full(n, Y0)), (np.full(n, X0), np.full(n, Y0)))
    return run


class PathRasterReportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix="xystage_report_paths_")
        path = os.path.join(cls.directory, "paths.bag")
        build_run().write(path)
        cls.recording = read_recording(path)
        cls.analyses = analyse(cls.recording, {})
        cls.path, cls.raster = cls.analyses

    def test_path_and_raster_goals_are_classified_not_unknown(self):
        self.assertEqual([a.kind for a in self.analyses], ["path", "raster"])
        self.assertEqual(self.path.description, "path X 5000 samples at Ts, settling 0.05 s, FF+FB")
        self.assertIn("raster 10 x 3 um from (10, 12) um, X fast at 10 Hz, 4 lines, slow staircase", self.raster.description)

    def test_path_errors_are_over_the_window_after_the_settling_part(self):
        self.assertEqual(self.path.problems, [])
        self.assertAlmostEqual(self.path.tracking[0].mte / NM, PATH_ERROR / NM, delta=1e-3)
        self.assertAlmostEqual(self.path.tracking[0].rmste / NM, PATH_ERROR / math.sqrt(2) / NM, delta=1e-3)

    def test_raster_line_errors_are_over_the_central_80_percent_of_each_trace(self):
        self.assertEqual(self.raster.problems, [])
        self.assertEqual(len(self.raster.lines), LINES)
        for j, line in enumerate(self.raster.lines):
            self.assertAlmostEqual(line.rms / NM, LINE_ERRORS[j] / math.sqrt(2) / NM, delta=1e-6, msg=f"line {j}")
            self.assertAlmostEqual(line.max / NM, LINE_ERRORS[j] / NM, delta=1e-6, msg=f"line {j}")
            self.assertAlmostEqual(line.straightness / NM, STRAIGHTNESS[j] / NM, delta=1e-6, msg=f"line {j}")

    def test_report_prints_the_path_window_and_the_worst_raster_line(self):
        text = format_report(self.recording, self.analyses)
        path_table = text.split("PATH goals")[1].split("RASTER goals")[0]
        self.assertIn("0.050-0.250", path_table)                      # window s, after the 0.05 s settling
        self.assertIn(f"{PATH_ERROR / NM:.2f}", path_table)           # MTE x
        raster_row = text.split("RASTER goals")[1].splitlines()[-1]
        worst = LINE_ERRORS[1] / math.sqrt(2)
        # mean RMS, worst RMS, worst % of the 10 um line, worst line 1, max, straightness worst
        for cell in (f"{np.mean(LINE_ERRORS) / math.sqrt(2) / NM:.2f}", f"{worst / NM:.2f}",
                     f"{100 * worst / LINE_LENGTH:.4f}", f"{LINE_ERRORS[1] / NM:.2f}", f"{STRAIGHTNESS[2] / NM:.2f}"):
            self.assertIn(cell, raster_row)
        self.assertIn("  1  ", raster_row)
        numbers = summary(self.recording, self.analyses)["goals"][1]["lines"]
        self.assertEqual(numbers["worst_line"], 1)
        np.testing.assert_allclose(numbers["straightness"], STRAIGHTNESS, rtol=0, atol=1e-15)

    def test_raster_lines_are_plotted(self):
        from xystage_bringup.plots import write_plots
        written = write_plots(self.analyses, os.path.join(self.directory, "plots"))
        self.assertEqual([os.path.basename(p) for p in written], ["raster_xfast_10hz.png"])
        self.assertGreater(os.path.getsize(written[0]), 5000)

    def test_a_server_line_metric_that_disagrees_is_flagged_with_its_line(self):
        path = os.path.join(self.directory, "wrong.bag")
        build_run(wrong_line=2).write(path)
        raster = analyse(read_recording(path), {})[1]
        self.assertEqual(len(raster.problems), 1)
        self.assertIn("line RMS differs on 1 lines, first line 2", raster.problems[0])


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "report_paths_synthetic", PathRasterReportTest)
