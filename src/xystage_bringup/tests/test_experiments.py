#!/usr/bin/python3
"""config/experiments.yaml, the one table of the paper's experiments: the Python suite and the C++ side
(control_bench, the gtests: xystage_control/testing/paper_experiments.h) read the same goals from it, every goal the
suite sends is labelled, and a wrong entry is refused by both with the key named. Runs under rostest
(tests/experiments_table.test)."""
import os
import subprocess
import sys
import tempfile
import unittest

import roslib.packages

from xystage_bringup import experiments, goals, paper
from xystage_msgs.msg import ControllerMode, TrajectoryGoal

CONTROL_BENCH = roslib.packages.find_node("xystage_control", "control_bench")[0]
FIELDS = ("type", "axes", "mode", "target", "step_height", "step_count", "step_dwell", "duration", "offset",
          "amplitude", "frequency", "speed", "direction", "cycles", "settling_cycles", "harmonics", "approach_time",
          "learning_passes", "learning_mode", "save_learned", "learning_gain")


def cpp_requests(path=None):
    """label -> {field: value} as control_bench --list-experiments prints them (the C++ reading)."""
    command = [CONTROL_BENCH, "--list-experiments"] + (["--experiments", path] if path else [])
    listing = subprocess.run(command, capture_output=True, text=True)
    if listing.returncode != 0:
        return listing, None
    out = {}
    for line in listing.stdout.splitlines():
        label, *pairs = line.split()
        values = dict(pair.split("=", 1) for pair in pairs)
        out[label] = {k: [float(x) for x in v.split(",")] if "," in v else float(v) for k, v in values.items()}
    return listing, out


def python_requests(path=None):
    out = {}
    for entry in experiments.load_table(path):
        for goal in [entry.goal, *entry.fallbacks]:
            out[goal.label] = goal
    return out


class ExperimentTableTest(unittest.TestCase):
    def test_cpp_and_python_read_the_same_goals_from_the_table(self):
        listing, cpp = cpp_requests()
        self.assertEqual(listing.returncode, 0, listing.stderr)
        python = python_requests()
        self.assertEqual(sorted(cpp), sorted(python))
        self.assertGreaterEqual(len(python), 16 + 5 + 10)      # 16 experiments, 5 ILC rows, 10 replacement circles
        self.assertEqual(cpp["ilc_sine_10hz_ffb"]["learning_passes"], 15.0)   # the learning fields reach C++
        for label, goal in python.items():
            for name in FIELDS:
                if "/fallback_" in label and name.startswith(("learning", "save_learned")):
                    continue   # control_bench lists the learning fields of the entry's goal only
                ours = getattr(goal, name)
                theirs = cpp[label][name]
                if isinstance(theirs, list):
                    self.assertEqual(list(ours), theirs, f"{label}.{name}")
                else:
                    self.assertEqual(float(ours), theirs, f"{label}.{name}")   # %.17g: exact

    def test_table_vi_entries_are_the_papers_sines(self):
        table = {entry.label: entry for entry in experiments.load_table()}
        sines = [e for e in table.values() if e.report == "sine" and not experiments.learns(e)]
        self.assertEqual({(e.goal.frequency, {1: "FB", 2: "FF+FB"}[e.goal.mode]) for e in sines}, set(paper.TABLE_VI))
        goal = table["table6_sine_10hz_ffb"].goal
        self.assertEqual(goal.type, TrajectoryGoal.SINE)
        self.assertEqual(goal.axes, TrajectoryGoal.AXIS_X)
        self.assertEqual(goal.mode, ControllerMode.FEEDFORWARD_FEEDBACK)
        self.assertEqual(goal.amplitude, paper.SINE_AMPLITUDE)
        self.assertEqual(goal.frequency, 10.0)
        self.assertEqual(goal.cycles - goal.settling_cycles, 5)   # measured periods

    def test_every_goal_of_the_suite_carries_a_label_of_the_table(self):
        table = experiments.report_kinds(experiments.load_table())
        plan = experiments.suite(round_trips=2, repeatability_dwell=0.05)
        for step in plan:
            for goal in [step.goal, *step.fallbacks]:
                self.assertIn(experiments.experiment_of(goal.label), table, goal.label)
        passes = [s.goal for s in plan if experiments.experiment_of(s.goal.label) == "fig23_repeatability"]
        self.assertEqual([g.label for g in passes], ["fig23_repeatability/forward_1", "fig23_repeatability/backward_1",
                                                     "fig23_repeatability/forward_2", "fig23_repeatability/backward_2"])
        forward, backward = passes[0], passes[1]
        self.assertEqual(forward.step_dwell, 0.05)
        self.assertAlmostEqual(backward.target[0], forward.target[0] + 14 * 2e-6, delta=1e-15)
        self.assertEqual(backward.step_height, -forward.step_height)
        # the template in the table is left alone by the override
        self.assertEqual(python_requests()["fig23_repeatability"].step_dwell, 0.1)
        self.assertEqual(len(passes), 4)
        self.assertEqual(len(plan), 16 - 1 + 4)   # the ILC rows are opt-in
        self.assertFalse([s for s in plan if s.goal.learning_passes])

    def test_the_ilc_rows_carry_their_learning_fields_and_run_only_when_asked(self):
        table = {entry.label: entry for entry in experiments.load_table()}
        ilc = table["ilc_sine_10hz_ffb"].goal
        self.assertEqual(ilc.learning_passes, 15)
        self.assertEqual(ilc.learning_mode, TrajectoryGoal.LEARN_FROM_ZERO)
        self.assertFalse(ilc.save_learned)
        plain = table["table6_sine_10hz_ffb"].goal
        for name in FIELDS[:-4]:   # the same experiment as the FF+FB row, learned
            self.assertEqual(getattr(ilc, name), getattr(plain, name), name)
        learning = {e.label for e in table.values() if experiments.learns(e)}
        self.assertEqual(learning, {"ilc_sine_10hz_ffb", "ilc_sine_1hz_ffb", "ilc_triangle_5hz_ffb",
                                    "ilc_circle_62um_s", "ilc_circle_126um_s"})
        also = experiments.suite(round_trips=1, learning="also")
        self.assertEqual(len(also), 16 - 1 + 2 + 5)
        only = [s.goal.label for s in experiments.suite(learning="only")]
        self.assertEqual(only, ["setup_centre", "fig21_step_hold", "ilc_sine_10hz_ffb", "ilc_sine_1hz_ffb",
                                "ilc_triangle_5hz_ffb", "ilc_circle_62um_s", "ilc_circle_126um_s"])
        with self.assertRaises(ValueError):
            experiments.suite(learning="sometimes")

    def test_a_wrong_learning_field_is_refused_by_both_readers_naming_it(self):
        directory = tempfile.mkdtemp(prefix="xystage_experiments_test_")
        path = os.path.join(directory, "bad_learning.yaml")
        with open(path, "w") as f:
            f.write("experiments:\n"
                    "  - {label: ilc_sine, reproduces: a sine, report: sine,\n"
                    "     goal: {type: sine, axes: x, mode: ff+fb, amplitude: 2.5e-6, frequency: 1.0,\n"
                    "            learning_passes: 3, learning_mode: sometimes}}\n")
        with self.assertRaises(ValueError) as python_error:
            experiments.load_table(path)
        self.assertIn(f"{path}: experiments[0] (ilc_sine).goal.learning_mode = 'sometimes' must be one of",
                      str(python_error.exception))
        listing, requests = cpp_requests(path)
        self.assertIsNone(requests)
        self.assertEqual(listing.returncode, 2)
        self.assertIn(f"{path}: experiments[0] (ilc_sine).goal.learning_mode: 'sometimes' must be one of", listing.stderr)

    def test_an_unknown_goal_field_is_refused_by_both_readers_naming_it(self):
        directory = tempfile.mkdtemp(prefix="xystage_experiments_test_")
        path = os.path.join(directory, "bad.yaml")
        with open(path, "w") as f:
            f.write("experiments:\n"
                    "  - {label: ok_step, reproduces: a step, report: step,\n"
                    "     goal: {type: step, axes: x, mode: fb, target: [1.0e-5, 0.0]}}\n"
                    "  - {label: typo_sine, reproduces: a sine, report: sine,\n"
                    "     goal: {type: sine, axes: x, mode: fb, amplitde: 2.5e-6, frequency: 1.0}}\n")
        with self.assertRaises(ValueError) as python_error:
            experiments.load_table(path)
        self.assertIn(f"{path}: experiments[1] (typo_sine).goal.amplitde: unknown goal field", str(python_error.exception))
        listing, requests = cpp_requests(path)
        self.assertIsNone(requests)
        self.assertEqual(listing.returncode, 2)
        self.assertIn(f"{path}: experiments[1] (typo_sine).goal.amplitde: unknown goal field", listing.stderr)

    def test_a_fallback_changes_only_the_fields_it_names(self):
        table = {entry.label: entry for entry in experiments.load_table()}
        entry = table["fig26_circle_251um_s"]
        first = entry.fallbacks[0]
        self.assertEqual(first.label, "fig26_circle_251um_s/fallback_1")
        self.assertEqual(first.amplitude, 7.5e-6)
        self.assertEqual(first.speed, 0.0)
        self.assertEqual(first.frequency, 4.0)
        self.assertEqual(list(first.offset), list(entry.goal.offset))
        self.assertEqual(first.cycles, entry.goal.cycles)
        self.assertEqual(goals.nominal_duration(first), entry.goal.cycles / 4.0)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "experiments_table", ExperimentTableTest, sys.argv)
