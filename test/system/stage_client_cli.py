#!/usr/bin/python3
"""System test of the command-line client against a lockstep stack (test/system/stage_client.test): every example of
`stage_client --help` and every stage_client / example line of the README runs and ends with the exit code
its comment states (0 when none); global options anywhere; usage errors and refusals have distinct codes;
a missing server fails within --timeout; step axes that did not move say so; status, cancel, reset-fault and
gains get/set/save do what they say; the C++ and Python examples succeed as shipped.

Every wait is on a condition (a state, an exit) bounded in wall time, never a sleep: the stack runs in
lockstep, so a loaded machine only makes it slower, not different."""
import math
import os
import re
import shlex
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import roslib.packages
import rospy
import yaml
from xystage_msgs.msg import FaultFlags, StageState
from xystage_msgs.srv import InjectFault, InjectFaultRequest

NS = "/xystage"
PACKAGE_DIR = roslib.packages.get_pkg_dir("xystage_bringup")
README = os.path.realpath(os.path.join(PACKAGE_DIR, "..", "..", "README.md"))
# The user's documents whose stage_client / example lines are run like the README's.
DOCUMENTS = [README] + [os.path.realpath(os.path.join(PACKAGE_DIR, "..", "..", "docs", name))
                        for name in ("workflow.md", "tuning.md")]
CONTROLLER_YAML = os.path.join(PACKAGE_DIR, "config", "controller.yaml")
STAGE_CLIENT = roslib.packages.find_node("xystage_bringup", "stage_client")[0]
RUN_LIMIT = 300.0        # wall s for one command: generous, a CPU hog only slows lockstep down
TIMEOUT = 3.0            # s, --timeout given to the commands that must fail fast
TIMEOUT_SLACK = 2.0      # s, process start-up and shutdown on top of --timeout
DC_GAIN_TOLERANCE = 0.01e-6   # m, status prints the reachable range to 0.01 um
EXIT = re.compile(r"#.*\bexit (\d+)")


def run(args, limit=RUN_LIMIT):
    """(CompletedProcess, wall s) of `args`, a list of words; never longer than `limit`."""
    started = time.monotonic()
    done = subprocess.run(args, capture_output=True, text=True, timeout=limit)
    return done, time.monotonic() - started


def client(*words, limit=RUN_LIMIT):
    return run([STAGE_CLIENT, *words], limit)


def expected_exit(line):
    match = EXIT.search(line)
    return int(match.group(1)) if match else 0


def help_examples():
    """(command words, expected exit, line) of the Examples of stage_client --help."""
    text = subprocess.run([STAGE_CLIENT, "--help"], capture_output=True, text=True, check=True).stdout
    section = text.split("Examples", 1)[1].split("Exit codes", 1)[0]
    return [(shlex.split(line.split("#")[0])[1:], expected_exit(line), line.strip())
            for line in section.splitlines() if line.strip().startswith("stage_client ")]


def readme_examples():
    """(argv, expected exit, line) of every `rosrun xystage_bringup stage_client|trajectory_client_example` line in
    the code blocks of the README and of the user's documents (DOCUMENTS)."""
    found = []
    for path in DOCUMENTS:
        found.extend(document_examples(path))
    return found


def document_examples(path):
    found, in_block = [], False
    with open(path) as readme:
        for line in readme:
            if line.startswith("```"):
                in_block = not in_block
            elif in_block and line.startswith("rosrun xystage_bringup "):
                words = shlex.split(line.split("#")[0])
                if words[2] == "stage_client":
                    found.append(([STAGE_CLIENT, *words[3:]], expected_exit(line), line.strip()))
                elif words[2].startswith(("trajectory_client_example", "path_client_example")):
                    found.append((words, expected_exit(line), line.strip()))
    return found


class StateWatcher:
    def __init__(self):
        self.latest = None
        self.condition = threading.Condition()
        rospy.Subscriber(NS + "/state", StageState, self._on_state, queue_size=1)

    def _on_state(self, msg):
        with self.condition:
            self.latest = msg
            self.condition.notify_all()

    def wait(self, predicate, why, timeout=RUN_LIMIT):
        deadline = time.monotonic() + timeout
        with self.condition:
            while self.latest is None or not predicate(self.latest):
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"timed out after {timeout:g} s waiting for {why}; last state "
                                         f"{self.latest}")
                self.condition.wait(left)
            return self.latest


class StageClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("stage_client_test", anonymous=True)
        cls.state = StateWatcher()
        cls.state.wait(lambda s: s.sample_index > 0, "the first state")
        # the action server is up once the controller attached: status of stage_client waits for it too
        done, _ = client("status", "--timeout", "120")
        assert done.returncode == 0, done.stdout + done.stderr
        rospy.wait_for_service(NS + "/driver/inject_fault", 60.0)
        cls.inject = rospy.ServiceProxy(NS + "/driver/inject_fault", InjectFault)
        import dynamic_reconfigure.client
        cls.gains = dynamic_reconfigure.client.Client(NS + "/controller", timeout=60.0)
        cls.initial_gains = cls.gains.get_configuration(60.0)

    def setUp(self):
        # Given a stage without a fault, no goal running and the gains it started with
        self.state.wait(lambda s: not s.active_goal, "no active goal")
        if self.state.latest.fault_flags & FaultFlags.SAFE_STATE:
            self.inject(fault=InjectFaultRequest.NONE, axis=0, value=0.0, duration=0.0)
            client("reset-fault")
        self.gains.update_configuration({k: v for k, v in self.initial_gains.items() if k.startswith(("x_", "y_"))})

    def assert_exit(self, done, code, what):
        self.assertEqual(done.returncode, code, f"{what}\nstdout:\n{done.stdout}\nstderr:\n{done.stderr}")

    def test_every_help_and_readme_example_ends_as_its_comment_says(self):
        examples = [([STAGE_CLIENT, *words], code, line) for words, code, line in help_examples()] + readme_examples()
        self.assertGreaterEqual(len(examples), 15, "the examples were not found")
        # Every example runs and every failure is listed at the end (not subTest: rosunit's XML writer counts a
        # failed subTest in the suite's failures attribute but drops its message and marks the test passed).
        failures = []
        for argv, code, line in examples:
            done, wall = run(argv)
            print(f"\n$ {line}\n-> exit {done.returncode} in {wall:.1f} s\n{done.stdout}{done.stderr[-2000:]}")
            output = done.stdout + done.stderr
            if done.returncode != code:
                failures.append(f"{line}: exit {done.returncode}, expected {code}\n{output[-1500:]}")
            elif code == 3 and not done.stdout.startswith("REFUSED: "):
                failures.append(f"{line}: a refusal that does not start with 'REFUSED: '\n{done.stdout}")
            elif "trajectory_client_example" in line:   # the C++ and Python examples print the contour error
                figures = re.search(r"contour error: max ([\d.]+) nm, rms ([\d.]+) nm", output)
                if figures is None:
                    failures.append(f"{line}: no contour error printed\n{output[-1500:]}")
                elif not 0.0 < float(figures.group(1)) < 500.0:   # a 10 um circle at 1 Hz is tracked to nm, not um
                    failures.append(f"{line}: max contour error {figures.group(1)} nm outside (0, 500) nm")
            elif "path_client_example" in line:   # the PATH examples print the path's tracking errors
                figures = re.search(r"path: MTE x ([\d.]+) nm", output)
                if figures is None:
                    failures.append(f"{line}: no path MTE printed\n{output[-1500:]}")
                elif not float(figures.group(1)) < 500.0:   # a 4 um figure of eight in 1 s is tracked to nm
                    failures.append(f"{line}: path MTE x {figures.group(1)} nm, not below 500 nm")
        self.assertEqual(failures, [], "\n\n".join(failures))
        self.assertIn("trajectory_client_example", " ".join(line for _, _, line in examples), "C++ example")
        self.assertIn("trajectory_client_example.py", " ".join(line for _, _, line in examples), "Python example")

    def test_global_options_are_accepted_before_and_after_the_command(self):
        for words in (["--ns", "xystage", "--quiet", "status"], ["status", "--ns", "/xystage", "--quiet"],
                      ["gains", "get", "--timeout", "20"], ["step", "--target-um", "20", "20.5", "--quiet",
                                                            "--ns", "xystage", "--goal-timeout", "240"]):
            done, _ = client(*words)
            self.assert_exit(done, 0, " ".join(words))

    def test_gains_get_prints_the_ranges_the_controller_enforces(self):
        done, _ = client("gains", "get")
        self.assert_exit(done, 0, "gains get")
        # The gain table's ranges (kp 0 .. 1e9 V/m), not dynamic_reconfigure's +-1e300 declared in Gains.cfg.
        self.assertRegex(done.stdout, r"x_kp .*\[0 \.\. 1e\+09 V/m\]")
        self.assertRegex(done.stdout, r"y_notch1_depth .*\[0 \.\. 0\.99\]")
        self.assertNotIn("1e+300", done.stdout)

    def test_usage_errors_and_refusals_have_distinct_exit_codes(self):
        usage, _ = client("step")
        self.assert_exit(usage, 2, "step without --target")
        self.assertIn("--target", usage.stderr)
        refused, _ = client("--quiet", "step", "--target-um", "45", "20")
        self.assert_exit(refused, 3, "a step beyond the travel")
        self.assertRegex(refused.stdout, r"^REFUSED: \S")
        self.assertNotIn("ABORTED", refused.stdout)

    def test_default_settling_is_explained_when_it_causes_a_refusal(self):
        done, _ = client("--quiet", "sine", "--amplitude-um", "1", "--frequency", "50", "--cycles", "20")
        self.assert_exit(done, 3, "20 cycles at 50 Hz: 50 settling cycles by default")
        self.assertIn("settling_cycles defaulted to 50 at 50 Hz", done.stdout)

    def test_a_missing_server_fails_within_the_timeout(self):
        for words in (["step", "--target-um", "20", "20"], ["status"], ["cancel"], ["reset-fault"], ["gains", "get"]):
            done, wall = client("--ns", "no_such_stage", "--timeout", str(TIMEOUT), *words,
                                limit=TIMEOUT + 30.0)
            self.assert_exit(done, 6, " ".join(words))
            self.assertIn("no_such_stage", done.stderr)
            self.assertLess(wall, TIMEOUT + TIMEOUT_SLACK, f"{' '.join(words)} took {wall:.1f} s")

    def test_a_step_axis_that_did_not_move_says_so(self):
        # Given both axes at 20.5 um; when only Y steps (X asked to stay where it is)
        first, _ = client("--quiet", "step", "--axes", "xy", "--target-um", "20.5", "20.5")
        self.assert_exit(first, 0, "step to the centre")
        done, _ = client("--quiet", "step", "--axes", "xy", "--target-um", "20.5", "25.5")
        self.assert_exit(done, 0, "step on Y only")
        self.assertIn("X step: did not move", done.stdout)
        self.assertRegex(done.stdout, r"Y step: time constant [\d.]+ ms")
        self.assertNotIn("nan", done.stdout.lower())

    def test_status_prints_state_faults_goal_and_the_reachable_range(self):
        done, _ = client("status")
        self.assert_exit(done, 0, "status")
        for axis, name in enumerate("xy"):
            num = rospy.get_param(f"{NS}/nominal_plant/{name}/numerator")
            den = rospy.get_param(f"{NS}/nominal_plant/{name}/denominator")
            top = num[-1] / den[-1] * rospy.get_param(NS + "/stage/voltage_max")[axis]
            shown = re.search(rf"{name.upper()}: position.*\n\s+reachable ([\d.]+) \.\. ([\d.]+) um", done.stdout)
            self.assertIsNotNone(shown, done.stdout)
            self.assertAlmostEqual(float(shown.group(1)) * 1e-6, 0.0, delta=DC_GAIN_TOLERANCE)
            self.assertAlmostEqual(float(shown.group(2)) * 1e-6, top, delta=DC_GAIN_TOLERANCE)
        self.assertIn("X reaches", open(README).read().replace("\n", " "), "the README states the range")
        self.assertRegex(done.stdout, r"reachable 0\.00 \.\. 37\.1\d um")
        self.assertIn("faults: none", done.stdout)
        self.assertIn("active goal: none", done.stdout)

    def test_cancel_preempts_the_active_goal(self):
        # Given a 50 s circle running
        circle = subprocess.Popen([STAGE_CLIENT, "--quiet", "circle", "--radius-um", "5", "--frequency", "1",
                                   "--cycles", "50", "--settling-cycles", "1"], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)
        try:
            goal = self.state.wait(lambda s: s.active_goal, "the circle to start").active_goal
            status, _ = client("status")
            self.assertIn(f"active goal: {goal}", status.stdout)
            # When it is cancelled
            done, _ = client("cancel")
            self.assert_exit(done, 0, "cancel")
            self.assertIn(f"cancelled goal {goal}: PREEMPTED", done.stdout)
            out, err = circle.communicate(timeout=RUN_LIMIT)
        finally:
            if circle.poll() is None:
                circle.kill()
        # Then the goal's own client reports it preempted
        self.assertEqual(circle.returncode, 5, out + err)
        self.assertIn("PREEMPTED", out)
        nothing, _ = client("cancel")
        self.assert_exit(nothing, 0, "cancel without a goal")
        self.assertIn("no active goal", nothing.stdout)

    def test_ctrl_c_cancels_the_goal_and_the_stage_holds(self):
        # Given a 50 s circle running from stage_client
        circle = subprocess.Popen([STAGE_CLIENT, "--quiet", "circle", "--radius-um", "5", "--frequency", "1",
                                   "--cycles", "50", "--settling-cycles", "1"], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)
        try:
            goal = self.state.wait(lambda s: s.active_goal, "the circle to start").active_goal
            # When the user presses Ctrl-C in that shell
            circle.send_signal(signal.SIGINT)
            out, err = circle.communicate(timeout=RUN_LIMIT)
        finally:
            if circle.poll() is None:
                circle.kill()
        # Then the client says so, exits as preempted, and the server has no active goal left (the stage holds)
        self.assertEqual(circle.returncode, 5, out + err)
        self.assertIn("PREEMPTED: interrupted (Ctrl-C)", out)
        held = self.state.wait(lambda s: s.active_goal != goal, "the cancelled goal to end", timeout=30.0)
        self.assertEqual(held.active_goal, "", "nothing runs after Ctrl-C")

    def test_reset_fault_is_refused_while_the_fault_is_present_then_clears_it(self):
        # Given the X sensor reading NaN: the loop holds its safe state
        self.assertTrue(self.inject(fault=InjectFaultRequest.SENSOR_NAN, axis=0, value=0.0, duration=0.0).success)
        self.state.wait(lambda s: s.fault_flags & FaultFlags.SAFE_STATE, "the safe state")
        status, _ = client("status")
        self.assertRegex(status.stdout, r"faults: SAFE_STATE, SENSOR_NAN")
        refused, _ = client("reset-fault")
        self.assert_exit(refused, 3, "reset while the sensor reads NaN")
        self.assertRegex(refused.stdout, r"^REFUSED: fault still present")
        # When the sensor is healthy again
        self.inject(fault=InjectFaultRequest.NONE, axis=0, value=0.0, duration=0.0)
        self.state.wait(lambda s: all(math.isfinite(p) for p in s.position), "a finite X reading")
        # the loop judges the reset on its latest sample: one taken before the clear may still be the latest
        deadline = time.monotonic() + RUN_LIMIT
        done, _ = client("reset-fault")
        while done.returncode == 3 and "still present" in done.stdout and time.monotonic() < deadline:
            self.state.wait(lambda s: True, "the next state")
            done, _ = client("reset-fault")
        self.assert_exit(done, 0, "reset after the sensor recovered")
        self.state.wait(lambda s: not s.fault_flags & FaultFlags.SAFE_STATE, "the safe state to end")
        after, _ = client("status")
        self.assertIn("faults: none", after.stdout)

    def test_gains_set_changes_the_controller_and_refuses_out_of_range_values(self):
        done, _ = client("gains", "set", "x_kp=1.1e7", "y_ki=3.5e8")
        self.assert_exit(done, 0, "gains set")
        config = self.gains.get_configuration(60.0)
        self.assertAlmostEqual(config["x_kp"], 1.1e7, delta=1.0)
        self.assertAlmostEqual(config["y_ki"], 3.5e8, delta=1.0)
        # Ranges are the controller's (its gain table; Gains.cfg declares +-1e300 so that dynamic_reconfigure
        # does not clamp silently): an out-of-range set reaches the controller, which keeps the gains in force.
        for words, reason in ((["x_kp=2e9"], r"the controller kept its gains: .*x_kp is 1.1e\+07, not 2e\+09"),
                              (["x_ki=-1"], r"the controller kept its gains: .*x_ki is [0-9.e+]+, not -1"),
                              (["x_kq=1"], r"x_kq is not a gain"), (["x_kp"], r"not NAME=VALUE")):
            refused, _ = client("gains", "set", "y_kp=8e5", *words)
            self.assert_exit(refused, 3, " ".join(words))
            self.assertRegex(refused.stdout, r"^REFUSED: .*" + reason)
        unchanged = self.gains.get_configuration(60.0)
        self.assertAlmostEqual(unchanged["x_kp"], 1.1e7, delta=1.0, msg="a refused set changes nothing")
        self.assertAlmostEqual(unchanged["y_kp"], config["y_kp"], delta=1.0, msg="a refused set changes nothing")

    def test_gains_save_writes_the_gains_in_force_in_the_schema_of_controller_yaml(self):
        self.assert_exit(client("gains", "set", "x_kp=1.15e7", "x_anti_windup=back_calculation")[0], 0, "set")
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "tuned.yaml")
            done, _ = client("gains", "save", path)
            self.assert_exit(done, 0, "gains save")
            saved = yaml.safe_load(open(path))
        shipped = yaml.safe_load(open(CONTROLLER_YAML))

        def keys(tree, prefix=""):
            return {prefix + k for k, v in tree.items()} | {q for k, v in tree.items() if isinstance(v, dict)
                                                            for q in keys(v, prefix + k + "/")}
        self.assertEqual(keys(shipped) - keys(saved), set(), "every key of config/controller.yaml is saved")
        self.assertEqual(keys(saved) - keys(shipped), {"x/kp", "x/ki", "y/kp", "y/ki"}, "plus the gains in force")
        config = self.gains.get_configuration(60.0)
        self.assertAlmostEqual(saved["x"]["kp"], 1.15e7, delta=1.0)
        self.assertEqual(saved["x"]["anti_windup"], "back_calculation")
        self.assertAlmostEqual(saved["y"]["ki"], config["y_ki"], delta=1e-6 * config["y_ki"])
        self.assertEqual(saved["trajectory"], shipped["trajectory"])


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "stage_client_cli", StageClientTest, sys.argv)
