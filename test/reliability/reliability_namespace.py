#!/usr/bin/python3
"""rostest (issue 11 item 5): `roslaunch xystage_bringup stage.launch` while a stack runs in /xystage must be
refused with "namespace /xystage is in use by /xystage/manager at <uri>" and a non-zero exit, before it writes
a parameter or registers a node; the running stack keeps its manager (same pid), its parameters (the second
launch asks for realtime pacing, which would set /use_sim_time false) and still runs a goal. Also: the guard
ignores a registration whose node is dead (a stack killed with kill -9) and says so."""
import os
import signal
import subprocess
import sys
import time
import unittest

import rosgraph
import rospy
import rostest

import stage_testing as st

REFUSAL_TIMEOUT = 30.0  # s for the second roslaunch to give up (it parses the files, runs the guard, exits)
SECOND_LAUNCH = ["roslaunch", "xystage_bringup", "stage.launch", "pacing:=realtime", "model:=false", "viz:=false"]


def run(command, timeout):
    """Run `command` in its own session; (exit status or None when it had to be stopped, output)."""
    p = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        out, _ = p.communicate(timeout=timeout)
        return p.returncode, out
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGINT)  # without the guard the second stack runs: stop it
        try:
            out, _ = p.communicate(timeout=20.0)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            out, _ = p.communicate()
        return None, out


class NamespaceGuard(unittest.TestCase):
    def test_second_stack_in_the_same_namespace_is_refused_and_the_first_keeps_running(self):
        tally = st.Tally("namespace guard")
        client = st.trajectory_client(timeout=60.0)
        manager_pid = st.node_pid(st.NS + "/manager")
        manager_uri = rosgraph.Master(rospy.get_name()).lookupNode(st.NS + "/manager")
        self.assertIsNotNone(manager_pid)
        sim_time_before = rospy.get_param("/use_sim_time")

        started = time.monotonic()
        status, out = run(SECOND_LAUNCH, REFUSAL_TIMEOUT)
        took = time.monotonic() - started
        expected = f"namespace /xystage is in use by /xystage/manager at {manager_uri}"
        tally.case("second launch refused (non-zero exit)", status not in (None, 0),
                   f"exit status {status} after {took:.1f} s")
        tally.case("refusal names the namespace, the node and its URI", expected in out,
                   expected if expected in out else f"expected '{expected}' in:\n{out[-1500:]}")
        tally.case("no node of the second launch started", "process[" not in out,
                   "roslaunch started processes" if "process[" in out else "")
        tally.case("the first manager still runs (same pid)", st.node_pid(st.NS + "/manager") == manager_pid,
                   f"pid {manager_pid} before, {st.node_pid(st.NS + '/manager')} after")
        tally.case("parameters untouched (/use_sim_time, driver pacing)",
                   rospy.get_param("/use_sim_time") == sim_time_before and
                   rospy.get_param(st.NS + "/driver/pacing") == "lockstep",
                   f"/use_sim_time {rospy.get_param('/use_sim_time')} (was {sim_time_before}), "
                   f"pacing {rospy.get_param(st.NS + '/driver/pacing')}")
        outcome, result = st.run_goal(client, st.step_goal(x=15e-6, y=15e-6, duration=0.05), timeout=60.0)
        tally.case("a goal succeeds after the refusal", outcome == "SUCCEEDED",
                   f"{outcome}: {result.error_string if result else None}")

        # A stale registration (its node is dead, e.g. a stack killed with kill -9) does not block a namespace.
        master = rosgraph.Master("/ghost/manager")
        master.registerPublisher("/ghost_probe", "std_msgs/String", "http://localhost:1/")
        code, guard_out = run(["rosrun", "xystage_bringup", "namespace_guard", "ghost"], 20.0)
        tally.case("a dead node's registration is ignored", code == 0 and "stale" in guard_out,
                   f"exit {code}: {guard_out.strip()}")
        master.unregisterPublisher("/ghost_probe", "http://localhost:1/")

        crashed = len(st.dead_nodes(names=(st.NS + "/manager",)))
        tally.summary(crashed, f", refused in {took:.1f} s")
        self.assertEqual(tally.failures, [])


if __name__ == "__main__":
    rospy.init_node("reliability_namespace", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_namespace", NamespaceGuard, sys.argv)
