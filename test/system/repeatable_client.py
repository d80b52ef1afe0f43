#!/usr/bin/python3
"""The client of test/system/repeatable_lockstep.test: waits `--delays` wall seconds before each goal (a 0.3 s XY step
to 15 um, a 10 Hz 5 um p-p FF+FB sine on X, a short learning goal), keeps every sample the driver publishes from
before the first goal on, and writes them with the goals' results to `--out` (numpy .npz).

    repeatable_client.py --out /tmp/run.npz --delays 0.5 0.5 0.5

Needs a lockstep stack (stage.launch pacing:=lockstep) on ROS_MASTER_URI."""
import argparse
import json
import sys
import threading
import time

import numpy as np
import rospy
from actionlib_msgs.msg import GoalStatus
from xystage_msgs.msg import SampleBlock, TrajectoryGoal

from xystage_bringup import goals
from xystage_bringup.action_client import TrajectoryClient, wait_wall

NS = "/xystage"
GOAL_TIMEOUT = 120.0   # wall s
FIELDS = ("reference_x", "reference_y", "position_x", "position_y", "command_x", "command_y", "feedforward_x",
          "feedforward_y", "mode_x", "mode_y", "flags")


def goal_sequence():
    """(name, goal): what the client sends, in order."""
    step = goals.step([15e-6, 15e-6], "xy", "fb", duration=0.3)
    sine = goals.periodic("sine", 2.5e-6, 10.0, [goals.CENTRE, goals.CENTRE], "x", "ff+fb", cycles=4,
                          settling_cycles=1)
    learn = goals.periodic("sine", 2.5e-6, 10.0, [goals.CENTRE, goals.CENTRE], "x", "ff+fb", cycles=3,
                           settling_cycles=1)
    learn = goals.learning(learn, 2, save=False)
    return [("step", step), ("sine", sine), ("learning", learn)]


def as_array(values):
    """rospy hands uint8[] over as bytes."""
    return np.frombuffer(values, dtype=np.uint8) if isinstance(values, bytes) else np.asarray(values)


class SampleKeeper:
    """Every SampleBlock, keyed by its first index (a lossless lockstep stream: no gaps expected)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.blocks = {}
        self.problems = []
        self.subscriber = rospy.Subscriber(NS + "/samples", SampleBlock, self.on_block, queue_size=100000)

    def on_block(self, block):
        if block.lost_before or block.skipped_before:
            self.problems.append(f"block at {block.first_index}: lost {block.lost_before}, "
                                 f"skipped {block.skipped_before}")
        with self.lock:
            self.blocks[block.first_index] = {f: as_array(getattr(block, f)) for f in FIELDS}

    def last_index(self):
        with self.lock:
            if not self.blocks:
                return -1
            first = max(self.blocks)
            return first + len(self.blocks[first]["flags"]) - 1

    def span(self, first, last):
        """Arrays of every sample first..last (inclusive); ValueError when one is missing."""
        with self.lock:
            starts = sorted(self.blocks)
            out = {f: [] for f in FIELDS}
            expected = None
            for s in starts:
                n = len(self.blocks[s]["flags"])
                if s + n - 1 < first or s > last:
                    continue
                if expected is not None and s != expected:
                    raise ValueError(f"samples {expected}..{s - 1} missing")
                lo, hi = max(first, s) - s, min(last, s + n - 1) - s + 1
                if expected is None and s + lo != first:
                    raise ValueError(f"samples from {first} missing (first kept: {s + lo})")
                for f in FIELDS:
                    out[f].append(self.blocks[s][f][lo:hi])
                expected = s + n
        arrays = {f: np.concatenate(v) if v else np.array([]) for f, v in out.items()}
        if len(arrays["flags"]) != last - first + 1:
            raise ValueError(f"{len(arrays['flags'])} samples kept of {last - first + 1} ({first}..{last})")
        return arrays


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True)
    parser.add_argument("--delays", type=float, nargs="+", required=True,
                        help="wall s to wait before each goal (the last value repeats)")
    args = parser.parse_args(rospy.myargv()[1:])
    rospy.init_node("repeatable_client", anonymous=True, disable_signals=True)
    keeper = SampleKeeper()
    client = TrajectoryClient(NS + "/trajectory")
    client.wait_for_server(90.0)
    if not wait_wall(lambda: keeper.subscriber.get_num_connections() > 0, 30.0):
        sys.exit("no connection to " + NS + "/samples")
    results = []
    for i, (name, goal) in enumerate(goal_sequence()):
        time.sleep(args.delays[min(i, len(args.delays) - 1)])
        state, result = client.run(goal, GOAL_TIMEOUT)
        if state != GoalStatus.SUCCEEDED:
            sys.exit(f"{name}: state {state}: {result.error_string if result else 'no result'}")
        results.append({"name": name, "first": result.trajectory_first_index, "last": result.window_last_index,
                        "learning_status": result.learning_status,
                        "rmste_x": result.rms_tracking_error[0], "rmste_y": result.rms_tracking_error[1]})
    end = results[-1]["last"]
    # The driver publishes the block it has filled so far when the loop pauses.
    if not wait_wall(lambda: keeper.last_index() >= end, 60.0, 0.05):
        sys.exit(f"samples up to {end} did not arrive (last {keeper.last_index()})")
    with keeper.lock:
        first_kept = min(keeper.blocks)
    arrays = keeper.span(first_kept, end)
    np.savez(args.out, first=first_kept, results=json.dumps(results), problems=json.dumps(keeper.problems),
             **arrays)
    rospy.signal_shutdown("done")


if __name__ == "__main__":
    main()
