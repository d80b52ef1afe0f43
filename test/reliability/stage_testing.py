"""Shared helpers for the reliability rostests: wall-clock waits that say why they timed out, goal builders
in SI units, and a tally that prints how many cases of a class were tried and how they ended.

The stack runs on sim time (lockstep pacing), so every timeout here is measured on the wall clock."""
import math
import time

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from std_msgs.msg import Float64
from xystage_msgs.msg import ControllerMode, StageState, TrajectoryAction, TrajectoryGoal, TrajectoryResult

NS = "/xystage"
TRAVEL = 41e-6  # m
TERMINAL_STATES = {
    GoalStatus.SUCCEEDED: "SUCCEEDED", GoalStatus.ABORTED: "ABORTED", GoalStatus.REJECTED: "REJECTED",
    GoalStatus.PREEMPTED: "PREEMPTED", GoalStatus.RECALLED: "RECALLED",
}


class WaitTimeout(AssertionError):
    pass


def wait_for(predicate, timeout, why):
    """Poll predicate() until true; raise WaitTimeout(why) after `timeout` wall-clock seconds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.01)
    raise WaitTimeout(f"timed out after {timeout:.0f} s waiting for {why}")


_advance = []


def advance(seconds, timeout=10.0):
    """Ask the driver for `seconds` of loop time: a lockstep loop that pauses while idle (lockstep_idle pause) runs
    only when something asks (a goal, a request, this). Waits (wall) for the connection the first time."""
    if not _advance:
        _advance.append(rospy.Publisher(NS + "/driver/advance", Float64, queue_size=10))
        wait_for(lambda: _advance[0].get_num_connections() > 0, timeout, f"a subscriber of {NS}/driver/advance")
    _advance[0].publish(Float64(seconds))


class StateWatcher:
    """Keeps the latest StageState and counts the states seen (the stage is alive while they arrive)."""

    def __init__(self):
        self.latest = None
        self.count = 0
        self._sub = rospy.Subscriber(NS + "/state", StageState, self._on_state, queue_size=10)

        self._hold = None
        self.max_hold_deviation = 0.0

    def _on_state(self, msg):
        self.latest = msg
        self.count += 1
        if self._hold is not None:
            deviation = max(abs(r - h) for r, h in zip(msg.reference, self._hold))
            self.max_hold_deviation = max(self.max_hold_deviation, deviation)

    def watch_hold(self, point, timeout=30.0):
        """Wait until the reference sits at `point` (m, x y), then track the largest distance of the reference
        from it over every state that arrives. States reach a subscriber late, so a state taken right after
        a goal's result may still show the goal's motion: waiting for the point itself skips them."""
        wait_for(lambda: self.latest is not None and
                 max(abs(r - p) for r, p in zip(self.latest.reference, point)) < 1e-12,
                 timeout, f"the reference to hold at {point}")
        self._hold = list(self.latest.reference)
        self.max_hold_deviation = 0.0

    def wait_past(self, stamp, timeout=30.0):
        """Wait for a state taken at loop time `stamp` or later (rospy.Time); return it."""
        wait_for(lambda: self.latest is not None and self.latest.header.stamp >= stamp, timeout,
                 f"a {NS}/state stamped {stamp.to_sec():.3f} s or later")
        return self.latest

    def wait_alive(self, timeout=30.0, states=5):
        start = self.count
        wait_for(lambda: self.count >= start + states, timeout, f"{states} new {NS}/state messages")
        return self.latest


def trajectory_client(timeout=60.0):
    client = actionlib.SimpleActionClient(NS + "/trajectory", TrajectoryAction)
    if not client.wait_for_server(rospy.Duration(0)) and not _wait_server(client, timeout):
        raise WaitTimeout(f"action server {NS}/trajectory did not come up within {timeout:.0f} s")
    return client


def _wait_server(client, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if client.wait_for_server(rospy.Duration(0.1)):
            return True
        time.sleep(0.05)
    return False


def run_goal(client, goal, timeout=120.0):
    """Send goal, wait (wall clock) for a terminal state; return (state name, result)."""
    client.send_goal(goal)
    wait_for(lambda: client.get_state() in TERMINAL_STATES, timeout, "the goal to reach a terminal state")
    try:  # status and result are two topics: the status can announce the end before the result message arrives
        wait_for(lambda: client.get_result() is not None, 5.0, "the result message")
    except WaitTimeout:
        pass
    return TERMINAL_STATES[client.get_state()], client.get_result()


def step_goal(x=20e-6, y=20e-6, duration=0.05, mode=ControllerMode.FEEDBACK, axes=TrajectoryGoal.AXIS_XY):
    goal = TrajectoryGoal(type=TrajectoryGoal.STEP, axes=axes, mode=mode, duration=duration)
    goal.target = [x, y]
    return goal


def sine_goal(amplitude=2.5e-6, frequency=10.0, cycles=3, offset=(20e-6, 20e-6),
              mode=ControllerMode.FEEDBACK, axes=TrajectoryGoal.AXIS_X):
    goal = TrajectoryGoal(type=TrajectoryGoal.SINE, axes=axes, mode=mode, amplitude=amplitude,
                          frequency=frequency, cycles=cycles)
    goal.offset = list(offset)
    return goal


def finite(values):
    return all(math.isfinite(v) for v in values)


class Tally:
    """Counts the cases of one reliability class and prints one summary line CI logs can show."""

    def __init__(self, name):
        self.name = name
        self.tried = 0
        self.failures = []

    def case(self, label, ok, detail=""):
        self.tried += 1
        if not ok:
            self.failures.append(f"{label}: {detail}")
        print(f"[reliability] {self.name}: {'ok  ' if ok else 'FAIL'} {label} {detail}", flush=True)

    def summary(self, crashed, extra=""):
        """`crashed`: processes of the stack found dead after the cases (the caller checks)."""
        line = (f"[reliability] {self.name}: {self.tried} cases tried, {len(self.failures)} failed, "
                f"{crashed} crashed{extra}")
        print(line, flush=True)
        return line


def assert_tally_and_manager(test, tally, extra=""):
    """Print `tally`'s summary (with `extra`) and fail `test` when the manager crashed or a case failed."""
    crashed = dead_nodes((NS + "/manager",))
    tally.summary(len(crashed), extra)
    test.assertEqual(crashed, [])
    test.assertEqual(tally.failures, [], "\n".join(tally.failures))


def dead_nodes(names=(NS + "/manager", NS + "/model")):
    """Names of the stack's nodes that no longer answer rosnode ping (a crash)."""
    import rosnode
    return [name for name in names if not rosnode.rosnode_ping(name, max_count=1, verbose=False)]


def node_pid(name):
    """PID of a ROS node (through its XML-RPC getPid), or None."""
    import rosgraph
    import xmlrpc.client
    try:
        uri = rosgraph.Master(rospy.get_name()).lookupNode(name)
    except rosgraph.MasterError:
        return None
    code, _, pid = xmlrpc.client.ServerProxy(uri).getPid(rospy.get_name())
    return pid if code == 1 else None


def rss_bytes(pid):
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def sample_gaps(bag_path, topic=NS + "/samples"):
    """Read every SampleBlock of a bag; return (samples, gaps, blocks): gaps lists (expected, got) first indices,
    blocks (first_index, count, lost_before, length of position_x, skipped_before), sorted. Indices the real-time
    loop skipped on purpose (skipped_before: the wall-clock grid) are not gaps.

    Only each block's header fields are decoded (raw read): a 1 000-goal bag holds ~10^8 samples. A bag cut
    short (recorder killed) must be reindexed first; the blocks up to the cut are checked."""
    import struct
    import rosbag
    blocks = []
    with rosbag.Bag(bag_path) as bag:
        for _, raw, _ in bag.read_messages(topics=[topic], raw=True):
            data = raw[1]
            frame_length = struct.unpack_from("<I", data, 12)[0]   # Header: seq, stamp (2 x uint32), frame_id
            offset = 16 + frame_length
            first, _, count, lost, skipped = struct.unpack_from("<QdIQQ", data, offset)
            offset += 36
            for _ in range(2):  # skip reference_x, reference_y (uint32 length + float64s)
                offset += 4 + 8 * struct.unpack_from("<I", data, offset)[0]
            length = struct.unpack_from("<I", data, offset)[0]     # position_x
            blocks.append((first, count, lost, length, skipped))
    blocks.sort()
    gaps = []
    samples = 0
    for (first, count, lost, length, _), following in zip(blocks, blocks[1:] + [None]):
        samples += count
        if length != count:
            gaps.append((first, f"block claims {count} samples, holds {length}"))
        if lost:
            gaps.append((first, f"{lost} samples lost before this block"))
        if following is not None and following[0] != first + count + following[4]:
            gaps.append((first + count, following[0]))
    return samples, gaps, blocks
