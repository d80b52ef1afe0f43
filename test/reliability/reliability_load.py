#!/usr/bin/python3
"""rostest and bench: many goals in a row from several client processes at once, with preemptions and
cancels mixed in. Every goal must end in a defined state, the manager's memory must stay flat, the loop
must lose no sample, and the bag the stack's own recorder (launch/record.launch, lossless_recorder) writes
must hold every sample of the run.

    rostest: test/reliability/reliability_load.test (shortened: ~clients x ~goals from the private parameters)
    bench, against a stack started with recording on (1 000 goals):
      roslaunch xystage_bringup stage.launch pacing:=lockstep viz:=false record:=true bag:=/tmp/xystage_load.bag
      rosrun xystage_bringup reliability_load.py --clients 4 --goals 250"""
import argparse
import os
import random
import subprocess
import sys
import time
import unittest

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from xystage_msgs.msg import ControllerMode, TrajectoryAction, TrajectoryGoal, TrajectoryResult

import stage_testing as st
from xystage_bringup.recording import close_recording, wait_for_recorder

RECORDER = st.NS + "/recorder"
KINDS = ("step", "sine", "circle", "preempt", "cancel", "bad")
# End state and result code a goal of each kind may end with (anything else is a failure). Any goal may be
# preempted (or recalled before it started) by another client's newer goal: the server runs one at a time.
# A goal recalled before it started carries error_code PREEMPTED and a reason, like a preempted one.
TAKEN_OVER = {("PREEMPTED", TrajectoryResult.PREEMPTED), ("RECALLED", TrajectoryResult.PREEMPTED)}
SUCCESS = {("SUCCEEDED", TrajectoryResult.SUCCESS)}
ALLOWED = {
    "step": SUCCESS | TAKEN_OVER,
    "sine": SUCCESS | TAKEN_OVER,
    "circle": SUCCESS | TAKEN_OVER,
    "preempt": SUCCESS | TAKEN_OVER,  # replaced by the same client's next goal (unless it ended first)
    "cancel": SUCCESS | TAKEN_OVER,   # cancelled (unless it ended first)
    "bad": {("ABORTED", TrajectoryResult.INVALID_GOAL)} | TAKEN_OVER,
}
NO_RESULT = -2
DONE_STATES = {GoalStatus.SUCCEEDED: "SUCCEEDED", GoalStatus.ABORTED: "ABORTED", GoalStatus.REJECTED: "REJECTED",
               GoalStatus.PREEMPTED: "PREEMPTED", GoalStatus.RECALLED: "RECALLED"}


def make_goal(kind, rng):
    if kind == "step":
        return st.step_goal(rng.uniform(5e-6, 35e-6), rng.uniform(5e-6, 35e-6), 0.01)
    if kind == "bad":
        return st.step_goal(50e-6, 20e-6, 0.01)  # beyond the 41 um travel
    if kind == "circle":
        goal = TrajectoryGoal(type=TrajectoryGoal.CIRCLE, axes=TrajectoryGoal.AXIS_XY, amplitude=5e-6,
                              frequency=1.0, cycles=2, settling_cycles=1, mode=ControllerMode.FEEDFORWARD_FEEDBACK)
        goal.offset = [20e-6, 20e-6]
        return goal
    goal = st.sine_goal(amplitude=2e-6, frequency=rng.choice((1.0, 10.0)), cycles=2,
                        mode=rng.choice((ControllerMode.FEEDBACK, ControllerMode.FEEDFORWARD_FEEDBACK)))
    goal.settling_cycles = 1
    return goal


def client_main(index, goals, seed):
    """One client process: sends `goals` goals through its own action client, tracking every goal handle
    (also the ones it replaced); prints one line per goal: GOAL <client> <n> <kind> <end state> <code>."""
    rospy.init_node(f"reliability_load_client_{index}", anonymous=True, disable_signals=True)
    client = actionlib.ActionClient(st.NS + "/trajectory", TrajectoryAction)
    st.wait_for(lambda: client.wait_for_server(rospy.Duration(0.1)), 60.0, "the trajectory action server")
    rng = random.Random(seed)

    def wait_done(handle, timeout=60.0, result_wait=10.0):
        """(end state, result code). The end state is the server's terminal status; the code is NO_RESULT when
        that status arrived but the result message did not follow within `result_wait` s (rospy's cancel of a goal
        that ended meanwhile, see docs/reliability.md)."""
        deadline, terminal_since = time.monotonic() + timeout, None
        while time.monotonic() < deadline:
            comm = handle.get_comm_state()
            if comm == actionlib.CommState.DONE:
                result = handle.get_result()
                return DONE_STATES.get(handle.get_goal_status(), "UNKNOWN"), (result.error_code if result else -1)
            if comm == actionlib.CommState.LOST:  # dropped from the server's status list before it was seen
                return "LOST", -1
            if comm == actionlib.CommState.WAITING_FOR_RESULT and handle.get_goal_status() in DONE_STATES:
                terminal_since = terminal_since or time.monotonic()
                if time.monotonic() - terminal_since > result_wait:
                    return DONE_STATES[handle.get_goal_status()], NO_RESULT
            time.sleep(0.01)
        return "TIMEOUT", -1

    for n in range(goals):
        kind = rng.choice(KINDS)
        handle = client.send_goal(make_goal(kind, rng))
        if kind in ("preempt", "cancel"):
            # let it start (accepted, often moving) before replacing or cancelling it
            st.wait_for(lambda: handle.get_comm_state() != actionlib.CommState.WAITING_FOR_GOAL_ACK, 60.0, "goal ack")
            time.sleep(rng.uniform(0.0, 0.1))
            if kind == "cancel":
                # rospy's ClientGoalHandle.cancel() moves even a finished goal back to WAITING_FOR_CANCEL_ACK,
                # and its result never comes again: cancel only what has not ended (a small race remains).
                if handle.get_comm_state() != actionlib.CommState.DONE:
                    handle.cancel()
            else:
                follow = client.send_goal(st.step_goal(20e-6, 20e-6, 0.01))
                state, code = wait_done(handle)
                print(f"GOAL {index} {n} {kind} {state} {code}", flush=True)
                kind, handle = "step", follow
        state, code = wait_done(handle)
        print(f"GOAL {index} {n} {kind} {state} {code}", flush=True)
    return 0


def run_load(clients, goals):
    """Drive the load from `clients` processes against the running stack; return what was seen."""
    state = st.StateWatcher()
    st.trajectory_client()
    if not rospy.has_param(RECORDER + "/bag"):
        raise RuntimeError(f"no recorder {RECORDER}: start the stack with record:=true")
    bag = rospy.get_param(RECORDER + "/bag")
    wait_for_recorder(RECORDER, st.NS + "/samples", 60.0)
    first = state.wait_alive()
    pid = st.node_pid(st.NS + "/manager")
    rss, rate = [st.rss_bytes(pid)], []
    here = os.path.dirname(os.path.abspath(__file__))
    env = dict(os.environ, PYTHONPATH=here + os.pathsep + os.environ.get("PYTHONPATH", ""))
    started = time.monotonic()
    procs = [subprocess.Popen([sys.executable, os.path.abspath(__file__), "--client-index", str(i), "--goals", str(goals)],
                              stdout=subprocess.PIPE, text=True, env=env) for i in range(clients)]
    last_index, last_time = first.sample_index, time.monotonic()
    while any(p.poll() is None for p in procs):
        time.sleep(1.0)
        rss.append(st.rss_bytes(pid))
        now_index, now_time = state.latest.sample_index, time.monotonic()
        rate.append((now_index - last_index) / (now_time - last_time))
        last_index, last_time = now_index, now_time
    wall = time.monotonic() - started
    lines = []
    for p in procs:
        lines += [line.split() for line in p.stdout.read().splitlines() if line.startswith("GOAL")]
    time.sleep(1.0)
    last = state.wait_alive()
    rss.append(st.rss_bytes(pid))
    # the stack's recorder: wait until it has written everything up to now, stop it, read the bag back
    close_recording(RECORDER, bag, last.sample_index, 300.0)
    samples, gaps, blocks = st.sample_gaps(bag)
    # The run is what follows the first state seen (a lockstep loop paused while idle ran that sample before the
    # recorder subscribed, and runs the next one with the first goal).
    covered = bool(blocks) and blocks[0][0] <= first.sample_index + 1 and blocks[-1][0] + blocks[-1][1] >= last.sample_index
    return dict(lines=lines, expected=clients * goals, rss=rss, rate=rate, first=first, last=last, samples=samples,
                gaps=gaps, covered=covered, bag=bag, wall=wall, exit_codes=[p.returncode for p in procs],
                span=(blocks[0][0], blocks[-1][0] + blocks[-1][1]) if blocks else (0, 0))


def summarise(seen):
    tally = st.Tally("load")
    ends = {}
    wrong, missing = [], []
    for _, _, _, kind, end, code in seen["lines"]:
        ends[(kind, end)] = ends.get((kind, end), 0) + 1
        if int(code) == NO_RESULT:
            missing.append(f"{kind} -> {end}")
            if end not in {state for state, _ in ALLOWED[kind]}:
                wrong.append(f"{kind} -> {end} (no result message)")
        elif (end, int(code)) not in ALLOWED[kind]:
            wrong.append(f"{kind} -> {end}/{code}")
    tally.case("every goal reported", len(seen["lines"]) >= seen["expected"],
               f"{len(seen['lines'])} goal handles for {seen['expected']} goals")
    tally.case("every goal ended in a defined state with the matching result code", not wrong,
               f"{len(wrong)} not: {wrong[:5]}")
    print(f"[reliability] load: {len(missing)} goals ended (terminal status seen) without their result message "
          f"reaching the client within 60 s: {missing[:5]}", flush=True)
    tally.case("client processes exited 0", all(c == 0 for c in seen["exit_codes"]), str(seen["exit_codes"]))
    quarter = max(1, len(seen["rss"]) // 4)
    early, late = max(seen["rss"][:quarter]), max(seen["rss"][-quarter:])
    tally.case("manager memory flat (late max <= early max + 8 MiB)", late <= early + 8 * 2**20,
               f"{early / 2**20:.1f} MiB -> {late / 2**20:.1f} MiB")
    missed = seen["last"].missed_deadlines - seen["first"].missed_deadlines
    lost = seen["last"].lost_samples - seen["first"].lost_samples
    tally.case("loop lost no sample", lost == 0, f"{lost} lost, {missed} deadlines missed")
    tally.case("no fault during the run", (seen["last"].fault_flags & 0xFF) == 0, f"flags 0x{seen['last'].fault_flags:x}")
    tally.case("recorded bag has no gap and covers the run", not seen["gaps"] and seen["covered"],
               f"{seen['samples']} samples, indices {seen['span'][0]}..{seen['span'][1]} for the run "
               f"{seen['first'].sample_index}..{seen['last'].sample_index}, gaps {seen['gaps'][:3]}")
    rates = seen["rate"]
    if rates:
        q = max(1, len(rates) // 4)
        print(f"[reliability] load: loop rate (samples per wall second) first quarter "
              f"{sum(rates[:q]) / q:.0f}, last quarter {sum(rates[-q:]) / q:.0f}; {seen['wall']:.0f} s wall; "
              f"{missed} deadlines missed", flush=True)
    print("[reliability] load: end states " + ", ".join(f"{k[0]}/{k[1]}={v}" for k, v in sorted(ends.items())),
          flush=True)
    extra = (f", {len(seen['lines'])} goal handles ({len(missing)} without result message), {seen['samples']} "
             f"samples recorded without gap, manager RSS {early / 2**20:.1f} MiB early, {late / 2**20:.1f} MiB late")
    return tally, extra


class Load(unittest.TestCase):
    def test_many_goals_from_several_clients_end_defined_and_lose_nothing(self):
        bag = rospy.get_param(RECORDER + "/bag", "")
        # the recording of a run is ~1 GB: never leave it behind, whatever happens
        self.addCleanup(lambda: [os.remove(f) for f in (bag, bag + ".active") if bag and os.path.exists(f)])
        seen = run_load(rospy.get_param("~clients", 3), rospy.get_param("~goals", 20))
        st.assert_tally_and_manager(self, *summarise(seen))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--client-index", type=int)
    parser.add_argument("--clients", type=int, default=4)
    parser.add_argument("--goals", type=int, default=250, help="goals per client")
    args, _ = parser.parse_known_args(rospy.myargv()[1:])
    if args.client_index is not None:
        return client_main(args.client_index, args.goals, seed=1000 + args.client_index)
    if any(a.startswith("--gtest_output") or a.startswith("--text") for a in sys.argv):
        import rostest
        rospy.init_node("reliability_load", anonymous=True)
        rostest.rosrun("xystage_bringup", "reliability_load", Load, sys.argv)
        return 0
    rospy.init_node("reliability_load_bench", anonymous=True)
    seen = run_load(args.clients, args.goals)
    tally, extra = summarise(seen)
    tally.summary(len(st.dead_nodes((st.NS + "/manager",))), extra)
    print(f"bag: {seen['bag']}")
    return 1 if tally.failures else 0


if __name__ == "__main__":
    sys.exit(main())
