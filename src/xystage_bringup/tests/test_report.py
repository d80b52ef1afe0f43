#!/usr/bin/python3
"""stage_report on synthetic bags whose metrics are known in closed form (Given a bag / When it is reported /
Then the numbers are the analytical ones), with goals labelled as experiment_suite labels them (and a bag
without labels). Runs under rostest (tests/report_synthetic.test). Over 400 lines: one test case per table of the
report, each with its closed form beside it."""
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import roslib.packages

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import synthetic_bag as syn  # noqa: E402
from actionlib_msgs.msg import GoalStatus  # noqa: E402
from xystage_bringup import experiments, goals  # noqa: E402
from xystage_bringup.bagfile import read_recording  # noqa: E402
from xystage_bringup.export import SUMMARY_NAME, read_goal_samples, write_csv  # noqa: E402
from xystage_bringup.limits import CommandLimits  # noqa: E402
from xystage_bringup.report import analyse, classify, format_report, repeatability_of, staircase_resolved, summary  # noqa: E402

NM = 1e-9
STAGE_REPORT = roslib.packages.find_node("xystage_bringup", "stage_report")[0]   # the installed command
UM = 1e-6
X0, Y0 = 10 * UM, 20.5 * UM
TAU = 2e-3
ZETA, WN = 0.5, 2 * math.pi * 300
SINE_ERRORS = {(1.0, "fb"): 50 * NM, (10.0, "ff+fb"): 10 * NM}
CIRCLE_DELTA = 20 * NM
REP_OFFSETS = np.linspace(-30, 25, 15) * NM      # per-position mean deviation
REP_HALF_SPREAD = 12 * NM                         # +- alternating per pass
REP_COUPLING = 0.004
CROSS = 0.006
PASSES = 4
KINDS = experiments.report_kinds(experiments.load_table())   # config/experiments.yaml
LIMITS = CommandLimits((0.0, 0.0), (10.0, 10.0), 2.0e4, "test")   # as config/stage.yaml, driver.yaml
STEP_COMMAND = 4.0          # V, the first-order step's command: at no rail, changing slower than the slew limit
RAMP_SPEED = 0.4e-3         # m/s of the rail-limited step (5 um in 12.5 ms)


def labelled(goal, label, labels=True):
    """The goal with its label (as experiment_suite sends it), or none (a bag older than the label field)."""
    goal.label = label if labels else ""
    return goal


def hold(run, x, y, seconds):
    n = int(round(seconds / syn.TS))
    return run.add((np.full(n, x), np.full(n, y)), (np.full(n, x), np.full(n, y)))


def build_run(wrong_server_rmste=False, labels=True):
    """Every kind of experiment with closed-form metrics. With `labels` each goal carries the label of its
    entry in config/experiments.yaml; the Y step is labelled as the Fig. 21 set-up hold, which its content
    alone would call a step (so that the labels are seen to decide); the rejected goal has a label the table
    does not know."""
    run = syn.SyntheticRun()
    hold(run, X0, Y0, 0.01)
    # step on X, first order
    ref, pos = syn.first_order_step(X0, 5 * UM, TAU, 0.1)
    first = run.add((ref, np.full(ref.size, Y0)), (pos, np.full(ref.size, Y0)),
                    (np.full(ref.size, STEP_COMMAND), np.full(ref.size, 5.0)))
    run.add_goal(labelled(goals.step([X0 + 5 * UM, Y0], "x"), "fig21_step_5um", labels), first, first, first + ref.size - 1,
                 max_tracking_error=[5 * UM, 0.0],
                 rms_tracking_error=[float(np.sqrt(np.mean((ref - pos) ** 2))), 0.0])
    x_now = X0 + 5 * UM
    # step on Y, second order
    ref, pos = syn.second_order_step(Y0, -4 * UM, ZETA, WN, 0.05)
    first = run.add((np.full(ref.size, x_now), ref), (np.full(ref.size, x_now), pos))
    run.add_goal(labelled(goals.step([x_now, Y0 - 4 * UM], "y"), "fig21_step_hold", labels), first, first, first + ref.size - 1,
                 max_tracking_error=[0.0, 4 * UM],
                 rms_tracking_error=[0.0, float(np.sqrt(np.mean((ref - pos) ** 2)))])
    y_now = Y0 - 4 * UM
    # Table VI sines on X
    for (frequency, mode), error in SINE_ERRORS.items():
        ref, pos = syn.sine_with_error(x_now, 2.5 * UM, frequency, error, 2)
        first = run.add((ref, np.full(ref.size, y_now)), (pos, np.full(ref.size, y_now)))
        rms = error / math.sqrt(2) * (2.0 if wrong_server_rmste and frequency == 10.0 else 1.0)
        label = f"table6_sine_{frequency:g}hz_{'fb' if mode == 'fb' else 'ffb'}"
        run.add_goal(labelled(goals.periodic("sine", 2.5 * UM, frequency, [x_now, y_now], "x", mode, cycles=2),
                              label, labels), first, first, first + ref.size - 1, max_tracking_error=[error, 0.0],
                     rms_tracking_error=[rms, 0.0])
    # circle r = 10 um at 251.2 um/s (4 Hz), radial error delta cos(3 phi)
    centre = (20.5 * UM, 20.5 * UM)
    speed = 251.2 * UM
    frequency = speed / (2 * math.pi * 10 * UM)
    t = np.arange(int(round(1.0 / frequency / syn.TS))) * syn.TS
    phi = 2 * math.pi * frequency * t
    radius = 10 * UM + CIRCLE_DELTA * np.cos(3 * phi)
    rx, ry = centre[0] + 10 * UM * np.cos(phi), centre[1] + 10 * UM * np.sin(phi)
    px, py = centre[0] + radius * np.cos(phi), centre[1] + radius * np.sin(phi)
    first = run.add((rx, ry), (px, py))
    run.add_goal(labelled(goals.circle(10 * UM, speed, centre=centre, cycles=1), "fig26_circle_251um_s", labels),
                 first, first, first + t.size - 1,
                 max_tracking_error=[float(np.max(np.abs(rx - px))), float(np.max(np.abs(ry - py)))],
                 rms_tracking_error=[float(np.sqrt(np.mean((rx - px) ** 2))),
                                     float(np.sqrt(np.mean((ry - py) ** 2)))],
                 max_contour_error=CIRCLE_DELTA, rms_contour_error=CIRCLE_DELTA / math.sqrt(2))
    # repeatability: 15 positions over 28 um in 2 um steps, back and forth
    targets = 5 * UM + 2 * UM * np.arange(15)
    dwell = int(round(0.01 / syn.TS))
    for n in range(PASSES):
        order = range(15) if n % 2 == 0 else range(14, -1, -1)
        sign = 1.0 if n % 4 < 2 else -1.0          # two passes high, two low: spread +- REP_HALF_SPREAD
        ref = np.repeat(targets[list(order)], dwell)
        pos = np.repeat((targets + REP_OFFSETS + sign * REP_HALF_SPREAD)[list(order)], dwell)
        held = np.full(ref.size, Y0)
        first = run.add((ref, held), (pos, Y0 + REP_COUPLING * (pos - targets[0])))
        step = 2 * UM if n % 2 == 0 else -2 * UM
        start = targets[0] if n % 2 == 0 else targets[-1]
        errors = ref - pos
        direction = "forward" if n % 2 == 0 else "backward"
        run.add_goal(labelled(goals.staircase([start, Y0], step, 14, 0.01, "x"),
                              f"fig23_repeatability/{direction}_{n // 2 + 1}", labels), first, first, first + ref.size - 1,
                     max_tracking_error=[float(np.max(np.abs(errors))),
                                         float(np.max(np.abs(REP_COUPLING * (pos - targets[0]))))],
                     rms_tracking_error=[float(np.sqrt(np.mean(errors ** 2))),
                                         float(np.sqrt(np.mean((REP_COUPLING * (pos - targets[0])) ** 2)))])
    # 3 nm staircase with 1 nm rms sensor noise (seeded)
    rng = np.random.default_rng(7)
    levels = 20 * UM + 3 * NM * np.arange(11)
    ref = np.repeat(levels, 2000)
    pos = ref + rng.normal(0.0, 1 * NM, ref.size)
    first = run.add((ref, np.full(ref.size, Y0)), (pos, np.full(ref.size, Y0)))
    e = ref - pos
    run.add_goal(labelled(goals.staircase([20 * UM, Y0], 3 * NM, 10, 0.1, "x"), "fig20_staircase_3nm", labels),
                 first, first, first + ref.size - 1,
                 max_tracking_error=[float(np.max(np.abs(e))), 0.0],
                 rms_tracking_error=[float(np.sqrt(np.mean(e ** 2))), 0.0])
    # cross coupling: X triangle over 30 um, Y follows CROSS * x
    t = np.arange(int(round(2.0 / syn.TS))) * syn.TS
    tri = (2 / math.pi) * np.arcsin(np.sin(2 * math.pi * 1.0 * t))
    x = 20.5 * UM + 15 * UM * tri
    y = Y0 + CROSS * (x - 20.5 * UM)
    first = run.add((x, np.full(x.size, Y0)), (x, y))
    run.add_goal(labelled(goals.periodic("triangle", 15 * UM, 1.0, [20.5 * UM, Y0], "x", "fb", cycles=2),
                          "table5_cross_coupling", labels), first, first,
                 first + x.size - 1, max_tracking_error=[0.0, float(np.max(np.abs(y - Y0)))],
                 rms_tracking_error=[0.0, float(np.sqrt(np.mean((y - Y0) ** 2)))])
    # a rejected goal
    first = hold(run, 20.5 * UM, Y0, 0.01)
    rejected = labelled(goals.step([50 * UM, Y0], "x"), "stage_client_step", labels)
    run.add_goal(rejected, first, 0, 0, status=GoalStatus.REJECTED, error_code=1,
                 error_string="target[0] = 5e-05 m is outside the travel 0..4.1e-05 m", sample_count=0)
    hold(run, 20.5 * UM, Y0, 0.01)
    return run


class SyntheticBagTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.directory = tempfile.mkdtemp(prefix="xystage_report_test_")
        cls.good = os.path.join(cls.directory, "good.bag")
        build_run().write(cls.good)
        cls.recording = read_recording(cls.good)
        cls.analyses = analyse(cls.recording, KINDS, LIMITS)
        cls.by_kind = {}
        for a in cls.analyses:
            cls.by_kind.setdefault(a.kind, []).append(a)

    def test_bag_is_read_without_gaps_and_every_goal_is_segmented(self):
        self.assertEqual(self.recording.samples.gaps, [])
        self.assertEqual(len(self.analyses), 2 + 2 + 1 + PASSES + 1 + 1 + 1)
        self.assertEqual(set(self.by_kind), {"circle", "cross_coupling", "repeatability", "resolution", "setup", "sine",
                                             "step"})
        self.assertEqual(len(self.by_kind["repeatability"]), PASSES)
        # the Y step is labelled as a set-up hold; the rejected step's label is not in the table: guessed
        self.assertEqual([a.label for a in self.by_kind["step"]], ["fig21_step_5um", "stage_client_step"])
        self.assertEqual(self.by_kind["step"][0].record.status_name, "SUCCEEDED")

    def test_sine_errors_match_closed_form(self):
        for a in self.by_kind["sine"]:
            error = SINE_ERRORS[(a.record.goal.frequency, "fb" if a.record.goal.mode == 1 else "ff+fb")]
            self.assertAlmostEqual(a.tracking[0].mte / NM, error / NM, delta=1e-6)
            self.assertAlmostEqual(a.tracking[0].rmste / NM, error / math.sqrt(2) / NM, delta=1e-6)
            self.assertEqual(a.problems, [])

    def test_first_order_step_figures_match_closed_form(self):
        a = [a for a in self.by_kind["step"] if a.moving == [0] and a.window][0]
        s = a.step[0]
        self.assertAlmostEqual(s.height / UM, 5.0, delta=1e-9)
        self.assertAlmostEqual(s.time_constant / TAU, 1.0, delta=0.01)
        self.assertAlmostEqual(s.rise_time / (TAU * math.log(9)), 1.0, delta=0.01)
        self.assertAlmostEqual(s.settling_time / (TAU * math.log(50)), 1.0, delta=0.01)
        self.assertAlmostEqual(s.overshoot, 0.0, delta=1e-9)

    def test_second_order_overshoot_matches_closed_form(self):
        a = [a for a in self.by_kind["setup"] if a.moving == [1]][0]   # step figures of any step goal
        expected = math.exp(-ZETA * math.pi / math.sqrt(1 - ZETA ** 2))
        self.assertAlmostEqual(a.step[1].overshoot, expected, delta=0.002)
        self.assertLess(a.step[1].height, 0.0)

    def test_circle_contour_error_matches_radial_perturbation(self):
        a = self.by_kind["circle"][0]
        self.assertAlmostEqual(a.contour.max / NM, CIRCLE_DELTA / NM, delta=1e-3)
        self.assertAlmostEqual(a.contour.rms / NM, CIRCLE_DELTA / math.sqrt(2) / NM, delta=1e-2)

    def test_repeatability_deviation_and_coupling_match_construction(self):
        rep = repeatability_of(self.analyses)
        self.assertEqual(len(rep.points), 15)
        self.assertAlmostEqual(rep.repeatability / NM, REP_HALF_SPREAD / NM, delta=1e-3)
        self.assertAlmostEqual(rep.max_deviation / NM, np.max(np.abs(REP_OFFSETS)) / NM, delta=1e-3)
        self.assertAlmostEqual(rep.cross_coupling, REP_COUPLING, delta=1e-6)
        for point, offset in zip(rep.points, REP_OFFSETS):
            self.assertEqual(point.passes, PASSES)
            self.assertAlmostEqual(point.deviation / NM, offset / NM, delta=1e-3)

    def test_three_nanometre_staircase_is_resolved(self):
        a = self.by_kind["resolution"][0]
        self.assertEqual(len(a.levels), 11)
        self.assertTrue(staircase_resolved(a))
        increments = np.diff([level.mean for level in a.levels])
        self.assertAlmostEqual(float(np.mean(increments)) / NM, 3.0, delta=0.1)

    def test_stuck_staircase_is_not_resolved(self):
        a = self.by_kind["resolution"][0]
        a_stuck = type(a)(a.record, levels=[type(a.levels[0])(l.reference, a.levels[0].mean, 0.0, 0.0)
                                            for l in a.levels])
        self.assertFalse(staircase_resolved(a_stuck))

    def test_cross_coupling_matches_construction(self):
        a = self.by_kind["cross_coupling"][0]
        self.assertAlmostEqual(a.coupling, CROSS, delta=1e-6)

    def test_rejected_goal_is_reported_with_its_reason(self):
        rejected = [a for a in self.analyses if a.record.status == GoalStatus.REJECTED]
        self.assertEqual(len(rejected), 1)
        self.assertIn("outside the travel", rejected[0].problems[0])
        self.assertIn("Table VI", format_report(self.recording, self.analyses))

    def test_labels_decide_the_experiment_and_unknown_labels_are_guessed_and_said(self):
        by_label = {a.label: a for a in self.analyses}
        self.assertEqual(by_label["fig21_step_hold"].kind, "setup")
        self.assertEqual(classify(by_label["fig21_step_hold"].record.goal), "step")   # what content alone says
        self.assertFalse(by_label["fig23_repeatability/backward_2"].guessed)
        self.assertTrue(by_label["stage_client_step"].guessed)
        self.assertEqual(sum(a.guessed for a in self.analyses), 1)
        text = format_report(self.recording, self.analyses)
        self.assertIn("NOTE: 1 of 12 goals (0 without a label, 1 with a label config/experiments.yaml does not have)",
                      text)
        self.assertIn("table6_sine_10hz_ffb", text)
        step_table = text.split("Fig. 21")[1].split("Fig. 20")[0]
        self.assertIn("5.000", step_table)                                            # the X step only,
        self.assertNotIn("-4.000", step_table)                                        # not the 4 um Y hold

    def test_a_bag_without_labels_is_reported_by_content_and_says_so(self):
        path = os.path.join(self.directory, "unlabelled.bag")
        build_run(labels=False).write(path)
        recording = read_recording(path)
        analyses = analyse(recording, KINDS)
        self.assertTrue(all(a.guessed and a.label == "" for a in analyses))
        kinds = [a.kind for a in analyses]
        self.assertEqual(kinds.count("step"), 2 + 1)                # both steps and the rejected one: no labels
        self.assertEqual(kinds.count("repeatability"), PASSES)
        self.assertEqual(kinds.count("cross_coupling"), 1)
        self.assertEqual(kinds.count("setup"), 0)
        self.assertIn("NOTE: 12 of 12 goals (12 without a label, 0 with a label", format_report(recording, analyses))
        rep = repeatability_of(analyses)
        self.assertAlmostEqual(rep.repeatability / NM, REP_HALF_SPREAD / NM, delta=1e-3)   # same numbers

    def test_disagreeing_server_result_is_flagged(self):
        path = os.path.join(self.directory, "wrong.bag")
        build_run(wrong_server_rmste=True).write(path)
        analyses = analyse(read_recording(path), KINDS)
        flagged = [a for a in analyses if a.kind == "sine" and a.problems]
        self.assertEqual(len(flagged), 1)
        self.assertIn("RMSTE", flagged[0].problems[0])

    def test_missing_block_is_a_gap_and_spoils_its_window(self):
        run = build_run()
        run.drop_blocks = {5}                       # inside the first step's window
        path = os.path.join(self.directory, "gap.bag")
        run.write(path)
        recording = read_recording(path)
        self.assertEqual(len(recording.samples.gaps), 1)
        self.assertEqual(recording.samples.gaps[0].first_missing, 5 * syn.BLOCK)
        self.assertEqual(recording.samples.gaps[0].count, syn.BLOCK)
        step = [a for a in analyse(recording, KINDS) if a.kind == "step"][0]
        self.assertIn("missing", step.problems[0])
        report = subprocess.run([STAGE_REPORT, path, "--strict"], capture_output=True, text=True)
        self.assertEqual(report.returncode, 1, report.stderr)
        self.assertIn("sample gaps", report.stderr)

    def test_command_line_report_writes_plots_and_summary(self):
        plots = os.path.join(self.directory, "plots")
        summary_path = os.path.join(self.directory, "summary.json")
        report = subprocess.run([STAGE_REPORT, self.good, "--plots", plots, "--summary", summary_path],
                                capture_output=True, text=True)
        self.assertEqual(report.returncode, 0, report.stderr)
        # named after the figure and the experiment (the goals' labels)
        self.assertEqual(sorted(os.listdir(plots)), sorted([
            "fig20_staircase_3nm.png", "fig21_step_5um.png", "fig23_repeatability.png", "fig24a_cross_coupling.png",
            "fig25_sine_5um_fb_vs_ffb.png", "fig26_circles.png", "fig27_circle_errors.png"]))
        for name in os.listdir(plots):
            self.assertGreater(os.path.getsize(os.path.join(plots, name)), 5000, name)
        with open(summary_path) as f:
            numbers = json.load(f)
        self.assertAlmostEqual(numbers["repeatability"]["repeatability"] / NM, REP_HALF_SPREAD / NM, delta=1e-3)
        self.assertIn("0.097", report.stdout)      # the paper's Table VI value is printed beside ours
        self.assertNotIn("NOTE: 0", report.stdout)
        self.assertEqual([g["label"] for g in numbers["goals"]][:3],
                         ["fig21_step_5um", "fig21_step_hold", "table6_sine_1hz_fb"])

    def test_first_order_step_is_not_slew_limited_and_keeps_its_time_constant(self):
        a = [a for a in self.by_kind["step"] if a.moving == [0] and a.window][0]
        self.assertFalse(a.rise_limit[0].limited)
        self.assertEqual(a.rise_limit[0].at_rail, 0)
        step_table = format_report(self.recording, self.analyses).split("Fig. 21")[1].split("Fig. 20")[0]
        self.assertIn(f"{TAU*1e3:.2f}", step_table)
        self.assertNotIn("slew-limited", step_table)

    def test_step_with_the_command_on_the_rail_is_slew_limited_and_quotes_no_time_constant(self):
        run = syn.SyntheticRun()
        hold(run, X0, Y0, 0.01)
        ref, pos, command = syn.rail_limited_step(X0, 5 * UM, RAMP_SPEED, 0.1)
        first = run.add((ref, np.full(ref.size, Y0)), (pos, np.full(ref.size, Y0)), (command, np.full(ref.size, 5.0)))
        run.add_goal(labelled(goals.step([X0 + 5 * UM, Y0], "x"), "fig21_step_5um"), first, first,
                     first + ref.size - 1, max_tracking_error=[5 * UM, 0.0],
                     rms_tracking_error=[float(np.sqrt(np.mean((ref - pos) ** 2))), 0.0])
        path = os.path.join(self.directory, "ramp.bag")
        run.write(path)
        recording = read_recording(path)
        a = analyse(recording, KINDS, LIMITS)[0]
        limit = a.rise_limit[0]
        # the rise (edge to 90 %) is 0.9 x 5 um / RAMP_SPEED, every sample of it on the 10 V rail
        self.assertAlmostEqual(limit.samples * syn.TS, 0.9 * 5 * UM / RAMP_SPEED, delta=2 * syn.TS)
        self.assertEqual(limit.at_rail, limit.samples)
        self.assertTrue(limit.limited)
        self.assertIn("slew-limited (command at a rail 100 %", limit.describe())
        text = format_report(recording, [a])
        self.assertIn("slew-limited", text.split("Fig. 21")[1])
        # the figure shows the command and names the experiment
        plots = os.path.join(self.directory, "ramp_plots")
        from xystage_bringup.plots import write_plots
        self.assertEqual([os.path.basename(p) for p in write_plots([a], plots)], ["fig21_step_5um.png"])

    def test_csv_export_has_every_sample_of_each_goal_in_si_and_a_summary_per_goal(self):
        directory = os.path.join(self.directory, "csv")
        report = subprocess.run([STAGE_REPORT, self.good, "--csv", directory], capture_output=True, text=True)
        self.assertEqual(report.returncode, 0, report.stderr)
        samples = self.recording.samples
        # Given the first-order step (goal 0) When its CSV is read back Then it is the bag's samples
        step = read_goal_samples(os.path.join(directory, "00_fig21_step_5um.csv"))
        self.assertEqual(list(step), ["index", "t [s]", "reference_x [m]", "reference_y [m]", "position_x [m]",
                                      "position_y [m]", "command_x [V]", "command_y [V]", "error_x [m]",
                                      "error_y [m]", "triggers"])   # no aux inputs in this bag: none named
        result = self.analyses[0].record.result
        start, stop = samples.span(result.trajectory_first_index, result.window_last_index)
        np.testing.assert_array_equal(step["index"], samples.index[start:stop])
        np.testing.assert_allclose(step["t [s]"], np.arange(stop - start) * syn.TS, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(step["position_x [m]"], samples.position_x[start:stop])
        np.testing.assert_array_equal(step["reference_y [m]"], samples.reference_y[start:stop])
        np.testing.assert_array_equal(step["command_x [V]"], np.full(stop - start, STEP_COMMAND))
        np.testing.assert_allclose(step["error_x [m]"], samples.reference_x[start:stop] - samples.position_x[start:stop],
                                   rtol=0, atol=1e-18)
        # the analytical first-order step: position at t = tau is 63.2 % of the 5 um
        at_tau = int(round(TAU / syn.TS))
        self.assertAlmostEqual((step["position_x [m]"][at_tau] - X0) / (5 * UM), 1 - math.exp(-1), delta=1e-9)
        # a repeatability pass: the label's '/' becomes '.'
        self.assertTrue(os.path.exists(os.path.join(directory, "06_fig23_repeatability.backward_1.csv")))
        # the summary: every goal, the metrics in SI
        import csv
        with open(os.path.join(directory, SUMMARY_NAME), newline="") as f:
            rows = list(csv.DictReader(f))
        self.assertEqual(len(rows), len(self.analyses))
        by_label = {row["label"]: row for row in rows}
        sine = by_label["table6_sine_1hz_fb"]
        self.assertAlmostEqual(float(sine["mte_x [m]"]) / NM, SINE_ERRORS[(1.0, "fb")] / NM, delta=1e-6)
        self.assertAlmostEqual(float(sine["rmste_x [m]"]) / NM, SINE_ERRORS[(1.0, "fb")] / math.sqrt(2) / NM,
                               delta=1e-6)
        self.assertAlmostEqual(float(by_label["fig21_step_5um"]["time_constant [s]"]) / TAU, 1.0, delta=0.01)
        self.assertEqual(by_label["fig21_step_5um"]["slew_limited"], "no")
        self.assertAlmostEqual(float(by_label["fig26_circle_251um_s"]["contour_max [m]"]) / NM, CIRCLE_DELTA / NM,
                               delta=1e-3)
        rejected = by_label["stage_client_step"]
        self.assertEqual((rejected["status"], rejected["file"]), ("REJECTED", ""))
        self.assertIn("outside the travel", rejected["problems"])
        self.assertEqual(len([n for n in os.listdir(directory) if n.endswith(".csv")]), len(self.analyses))   # no file for the rejected goal, plus the summary

    def test_a_held_axis_on_its_rail_and_a_goal_without_window_give_no_figure(self):
        # Given an X step whose held Y sat on the 0 V rail (the server's note, NaN figures) and a sine cancelled before
        # its window (sample_count 0, NaN, the reason), When reported, Then Y has no figure but "not regulated" (no
        # disagreement flagged), and the cancelled goal counts as no figure, never as a zero error.
        nan = float("nan")
        run = syn.SyntheticRun()
        hold(run, X0, 0.0, 0.01)
        ref, pos = syn.first_order_step(X0, 5 * UM, TAU, 0.1)
        first = run.add((ref, np.zeros(ref.size)), (pos, np.full(ref.size, 20 * NM)),
                        (np.full(ref.size, STEP_COMMAND), np.zeros(ref.size)))
        note = "Y held at the 0 V rail: not regulated (at the rail in 100.0 % of the window)"
        run.add_goal(goals.step([X0 + 5 * UM, 0.0], "x"), first, first, first + ref.size - 1,
                     max_tracking_error=[5 * UM, nan], rms_tracking_error=[float(np.sqrt(np.mean((ref - pos) ** 2))), nan],
                     axis_note=["", note], saturated_fraction=[0.0, 1.0])
        first = hold(run, X0 + 5 * UM, 0.0, 0.01)
        why = "the move was stopped after 200 samples, before its metrics window opened"
        run.add_goal(goals.periodic("sine", 2.5 * UM, 10.0, [X0 + 5 * UM, 0.0], "x", "fb", cycles=2), first, 0, 0,
                     status=GoalStatus.PREEMPTED, error_code=2, error_string="preempted", sample_count=0,
                     max_tracking_error=[nan, nan], rms_tracking_error=[nan, nan], no_figure_reason=why)
        hold(run, X0 + 5 * UM, 0.0, 0.01)
        path = os.path.join(self.directory, "rail.bag")
        run.write(path)
        recording = read_recording(path)
        step, sine = analyse(recording, KINDS, LIMITS)
        self.assertEqual(step.problems, [])
        self.assertIsNone(step.tracking[1])
        self.assertEqual(step.not_regulated[1], note)
        self.assertAlmostEqual(step.tracking[0].mte, 5 * UM, delta=1 * NM)
        self.assertIsNone(sine.tracking[0])
        self.assertIsNone(sine.tracking[1])
        self.assertIn("PREEMPTED", sine.problems[0])
        text = format_report(recording, [step, sine])
        self.assertIn("Y not regulated (on its rail)", text)
        entries = summary(recording, [step, sine])["goals"]
        self.assertIsNone(entries[0]["rmste"][1])
        self.assertEqual(entries[0]["not_regulated"], ["", note])
        self.assertNotIn("mte", entries[1], "a goal without window has no figure in the summary")

    def test_skipped_indices_are_intended_and_lost_ones_are_gaps(self):
        # Given blocks 0..99, then 103..199 with skipped_before 3 (the real-time loop's wall-clock grid), then
        # 205..299 with lost_before 2 and skipped_before 3 (a drop hands its skip on), When read as a series,
        # Then the skips are intended (not gaps), a window across them is complete, and only the 2 lost are a gap.
        from xystage_msgs.msg import FaultFlags, SampleBlock
        from xystage_bringup.samples import SampleSeries

        def block(first, last, lost=0, skipped=0):
            b = SampleBlock(first_index=first, sample_period=syn.TS, count=last - first + 1, lost_before=lost,
                            skipped_before=skipped)
            n = b.count
            for name in ("reference_x", "reference_y", "position_x", "position_y", "command_x", "command_y",
                         "feedforward_x", "feedforward_y"):
                setattr(b, name, [0.0] * n)
            b.mode_x, b.mode_y = bytes(n), bytes(n)
            b.flags = [FaultFlags.SAMPLES_SKIPPED if skipped and i == 0 else 0 for i in range(n)]
            return b

        series = SampleSeries.from_blocks([block(0, 99), block(103, 199, skipped=3), block(205, 299, 2, 3)])
        self.assertEqual([(s.first, s.count) for s in series.skips], [(100, 3), (202, 3)])
        self.assertEqual(series.skipped, 6)
        self.assertEqual([(g.first_missing, g.count, g.reported_lost) for g in series.gaps], [(200, 2, 2)])
        window = series.window(50, 150)
        self.assertEqual(len(window), 101 - 3)
        self.assertAlmostEqual(window.t[-1], 100 * syn.TS, delta=1e-12)   # time is the index: wall time
        with self.assertRaisesRegex(ValueError, "2 missing"):
            series.window(150, 250)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "report_synthetic", SyntheticBagTest)
