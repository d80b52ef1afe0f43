"""A Trajectory action client that waits in wall-clock time (so that it works the same under lockstep
sim time, where /clock may run 100x faster than the wall, or stall) and formats results for humans."""
import logging
import math
import threading
import time

import actionlib
import rospy
from actionlib.action_client import CommState
from actionlib_msgs.msg import GoalStatus
from xystage_msgs.msg import TrajectoryAction, TrajectoryResult

RESULT_NAMES = {TrajectoryResult.SUCCESS: "SUCCESS", TrajectoryResult.INVALID_GOAL: "INVALID_GOAL",
                TrajectoryResult.PREEMPTED: "PREEMPTED", TrajectoryResult.FAULT: "FAULT",
                TrajectoryResult.NOT_READY: "NOT_READY"}
STATE_NAMES = {GoalStatus.PENDING: "PENDING", GoalStatus.ACTIVE: "ACTIVE", GoalStatus.PREEMPTED: "PREEMPTED",
               GoalStatus.SUCCEEDED: "SUCCEEDED", GoalStatus.ABORTED: "ABORTED", GoalStatus.REJECTED: "REJECTED",
               GoalStatus.RECALLED: "RECALLED", GoalStatus.LOST: "LOST"}
TERMINAL = {GoalStatus.PREEMPTED, GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.REJECTED,
            GoalStatus.RECALLED, GoalStatus.LOST}


class _DropUntrackedTransitions(logging.Filter):
    """actionlib's SimpleActionClient logs an error for every status update of a goal handle it is not
    tracking (an earlier goal, or a new goal answered before send_goal() returned); TrajectoryClient does
    not depend on those transitions (see run()), and the messages bury the output of a suite of goals."""

    def filter(self, record):
        return "goal handle that we're not tracking" not in record.getMessage()


logging.getLogger("rosout").addFilter(_DropUntrackedTransitions())


class ServerUnavailable(RuntimeError):
    pass


class TrajectoryClient:
    def __init__(self, action_name: str):
        self.action_name = action_name
        self.client = actionlib.SimpleActionClient(action_name, TrajectoryAction)

    def wait_for_server(self, timeout: float) -> None:
        """Raise ServerUnavailable naming the action when it does not appear within `timeout` wall s."""
        # actionlib's own timeout runs on ROS time, which stands still until the driver publishes /clock
        # under lockstep: wait on a helper thread and bound the wait in wall-clock time instead.
        waiter = threading.Thread(target=self.client.wait_for_server, daemon=True)
        waiter.start()
        waiter.join(timeout)
        if waiter.is_alive():
            raise ServerUnavailable(f"action server {self.action_name} did not appear within {timeout:.0f} s "
                                f"(is the stack up? roslaunch xystage_bringup stage.launch)")
        self._wait_for_goal_subscribers(min(timeout, 10.0))

    def _wait_for_goal_subscribers(self, timeout: float) -> None:
        """Until every node subscribed to <action>/goal (the server, a recorder) is connected to this client:
        a goal published earlier would not reach a recorder that is still connecting, and the bag would
        hold its result without the goal."""
        import rosgraph
        topic = rospy.resolve_name(self.action_name + "/goal")
        publisher = self.client.action_client.pub_goal
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            _, subscribers, _ = rosgraph.Master(rospy.get_name()).getSystemState()
            wanted = len(dict(subscribers).get(topic, []))
            if publisher.get_num_connections() >= wanted:
                return
            time.sleep(0.05)
        rospy.logwarn("%s: not every subscriber of %s connected within %.0f s", rospy.get_name(), topic, timeout)

    def run(self, goal, timeout: float = 0.0, feedback=None):
        """Send `goal`, call feedback(msg) on every feedback, wait for a terminal state.

        Returns (goal status, result or None). timeout in wall s, 0 = no limit; on timeout the goal is
        cancelled and TimeoutError raised."""
        self.client.send_goal(goal, feedback_cb=feedback)
        # Watch the goal handle's own state machine, not SimpleActionClient's: when the server answers before
        # send_goal() has stored the new handle (a goal rejected at once), SimpleActionClient drops that
        # transition ("a goal handle that we're not tracking") and would wait forever.
        handle = self.client.gh
        deadline = time.monotonic() + timeout if timeout > 0 else math.inf
        while handle.get_comm_state() != CommState.DONE:
            if time.monotonic() > deadline:
                self.client.cancel_goal()
                raise TimeoutError(f"goal did not finish within {timeout:.0f} s; cancelled")
            time.sleep(0.01)
        result = handle.get_result()
        return handle.get_goal_status(), result


def format_result(state: int, result) -> str:
    lines = [f"state {STATE_NAMES.get(state, state)}"]
    if result is None:
        lines.append("no result received")
        return "\n".join(lines)
    lines[0] += f", error_code {RESULT_NAMES.get(result.error_code, result.error_code)}"
    if result.error_string:
        lines.append(f"reason: {result.error_string}")
    if result.sample_count:
        lines.append(f"window: samples {result.window_first_index}..{result.window_last_index} "
                     f"({result.sample_count} samples, {result.window_start:.4f}..{result.window_end:.4f} s of the "
                     f"trajectory), move started at sample {result.trajectory_first_index}; missed deadlines "
                     f"{result.missed_deadlines}, lost samples {result.lost_samples}")
        for axis, name in enumerate("XY"):
            lines.append(f"{name}: MTE {result.max_tracking_error[axis]*1e9:9.2f} nm   "
                         f"RMSTE {result.rms_tracking_error[axis]*1e9:9.3f} nm")
        if result.max_contour_error or result.rms_contour_error:
            lines.append(f"contour error: max {result.max_contour_error*1e9:.2f} nm, "
                         f"rms {result.rms_contour_error*1e9:.3f} nm")
        for axis, name in enumerate("XY"):
            if result.time_constant[axis] or result.rise_time[axis]:
                lines.append(f"{name} step: time constant {result.time_constant[axis]*1e3:.3f} ms, rise "
                             f"{result.rise_time[axis]*1e3:.3f} ms, overshoot {100*result.overshoot[axis]:.2f} %, "
                             f"2 % settling {result.settling_time[axis]*1e3:.3f} ms, steady-state error "
                             f"{result.steady_state_error[axis]*1e9:.2f} nm")
    return "\n".join(lines)


def exit_code(state: int, result) -> int:
    """0 on success; 2 rejected/invalid goal, 3 aborted (fault, not ready), 4 preempted, 5 anything else."""
    if state == GoalStatus.SUCCEEDED and result is not None and result.error_code == TrajectoryResult.SUCCESS:
        return 0
    if state == GoalStatus.REJECTED or (result is not None and result.error_code == TrajectoryResult.INVALID_GOAL):
        return 2
    if state == GoalStatus.ABORTED:
        return 3
    if state in (GoalStatus.PREEMPTED, GoalStatus.RECALLED):
        return 4
    return 5
