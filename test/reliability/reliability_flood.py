#!/usr/bin/python3
"""rostest and bench: a goal flood. Two client processes each send goals to the trajectory
action at a fixed rate, straight on its raw topics (no actionlib client, which hides a missing result), and
cancel one goal in ten by id right after sending it. Each counts the result messages per goal id on
`<action>/result` and reads `<action>/status` as an actionlib client does (every status array decoded).
Every goal the server accepted must get exactly one result, none may stay pending, and the manager's RSS,
some seconds after the flood, must be back within a stated bound of its value before it.

    rostest: test/reliability/reliability_flood.test (shortened: ~rate goals/s per client for ~seconds s, RSS ~settle s after)
    bench, against a stack started as the rostest does (the issue's 2 x 100 goals/s for 20 s):
      roslaunch xystage_bringup stage.launch pacing:=lockstep viz:=false model:=false
      rosrun xystage_bringup reliability_flood.py --clients 2 --rate 100 --seconds 20"""
import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time
import unittest

import rospy
from actionlib_msgs.msg import GoalID, GoalStatus, GoalStatusArray
from xystage_msgs.msg import ControllerMode, TrajectoryActionGoal, TrajectoryActionResult, TrajectoryGoal

import stage_testing as st

ACTION = st.NS + "/trajectory"
TERMINAL = {GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.REJECTED, GoalStatus.PREEMPTED, GoalStatus.RECALLED}
CANCEL_EVERY = 10        # one goal in ten is cancelled by id right after it is sent
RESULT_WAIT = 15.0       # wall s after the last goal for the last results to arrive
# RSS after the flood and the settle time must be within this of the RSS before it (the bound docs/reliability.md
# states: the server keeps ended goals for status_list_timeout, then forgets them and hands the heap back).
RSS_BOUND = 4 * 2**20
SETTLE = 10.0            # wall s after the flood before the "after" RSS is taken (the rostest: ~settle)


def flood_goal(rng):
    """A short step to a random point of the reachable range (each one preempts or replaces the one before)."""
    goal = TrajectoryGoal(type=TrajectoryGoal.STEP, axes=TrajectoryGoal.AXIS_XY, mode=ControllerMode.FEEDBACK,
                          duration=0.01)
    goal.target = [rng.uniform(5e-6, 35e-6), rng.uniform(5e-6, 35e-6)]
    return goal


def client_main(index, rate, seconds, seed, report_path):
    """One flooding process; writes what it saw, per goal id, to `report_path` (JSON)."""
    rospy.init_node(f"reliability_flood_client_{index}", anonymous=True, disable_signals=True)
    results, last_status, statuses_seen = {}, {}, [0]

    def on_result(msg):
        gid = msg.status.goal_id.id
        results.setdefault(gid, []).append((msg.status.status, msg.result.error_code, msg.result.error_string))

    def on_status(msg):
        statuses_seen[0] += 1
        for s in msg.status_list:
            last_status[s.goal_id.id] = s.status

    # unbounded subscriber queues (rospy's default): a message lost here would be lost by the client, not the server
    result_sub = rospy.Subscriber(ACTION + "/result", TrajectoryActionResult, on_result)
    status_sub = rospy.Subscriber(ACTION + "/status", GoalStatusArray, on_status)
    goal_pub = rospy.Publisher(ACTION + "/goal", TrajectoryActionGoal, queue_size=100000)
    cancel_pub = rospy.Publisher(ACTION + "/cancel", GoalID, queue_size=100000)
    st.wait_for(lambda: statuses_seen[0] > 0 and result_sub.get_num_connections() > 0 and
                status_sub.get_num_connections() > 0 and goal_pub.get_num_connections() > 0 and
                cancel_pub.get_num_connections() > 0, 60.0, f"the connections to {ACTION}")
    time.sleep(0.5)  # the server's side of the new connections
    print(f"flood client {index}: connected, flooding", file=sys.stderr, flush=True)
    rng = random.Random(seed)
    sent, cancelled = [], []
    total = int(rate * seconds)
    start = time.monotonic()
    for n in range(total):
        delay = start + n / rate - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        msg = TrajectoryActionGoal()
        msg.header.stamp = rospy.Time.now()
        msg.goal_id.id = f"flood-{os.getpid()}-{index}-{n}"
        msg.goal_id.stamp = msg.header.stamp
        msg.goal = flood_goal(rng)
        goal_pub.publish(msg)
        sent.append(msg.goal_id.id)
        if n % CANCEL_EVERY == CANCEL_EVERY - 1:
            cancel_pub.publish(GoalID(id=msg.goal_id.id))
            cancelled.append(msg.goal_id.id)
    send_time = time.monotonic() - start
    print(f"flood client {index}: {len(sent)} goals sent in {send_time:.1f} s, {len(results)} results and "
          f"{statuses_seen[0]} status arrays so far", file=sys.stderr, flush=True)
    # the last results: until every goal has one or is unknown to the server, at most RESULT_WAIT s
    deadline = time.monotonic() + RESULT_WAIT
    while time.monotonic() < deadline and any(g not in results and g in last_status for g in sent):
        time.sleep(0.05)
    time.sleep(1.0)  # a duplicate result would arrive now
    print(f"flood client {index}: {len(results)} results, {statuses_seen[0]} status arrays after "
          f"{time.monotonic() - start:.1f} s", file=sys.stderr, flush=True)
    report = dict(index=index, sent=len(sent), cancelled=len(cancelled), send_time=send_time,
                  statuses=statuses_seen[0],
                  results={g: results.get(g, []) for g in sent},
                  last_status={g: last_status.get(g) for g in sent})
    with open(report_path, "w") as out:
        json.dump(report, out)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)  # rospy's exit can hang for minutes with a connection still flooded; the report is written


def run_flood(clients, rate, seconds, settle=SETTLE):
    """Flood the running stack from `clients` processes; return what they saw and the manager's RSS."""
    st.StateWatcher().wait_alive()
    pid = st.node_pid(st.NS + "/manager")
    if pid is None:
        raise RuntimeError(f"no {st.NS}/manager node")
    time.sleep(2.0)
    rss_before = st.rss_bytes(pid)
    here = os.path.dirname(os.path.abspath(__file__))
    env = dict(os.environ, PYTHONPATH=here + os.pathsep + os.environ.get("PYTHONPATH", ""))
    folder = tempfile.TemporaryDirectory()
    paths = [os.path.join(folder.name, f"client{i}.json") for i in range(clients)]
    started = time.monotonic()
    procs = [subprocess.Popen([sys.executable, os.path.abspath(__file__), "--client-index", str(i), "--rate", str(rate),
                               "--seconds", str(seconds), "--report", paths[i]], env=env) for i in range(clients)]
    rss_peak = rss_before
    deadline = started + 60.0 + seconds + RESULT_WAIT  # a client that hangs is killed (and reports nothing)
    while any(p.poll() is None for p in procs):
        time.sleep(0.25)
        rss_peak = max(rss_peak, st.rss_bytes(pid))
        if time.monotonic() > deadline:
            for p in procs:
                if p.poll() is None:
                    p.kill()
    wall = time.monotonic() - started
    rss_end = st.rss_bytes(pid)
    time.sleep(settle)
    rss_settled = st.rss_bytes(pid)
    reports = []
    for path in paths:
        if os.path.exists(path):
            with open(path) as report:
                reports.append(json.load(report))
    folder.cleanup()
    return dict(reports=reports, clients=clients, exit_codes=[p.returncode for p in procs], wall=wall, settle=settle,
                rss_before=rss_before, rss_peak=rss_peak, rss_end=rss_end, rss_settled=rss_settled)


def summarise(seen):
    tally = st.Tally("flood")
    sent = sum(r["sent"] for r in seen["reports"])
    accepted, missing, duplicated, pending, unknown = 0, [], [], [], []
    ends, codes_without_reason = {}, []
    for r in seen["reports"]:
        for gid, got in r["results"].items():
            status = r["last_status"][gid]
            if not got and status is None:
                unknown.append(gid)  # never seen by the server (a goal lost on its way in)
                continue
            accepted += 1
            if not got:
                missing.append(f"{gid} (last status {status})")
                if status not in TERMINAL:
                    pending.append(gid)
            elif len(got) > 1:
                duplicated.append(f"{gid} x{len(got)}")
            for state, code, reason in got[:1]:
                ends[state] = ends.get(state, 0) + 1
                if state in (GoalStatus.PREEMPTED, GoalStatus.RECALLED) and not reason:
                    codes_without_reason.append(gid)
    names = {GoalStatus.SUCCEEDED: "SUCCEEDED", GoalStatus.ABORTED: "ABORTED", GoalStatus.REJECTED: "REJECTED",
             GoalStatus.PREEMPTED: "PREEMPTED", GoalStatus.RECALLED: "RECALLED"}
    tally.case("both client processes reported",
               len(seen["reports"]) == seen["clients"] and all(c == 0 for c in seen["exit_codes"]),
               f"{len(seen['reports'])} reports, exit codes {seen['exit_codes']}")
    tally.case("every goal sent reached the server", not unknown, f"{len(unknown)} of {sent} never seen: {unknown[:3]}")
    tally.case("every accepted goal got a result message", not missing,
               f"{len(missing)} of {accepted} without: {missing[:3]}")
    tally.case("no goal got two result messages", not duplicated, f"{len(duplicated)}: {duplicated[:3]}")
    tally.case("no goal stayed pending", not pending, f"{len(pending)}: {pending[:3]}")
    tally.case("every PREEMPTED or RECALLED result carries a reason", not codes_without_reason,
               f"{len(codes_without_reason)}: {codes_without_reason[:3]}")
    mib = 2**20
    grew = seen["rss_settled"] - seen["rss_before"]
    tally.case(f"manager RSS {seen['settle']:.0f} s after the flood within {RSS_BOUND / mib:.0f} MiB of before",
               grew <= RSS_BOUND,
               f"{seen['rss_before'] / mib:.1f} MiB before, {seen['rss_peak'] / mib:.1f} peak, "
               f"{seen['rss_end'] / mib:.1f} at the end, {seen['rss_settled'] / mib:.1f} {seen['settle']:.0f} s later")
    send = max((r["send_time"] for r in seen["reports"]), default=0.0)
    print(f"[reliability] flood: {sent} goals sent in {send:.1f} s by {seen['clients']} processes, "
          f"{accepted - len(missing)} of {accepted} accepted goals got their result; ends "
          + ", ".join(f"{names.get(k, k)}={v}" for k, v in sorted(ends.items())) + f"; {seen['wall']:.0f} s wall",
          flush=True)
    extra = (f", {accepted - len(missing)} of {accepted} results delivered, manager RSS "
             f"{seen['rss_before'] / mib:.1f} -> {seen['rss_peak'] / mib:.1f} (peak) -> "
             f"{seen['rss_settled'] / mib:.1f} MiB {seen['settle']:.0f} s after")
    return tally, extra


class Flood(unittest.TestCase):
    def test_every_goal_of_a_flood_gets_one_result_and_memory_returns(self):
        seen = run_flood(rospy.get_param("~clients", 2), rospy.get_param("~rate", 100.0),
                         rospy.get_param("~seconds", 10.0), rospy.get_param("~settle", SETTLE))
        st.assert_tally_and_manager(self, *summarise(seen))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--client-index", type=int)
    parser.add_argument("--clients", type=int, default=2)
    parser.add_argument("--rate", type=float, default=100.0, help="goals per wall second per client")
    parser.add_argument("--seconds", type=float, default=20.0, help="wall seconds of flood")
    parser.add_argument("--report", help="client only: where to write what it saw")
    args, _ = parser.parse_known_args(rospy.myargv()[1:])
    if args.client_index is not None:
        return client_main(args.client_index, args.rate, args.seconds, seed=2000 + args.client_index,
                           report_path=args.report)
    if any(a.startswith("--gtest_output") or a.startswith("--text") for a in sys.argv):
        import rostest
        rospy.init_node("reliability_flood", anonymous=True)
        rostest.rosrun("xystage_bringup", "reliability_flood", Flood, sys.argv)
        return 0
    rospy.init_node("reliability_flood_bench", anonymous=True)
    seen = run_flood(args.clients, args.rate, args.seconds)
    tally, extra = summarise(seen)
    tally.summary(len(st.dead_nodes((st.NS + "/manager",))), extra)
    return 1 if tally.failures else 0


if __name__ == "__main__":
    sys.exit(main())
