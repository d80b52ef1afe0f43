#!/usr/bin/python3
"""rostest and bench: many goals in a row from several client processes at once, with preemptions and
cancels mixed in. Every goal must end in a defined state, the manager's memory and the loop's timing must
stay flat, and the recorded bag must hold every sample.

    reliability_load.py                       (rostest; ~clients x goals from the private params)
    reliability_load.py --clients 4 --goals 250  (bench against a running stack: 1 000 goals)"""
import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import rospy
from xystage_msgs.msg import ControllerMode, TrajectoryGoal

import stage_testing as st


def client_main(index, goals, seed):
    """One client process: sends `goals` goals; prints one line per goal with its end state."""
    rospy.init_node(f"reliability_load_client_{index}", anonymous=True, disable_signals=True)
    client = st.trajectory_client()
    rng = random.Random(seed)
    for n in range(goals):
        kind = rng.choice(("step", "sine", "preempt", "cancel", "bad"))
        if kind == "step":
            goal = st.step_goal(rng.uniform(5e-6, 35e-6), rng.uniform(5e-6, 35e-6), 0.01)
        elif kind == "bad":
            goal = st.step_goal(50e-6, 20e-6, 0.01)
        else:
            goal = st.sine_goal(amplitude=2e-6, frequency=rng.choice((1.0, 10.0)), cycles=2,
                                mode=rng.choice((ControllerMode.FEEDBACK, ControllerMode.FEEDFORWARD_FEEDBACK)))
        client.send_goal(goal)
        if kind in ("preempt", "cancel"):
            time.sleep(rng.uniform(0.0, 0.05))
            if kind == "cancel":
                client.cancel_goal()
            else:
                client.send_goal(st.step_goal(20e-6, 20e-6, 0.01))
        try:
            st.wait_for(lambda: client.get_state() in st.TERMINAL_STATES, 120.0, "a terminal state")
            state = st.TERMINAL_STATES[client.get_state()]
            result = client.get_result()
            code = result.error_code if result is not None else -1
        except st.WaitTimeout:
            state, code = "TIMEOUT", -1
        print(f"GOAL {index} {n} {kind} {state} {code}", flush=True)
    return 0


def run_load(clients, goals, bag_dir):
    """Drive the load from `clients` processes; return a dict of what was seen."""
    state = st.StateWatcher()
    st.trajectory_client()
    first = state.wait_alive()
    pid = st.node_pid(st.NS + "/manager")
    bag = os.path.join(bag_dir, "load.bag")
    recorder = subprocess.Popen(["rosbag", "record", "--quiet", "-O", bag, st.NS + "/samples",
                                 "__name:=reliability_load_recorder"])
    time.sleep(2.0)
    rss = [st.rss_bytes(pid)] if pid else []
    procs = [subprocess.Popen([sys.executable, __file__, "--client-index", str(i), "--goals", str(goals)],
                              stdout=subprocess.PIPE, text=True) for i in range(clients)]
    lines = []
    while any(p.poll() is None for p in procs):
        time.sleep(1.0)
        if pid:
            rss.append(st.rss_bytes(pid))
    for p in procs:
        lines += [line.split() for line in p.stdout.read().splitlines() if line.startswith("GOAL")]
    last = state.wait_alive()
    time.sleep(1.0)
    recorder.send_signal(signal.SIGINT)
    recorder.wait(timeout=60)
    samples, gaps, _ = st.sample_gaps(bag)
    return dict(lines=lines, expected=clients * goals, rss=rss, first=first, last=last, samples=samples,
                gaps=gaps, exit_codes=[p.returncode for p in procs])


def summarise(seen):
    tally = st.Tally("load")
    ends = {}
    for _, _, kind, end, code in seen["lines"]:
        ends[(kind, end)] = ends.get((kind, end), 0) + 1
    undefined = [l for l in seen["lines"] if l[3] == "TIMEOUT"]
    bad_accepted = [l for l in seen["lines"] if l[2] == "bad" and l[3] == "SUCCEEDED"]
    tally.case("every goal reported", len(seen["lines"]) == seen["expected"],
               f"{len(seen['lines'])} of {seen['expected']}")
    tally.case("every goal ended in a defined state", not undefined, f"{len(undefined)} timed out")
    tally.case("no out-of-travel goal succeeded", not bad_accepted, f"{len(bad_accepted)} accepted")
    tally.case("client processes exited 0", all(c == 0 for c in seen["exit_codes"]), str(seen["exit_codes"]))
    if len(seen["rss"]) >= 4:
        quarter = max(1, len(seen["rss"]) // 4)
        early, late = max(seen["rss"][:quarter]), max(seen["rss"][-quarter:])
        tally.case("manager memory flat (late max <= early max + 16 MiB)", late <= early + 16 * 2**20,
                   f"{early / 2**20:.1f} MiB -> {late / 2**20:.1f} MiB")
    missed = seen["last"].missed_deadlines - seen["first"].missed_deadlines
    lost = seen["last"].lost_samples - seen["first"].lost_samples
    tally.case("loop lost no sample", lost == 0, f"{lost} lost, {missed} deadlines missed")
    tally.case("recorded bag has no gap", not seen["gaps"] and seen["samples"] > 0,
               f"{seen['samples']} samples, gaps {seen['gaps'][:3]}")
    print("[reliability] load: end states " + ", ".join(f"{k[0]}/{k[1]}={v}" for k, v in sorted(ends.items())))
    return tally


class Load(unittest.TestCase):
    def test_many_goals_from_several_clients_end_defined_and_lose_nothing(self):
        clients = rospy.get_param("~clients", 3)
        goals = rospy.get_param("~goals", 20)
        with tempfile.TemporaryDirectory() as bag_dir:
            seen = run_load(clients, goals, bag_dir)
        tally = summarise(seen)
        crashed = st.dead_nodes((st.NS + "/manager",))
        tally.summary(len(crashed), f", {seen['samples']} samples recorded")
        self.assertEqual(crashed, [])
        self.assertEqual(tally.failures, [], "\n".join(tally.failures))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--client-index", type=int)
    parser.add_argument("--clients", type=int, default=4)
    parser.add_argument("--goals", type=int, default=250)
    args, _ = parser.parse_known_args(rospy.myargv()[1:])
    if args.client_index is not None:
        return client_main(args.client_index, args.goals, seed=1000 + args.client_index)
    if any(a.startswith("--gtest_output") or a.startswith("--text") for a in sys.argv):
        import rostest
        rospy.init_node("reliability_load", anonymous=True)
        rostest.rosrun("xystage_bringup", "reliability_load", Load, sys.argv)
        return 0
    rospy.init_node("reliability_load_bench", anonymous=True)
    with tempfile.TemporaryDirectory() as bag_dir:
        seen = run_load(args.clients, args.goals, bag_dir)
    tally = summarise(seen)
    tally.summary(len(st.dead_nodes((st.NS + "/manager",))), f", {seen['samples']} samples recorded")
    return 1 if tally.failures else 0


if __name__ == "__main__":
    sys.exit(main())
