#!/usr/bin/python3
"""System test of what `seed` promises in lockstep (test/system/repeatable_lockstep.test): two fresh bring-ups of
stage.launch (pacing lockstep, the same seed), the same client (repeatable_client.py: a 0.3 s XY step to 15 um, a
10 Hz 5 um p-p FF+FB sine on X, a 2-pass learning goal) with different wall delays before the goals (0.5 s each, and
4 s then 2 s). Every goal must start at the same loop index in both runs, and every sample recorded from the first
goal's start to the last goal's end must be identical bit for bit (positions, commands, references, feedforward,
modes, flags). With lockstep_idle:=run (the loop runs on while idle) the start indices and the samples differ."""
import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import unittest

import numpy as np
import roslib.packages
import rospy

CLIENT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "repeatable_client.py")
DELAYS = ([0.5, 0.5, 0.5], [4.0, 2.0, 2.0])   # wall s before each goal, per run
COMPARED = ("position_x", "position_y", "command_x", "command_y", "reference_x", "reference_y", "feedforward_x",
            "feedforward_y", "mode_x", "mode_y", "flags")
RUN_TIMEOUT = 240.0   # wall s for one bring-up and its client


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def one_run(delays, idle, out):
    """A fresh stack on a master of its own, the client against it, the stack stopped; returns the client's file."""
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}")
    log = open(out + ".log", "w")
    stack = subprocess.Popen(["roslaunch", "-p", str(port), "--screen", "xystage_bringup", "stage.launch",
                              "pacing:=lockstep", f"lockstep_idle:={idle}", "model:=false", "viz:=false",
                              "lockstep_max_speed:=5.0"],
                             env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        client = subprocess.run(["/usr/bin/python3", CLIENT, "--out", out, "--delays"] + [str(d) for d in delays],
                                env=env, capture_output=True, text=True, timeout=RUN_TIMEOUT)
        if client.returncode != 0:
            raise AssertionError(f"client (delays {delays}) failed: {client.stderr[-2000:]} (stack log: {log.name})")
    finally:
        os.killpg(stack.pid, signal.SIGINT)
        try:
            stack.wait(30.0)
        except subprocess.TimeoutExpired:
            os.killpg(stack.pid, signal.SIGKILL)
            stack.wait()
        log.close()
    return np.load(out)


class RepeatableLockstepTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("repeatable_lockstep_test", anonymous=True)
        cls.idle = rospy.get_param("~lockstep_idle", "pause")
        cls.folder = tempfile.mkdtemp(prefix="xystage_repeatable_")
        cls.runs = []
        for i, delays in enumerate(DELAYS):
            started = time.monotonic()
            data = one_run(delays, cls.idle, os.path.join(cls.folder, f"run{i}.npz"))
            cls.runs.append({"results": json.loads(str(data["results"])), "problems": json.loads(str(data["problems"])),
                             "first": int(data["first"]), "arrays": {f: data[f] for f in COMPARED},
                             "wall": time.monotonic() - started})

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.folder, ignore_errors=True)

    def segment(self, run, first, last):
        """Arrays of loop indices first..last of `run`."""
        lo, hi = first - run["first"], last - run["first"] + 1
        self.assertGreaterEqual(lo, 0, f"the run kept samples from {run['first']} only")
        return {f: run["arrays"][f][lo:hi] for f in COMPARED}

    def test_no_sample_was_lost_or_skipped(self):
        for run in self.runs:
            self.assertEqual(run["problems"], [])

    def test_every_goal_starts_at_the_same_loop_index(self):
        a, b = (r["results"] for r in self.runs)
        self.assertEqual([g["name"] for g in a], [g["name"] for g in b])
        for ga, gb in zip(a, b):
            self.assertEqual((ga["first"], ga["last"]), (gb["first"], gb["last"]),
                             f"{ga['name']}: starts at {ga['first']} after {DELAYS[0]} s waits, at {gb['first']} after "
                             f"{DELAYS[1]} s waits")

    def test_the_samples_of_every_goal_are_identical_bit_for_bit(self):
        a, b = self.runs
        for ga, gb in zip(a["results"], b["results"]):
            n = min(ga["last"] - ga["first"], gb["last"] - gb["first"]) + 1
            sa = self.segment(a, ga["first"], ga["first"] + n - 1)
            sb = self.segment(b, gb["first"], gb["first"] + n - 1)
            for f in COMPARED:
                differ = np.flatnonzero(sa[f] != sb[f])
                self.assertEqual(differ.size, 0,
                                 f"{ga['name']}: {f} differs in {differ.size} of {n} samples from the goal's start, "
                                 f"first at +{differ[0] if differ.size else 0} "
                                 f"({sa[f][differ[0]] if differ.size else 0!r} vs "
                                 f"{sb[f][differ[0]] if differ.size else 0!r})")
            self.assertEqual(ga["rmste_x"], gb["rmste_x"], ga["name"])

    def test_the_whole_run_from_the_first_goal_on_is_identical(self):
        # Between the goals too: the loop paused at the same index, so the samples in between are the same ones.
        a, b = self.runs
        first = a["results"][0]["first"]
        last = a["results"][-1]["last"]
        self.assertEqual((b["results"][0]["first"], b["results"][-1]["last"]), (first, last))
        sa, sb = self.segment(a, first, last), self.segment(b, first, last)
        for f in COMPARED:
            self.assertTrue(np.array_equal(sa[f], sb[f]), f)

    def test_the_learning_passes_start_where_the_goal_fixed_them(self):
        for run in self.runs:
            status = run["results"][-1]["learning_status"]
            self.assertNotIn("late", status, status)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "repeatable_lockstep", RepeatableLockstepTest)
