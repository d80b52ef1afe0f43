#!/usr/bin/python3
"""Unit test of stage_client without a stack (tests/stage_client_args.test): the command line (global options
anywhere, units, usage errors), the exit codes, and the result text (REFUSED, axes that did not move)."""
import math
import os
import shlex
import socket
import subprocess
import sys
import time
import unittest

import roslib.packages
from actionlib_msgs.msg import GoalStatus
from xystage_msgs.msg import TrajectoryFeedback, TrajectoryResult

from xystage_bringup import client_args, client_goals, goals
from xystage_bringup.action_client import (EXIT_ABORTED, EXIT_OK, EXIT_PREEMPTED, EXIT_REFUSED, EXIT_UNREACHABLE,
                                           exit_code, format_feedback, format_result)
from xystage_bringup.stage_tools import parse_assignments

STAGE_CLIENT = roslib.packages.find_node("xystage_bringup", "stage_client")[0]
SI_TOLERANCE = 1e-18   # m, unit conversion is a multiplication


def parse(line):
    args = client_args.build_parser().parse_args(shlex.split(line))
    if args.kind in client_args.GOAL_KINDS:
        client_args.resolve_lengths(args)
    return args


class CommandLineTest(unittest.TestCase):
    def test_global_options_count_before_and_after_the_command(self):
        before = parse("--ns other --timeout 4 --quiet circle --radius-um 10 --speed-um 62.8")
        after = parse("circle --radius-um 10 --quiet --speed-um 62.8 --ns other --timeout 4")
        for args in (before, after):
            self.assertEqual(args.ns, "other")
            self.assertEqual(args.timeout, 4.0)
            self.assertTrue(args.quiet)
        nested = parse("gains set x_kp=1e7 --ns other")
        self.assertEqual((nested.ns, nested.assignments), ("other", ["x_kp=1e7"]))

    def test_defaults_when_no_global_option_is_given(self):
        args = parse("status")
        self.assertEqual((args.ns, args.timeout, args.goal_timeout, args.quiet), ("xystage", 30.0, 0.0, False))

    def test_lengths_and_speeds_are_converted_to_si(self):
        args = parse("circle --radius-nm 7500 --speed-um 251.2 --centre-um 20 21")
        self.assertAlmostEqual(args.radius, 7.5e-6, delta=SI_TOLERANCE)
        self.assertAlmostEqual(args.speed, 251.2e-6, delta=SI_TOLERANCE)
        self.assertAlmostEqual(args.centre[1], 21e-6, delta=SI_TOLERANCE)
        self.assertAlmostEqual(parse("sine --amplitude-um 1 --frequency 5").offset[0], goals.CENTRE, delta=SI_TOLERANCE)

    def test_every_help_example_parses(self):
        text = subprocess.run([STAGE_CLIENT, "--help"], capture_output=True, text=True, check=True).stdout
        lines = [l.split("#")[0].strip() for l in text.split("Examples", 1)[1].split("Exit codes")[0].splitlines()
                 if l.strip().startswith("stage_client ")]
        self.assertGreater(len(lines), 10)
        for line in lines:
            with self.subTest(line=line):
                parse(line[len("stage_client "):])

    def test_help_shows_defaults_and_the_exit_codes(self):
        text = " ".join(subprocess.run([STAGE_CLIENT, "sine", "--help"], capture_output=True, text=True,
                                       check=True).stdout.split())
        self.assertIn("(default: fb)", text)
        self.assertIn("(default: xystage)", text)
        self.assertIn("max(2, ceil(1 s x frequency))", text)
        self.assertIn("--frequency FREQUENCY Hz (required)", text)
        top = subprocess.run([STAGE_CLIENT, "--help"], capture_output=True, text=True, check=True).stdout
        for code in ("2  usage error", "3  REFUSED", "6  no server"):
            self.assertIn(code, top)

    def test_a_missing_required_length_is_a_usage_error(self):
        done = subprocess.run([STAGE_CLIENT, "step", "--axes", "x"], capture_output=True, text=True)
        self.assertEqual(done.returncode, 2)
        self.assertIn("--target (or its -um/-nm form) is required", done.stderr)

    def test_without_a_stack_the_wait_ends_within_its_timeout_and_names_what_was_missing(self):
        # Given a ROS master (rostest's) and no stack on it
        done = subprocess.run([STAGE_CLIENT, "step", "--target-um", "10", "10", "--timeout", "2", "--ns", "nostage"],
                              capture_output=True, text=True, timeout=60)
        # Then: exit 6, and the reason is the missing publisher, not a guess
        self.assertEqual(done.returncode, EXIT_UNREACHABLE, done.stderr)
        self.assertIn("action server /nostage/trajectory not ready: the ROS master lists no publisher of "
                      "/nostage/trajectory/status", done.stderr)
        self.assertIn("--timeout 2 s", done.stderr)

    def test_a_master_that_comes_up_within_the_timeout_is_waited_for(self):
        # Given no master on a free port when the command starts, and one started there 1 s later
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            port = probe.getsockname()[1]
        env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}")
        client = subprocess.Popen([STAGE_CLIENT, "status", "--timeout", "15"], env=env, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)
        time.sleep(1.0)
        master = subprocess.Popen(["rosmaster", "--core", "-p", str(port)], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
        try:
            _, err = client.communicate(timeout=60)
        finally:
            master.terminate()
            master.wait(10)
        # Then the command waited for it, and what it then missed is the stack's state, not the master
        self.assertIn("waiting for the ROS master", err)
        self.assertNotIn("no ROS master", err)
        self.assertIn("no /xystage/state message in time", err)
        self.assertEqual(client.returncode, EXIT_UNREACHABLE)

    def test_no_master_within_the_timeout_exits_6_when_the_timeout_is_up(self):
        env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:9")   # the discard port: nothing listens
        started = time.monotonic()
        done = subprocess.run([STAGE_CLIENT, "status", "--timeout", "2"], env=env, capture_output=True, text=True,
                              timeout=60)
        self.assertEqual(done.returncode, EXIT_UNREACHABLE)
        self.assertIn("no ROS master at http://127.0.0.1:9 within --timeout 2 s", done.stderr)
        self.assertGreaterEqual(time.monotonic() - started, 1.5)   # it waited (a lower bound only: machines are slow)


def result(**fields):
    r = TrajectoryResult()
    for key, value in fields.items():
        setattr(r, key, value)
    return r


class ResultTextTest(unittest.TestCase):
    def test_exit_codes_tell_refusal_abort_and_preemption_apart(self):
        self.assertEqual(exit_code(GoalStatus.SUCCEEDED, result()), EXIT_OK)
        self.assertEqual(exit_code(GoalStatus.REJECTED, result(error_code=1)), EXIT_REFUSED)
        self.assertEqual(exit_code(GoalStatus.ABORTED, result(error_code=TrajectoryResult.INVALID_GOAL)), EXIT_REFUSED)
        self.assertEqual(exit_code(GoalStatus.ABORTED, result(error_code=TrajectoryResult.FAULT)), EXIT_ABORTED)
        self.assertEqual(exit_code(GoalStatus.PREEMPTED, result(error_code=TrajectoryResult.PREEMPTED)), EXIT_PREEMPTED)
        self.assertEqual(exit_code(GoalStatus.LOST, None), EXIT_UNREACHABLE)
        self.assertEqual(len({EXIT_OK, 2, EXIT_REFUSED, EXIT_ABORTED, EXIT_PREEMPTED, EXIT_UNREACHABLE}), 6)

    def test_a_refusal_is_one_reason_line(self):
        text = format_result(GoalStatus.ABORTED, result(error_code=1, error_string="target[0] 45 um is outside"))
        self.assertEqual(text, "REFUSED: target[0] 45 um is outside")

    def test_a_step_axis_that_did_not_move_prints_no_figures(self):
        # Given a step of Y from 20.5 to 25.5 um while X stays at 20.5 um (the server's X figures are NaN / noise)
        goal = goals.step([20.5e-6, 25.5e-6], "xy")
        nan = float("nan")
        r = result(sample_count=100, time_constant=[nan, 0.011], rise_time=[nan, 0.009], overshoot=[2.1681, 0.01],
                   settling_time=[nan, 0.02], steady_state_error=[0.0, 1e-9])
        text = format_result(GoalStatus.SUCCEEDED, r, goal, [20.5e-6, 20.5e-6])
        self.assertIn("X step: did not move (step height 0.00 nm)", text)
        self.assertIn("Y step: time constant 11.000 ms", text)
        self.assertNotIn("nan", text.lower())
        self.assertNotIn("216", text)

    def test_a_step_below_the_sensor_noise_did_not_move(self):
        r = result(sample_count=100, time_constant=[0.01, 0.00045], overshoot=[0.0133, 2.0157], rise_time=[0.01, 0.0004])
        text = format_result(GoalStatus.SUCCEEDED, r, goals.step([20.5e-6, 20.5e-6], "xy"), [25.5e-6, 20.49984e-6])
        self.assertIn("Y step: did not move (step height 0.16 nm)", text)
        self.assertIn("X step: time constant 10.000 ms", text)

    def test_an_axis_outside_the_mask_prints_its_cross_coupling(self):
        # Given an X step with Y held, whose result reports Y's error over the window
        r = result(sample_count=100, time_constant=[0.01, 0.0], rise_time=[0.008, 0.0], settling_time=[0.02, 0.0],
                   max_tracking_error=[5.1e-6, 66.4e-9], rms_tracking_error=[1.2e-6, 8.25e-9])
        text = format_result(GoalStatus.SUCCEEDED, r, goals.step([10e-6, 20.5e-6], "x"), [20.5e-6, 20.5e-6])
        self.assertIn("Y step: held (not stepped); cross-coupling MTE 66.40 nm, RMSTE 8.250 nm", text)
        self.assertRegex(text, r"Y: MTE +66.40 nm +RMSTE +8.250 nm +\(held: cross-coupling")
        self.assertNotIn("did not move", text)
        self.assertIn("X step: time constant 10.000 ms", text)

    def test_a_goal_cancelled_before_its_window_has_no_figure(self):
        # Given a cancel during the approach: no window, NaN figures and the server's reason
        nan = float("nan")
        why = "the move was stopped after 1200 samples, before its metrics window opened"
        r = result(error_code=TrajectoryResult.PREEMPTED, error_string="preempted", sample_count=0,
                   max_tracking_error=[nan, nan], rms_tracking_error=[nan, nan], no_figure_reason=why)
        text = format_result(GoalStatus.PREEMPTED, r, goals.step([10e-6, 20.5e-6], "x"), [20.5e-6, 20.5e-6])
        self.assertIn(f"no figure: {why}", text)
        self.assertNotIn("0.000", text)
        self.assertNotIn("MTE", text)
        # An older server sent zeros and no reason: still no figure.
        text = format_result(GoalStatus.PREEMPTED, result(error_code=TrajectoryResult.PREEMPTED, sample_count=0))
        self.assertIn("no figure: the metrics window holds no sample", text)

    def test_a_held_axis_on_its_rail_is_not_regulated(self):
        # Given an X step with Y held on the 0 V rail: the server's note instead of a cross-coupling figure
        nan = float("nan")
        note = "Y held at the 0 V rail: not regulated (at the rail in 100.0 % of the window)"
        r = result(sample_count=100, time_constant=[0.01, 0.0], rise_time=[0.008, 0.0], settling_time=[0.02, 0.0],
                   max_tracking_error=[5.1e-6, nan], rms_tracking_error=[1.2e-6, nan], axis_note=["", note])
        text = format_result(GoalStatus.SUCCEEDED, r, goals.step([10e-6, 0.0], "x"), [20.5e-6, 0.0])
        self.assertIn(f"Y: no figure: {note}", text)
        self.assertIn(f"Y step: held (not stepped); {note}", text)
        self.assertNotIn("cross-coupling", text)
        self.assertNotIn("nan", text.lower())
        feedback = TrajectoryFeedback(progress=0.5, elapsed=0.1, error=[1e-9, nan], max_tracking_error=[2e-9, nan],
                                      axis_note=["", "Y held at the 0 V rail: not regulated"])
        line = format_feedback(feedback)
        self.assertIn("Y held at the 0 V rail: not regulated", line)
        self.assertIn("x: error      1.0 nm", line)
        self.assertNotIn("nan", line.lower())

    def test_a_step_that_never_settled_says_not_reached(self):
        nan = float("nan")
        r = result(sample_count=100, time_constant=[0.01, 0.0], rise_time=[0.008, 0.0], settling_time=[nan, 0.0])
        text = format_result(GoalStatus.SUCCEEDED, r, goals.step([10e-6, 20.5e-6], "x"), [20.5e-6, 20.5e-6])
        self.assertIn("2 % settling not reached", text)
        self.assertTrue(math.isnan(r.settling_time[0]))

    def test_gain_assignments(self):
        self.assertEqual(parse_assignments(["x_kp=1.5e7", "y_anti_windup=back_calculation"]),
                         {"x_kp": 1.5e7, "y_anti_windup": 0.0})
        for bad, word in ((["x_kp"], "NAME=VALUE"), (["x_kp=fast"], "not a number"), (["=3"], "NAME=VALUE")):
            with self.assertRaises(ValueError) as raised:
                parse_assignments(bad)
            self.assertIn(word, str(raised.exception))


class PathArgumentsTest(unittest.TestCase):
    def test_path_csv_is_read_in_si_with_a_header_comments_and_a_unit(self):
        import io
        text = "# figure\nt,x,y\n0.0,10,20\n0.5,11,21.5\n"
        times, xs, ys = goals.read_path_csv(io.StringIO(text), 1e-6)
        self.assertEqual(times, [0.0, 0.5])
        self.assertAlmostEqual(xs[1], 11e-6, delta=SI_TOLERANCE)
        self.assertAlmostEqual(ys[1], 21.5e-6, delta=SI_TOLERANCE)
        with self.assertRaisesRegex(ValueError, "line 4"):
            goals.read_path_csv(io.StringIO("t,x,y\n0,1,2\n# ok\n1,a,2\n"))

    def test_path_goal_of_the_shipped_csv_and_a_raster_goal(self):
        args = parse("path --csv package://xystage_bringup/examples/path_figure8.csv --unit um --axes x")
        goal = client_goals.make_goal(args, client_args.build_parser())
        self.assertEqual(goal.type, goal.PATH)
        self.assertEqual(len(goal.path_time), 201)
        self.assertEqual(len(goal.path_x), 201)
        self.assertEqual(goal.path_y, [])   # a held axis gets no array
        self.assertAlmostEqual(goal.path_x[0], 18.5e-6, delta=SI_TOLERANCE)
        args = parse("raster --fast x --line-rate 5 --lines 4 --origin-um 13.5 13.3 --size-um 10 8 --slow ramp")
        goal = client_goals.make_goal(args, client_args.build_parser())
        self.assertEqual((goal.type, goal.raster_fast_axis, goal.raster_lines), (goal.RASTER, 0, 4))
        self.assertEqual(goal.raster_slow_mode, goal.RASTER_RAMP)
        self.assertAlmostEqual(goal.raster_size[1], 8e-6, delta=SI_TOLERANCE)
        self.assertAlmostEqual(goals.nominal_duration(goal), 0.8)


class LearningArgumentsTest(unittest.TestCase):
    def test_learn_options_fill_the_goal_and_old_goals_leave_them_at_zero(self):
        plain = client_goals.make_goal(parse("sine --amplitude-um 2.5 --frequency 10 --mode ff+fb"), client_args.build_parser())
        self.assertEqual((plain.learning_passes, plain.learning_mode, plain.save_learned, plain.learning_gain),
                         (0, 0, False, 0.0))
        goal = client_goals.make_goal(parse("triangle --amplitude-um 5 --frequency 5 --mode ff+fb --learn 7 --learning-gain 0.3"),
                             client_args.build_parser())
        self.assertEqual((goal.learning_passes, goal.learning_mode, goal.save_learned), (7, goal.LEARN_FROM_ZERO, True))
        self.assertAlmostEqual(goal.learning_gain, 0.3)
        goal = client_goals.make_goal(parse("circle --radius-um 5 --frequency 1 --learn 3 --continue-learned --no-save"),
                             client_args.build_parser())
        self.assertEqual((goal.learning_passes, goal.learning_mode, goal.save_learned), (3, goal.LEARN_CONTINUE, False))
        goal = client_goals.make_goal(parse("raster --fast y --line-rate 10 --lines 4 --origin-um 16 8.3 --size-um 5 20 "
                                   "--play-learned"), client_args.build_parser())
        self.assertEqual(goal.learning_mode, goal.LEARN_PLAY_SAVED)

    def test_conflicting_learn_options_are_usage_errors(self):
        for line, text in (("sine --amplitude-um 1 --frequency 5 --continue-learned", "needs --learn N"),
                           ("sine --amplitude-um 1 --frequency 5 --learn 2 --continue-learned --play-learned",
                            "exclude each other"),
                           ("sine --amplitude-um 1 --frequency 5 --learn -1", "--learn must be >= 0")):
            done = subprocess.run([STAGE_CLIENT, *shlex.split(line)], capture_output=True, text=True)
            self.assertEqual(done.returncode, 2, line)
            self.assertIn(text, done.stderr, line)

    def test_the_pass_table_is_in_nm_with_the_best_and_rolled_back_passes(self):
        goal = goals.periodic("sine", 2.5e-6, 10.0, axes="x", mode="ff+fb")
        r = result(learning_key="0123456789abcdef", learning_passes_run=3, learning_best_pass=2,
                   pass_rms_error_x=[8e-9, 2e-9, 3e-9], pass_rms_error_y=[0.0] * 3,
                   pass_max_error_x=[17e-9, 6e-9, 7e-9], pass_max_error_y=[0.0] * 3,
                   pass_rolled_back=[False, False, True], pass_learning_gain=[0.0, 0.5, 0.5],
                   learning_status="converged")
        lines = format_result(GoalStatus.SUCCEEDED, r, goal).splitlines()
        self.assertIn("pass   X RMSTE nm   X MTE nm   alpha", lines)
        self.assertIn("   2         2.000      6.000   0.500   best", lines)
        self.assertIn("   3         3.000      7.000   0.500   rolled back", lines)
        self.assertEqual(lines[-1], "learning status: converged")


class StageClientArgsTest(CommandLineTest, ResultTextTest, PathArgumentsTest, LearningArgumentsTest):
    """Both groups in one rostest case."""


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "stage_client_args", StageClientArgsTest, sys.argv)
