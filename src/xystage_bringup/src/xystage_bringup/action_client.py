"""A Trajectory action client that waits in wall-clock time (so that it works the same under lockstep
sim time, where /clock may run 100x faster than the wall, or stall), the exit codes of the command-line
tools, and the formatting of results for humans."""
import logging
import math
import time

import actionlib
import rospy
from actionlib.action_client import CommState
from actionlib_msgs.msg import GoalStatus
from xystage_msgs.msg import TrajectoryAction, TrajectoryGoal, TrajectoryResult

RESULT_NAMES = {TrajectoryResult.SUCCESS: "SUCCESS", TrajectoryResult.INVALID_GOAL: "INVALID_GOAL",
                TrajectoryResult.PREEMPTED: "PREEMPTED", TrajectoryResult.FAULT: "FAULT",
                TrajectoryResult.NOT_READY: "NOT_READY"}
STATE_NAMES = {GoalStatus.PENDING: "PENDING", GoalStatus.ACTIVE: "ACTIVE", GoalStatus.PREEMPTED: "PREEMPTED",
               GoalStatus.SUCCEEDED: "SUCCEEDED", GoalStatus.ABORTED: "ABORTED", GoalStatus.REJECTED: "REJECTED",
               GoalStatus.RECALLED: "RECALLED", GoalStatus.LOST: "LOST"}
TERMINAL = {GoalStatus.PREEMPTED, GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.REJECTED,
            GoalStatus.RECALLED, GoalStatus.LOST}

# Exit codes of stage_client (documented in its --help and the README). 2 is argparse's own usage error.
EXIT_OK = 0
EXIT_USAGE = 2        # bad command line (argparse)
EXIT_REFUSED = 3      # the stack refused the request: invalid goal, gain out of range, reset refused
EXIT_ABORTED = 4      # the goal started but ended in a fault, or the stage was not ready
EXIT_PREEMPTED = 5    # the goal was cancelled or replaced by a newer one
EXIT_UNREACHABLE = 6  # no server / topic / service within --timeout, or the result not within --goal-timeout
EXIT_SAVE_FAILED = 7  # the goal succeeded but its images could not be written (--save-image)
EXIT_CODES = {EXIT_OK: "success", EXIT_USAGE: "usage error (bad command line)",
              EXIT_REFUSED: "REFUSED: the stack refused the request and says why (nothing moved)",
              EXIT_ABORTED: "ABORTED: the goal ended in a fault or the stage was not ready",
              EXIT_PREEMPTED: "PREEMPTED: the goal was cancelled or replaced",
              EXIT_UNREACHABLE: "no server within --timeout, or no result within --goal-timeout",
              EXIT_SAVE_FAILED: "the goal ran but --save-image could not write its images"}

# A step axis whose reference moved by less than this did not make a step: its figures would be fractions of the
# sensor noise (1 nm rms in config/simulator.yaml; a 0.16 nm "step" printed 201 % overshoot).
MIN_STEP_HEIGHT = 1e-9   # m


class _DropUntrackedTransitions(logging.Filter):
    """actionlib's SimpleActionClient logs an error for every status update of a goal handle it is not
    tracking (an earlier goal, or a new goal answered before send_goal() returned); TrajectoryClient does
    not depend on those transitions (see run()), and the messages bury the output of a suite of goals."""

    def filter(self, record):
        return "goal handle that we're not tracking" not in record.getMessage()


logging.getLogger("rosout").addFilter(_DropUntrackedTransitions())


class ServerUnavailable(RuntimeError):
    pass


CANCEL_WAIT = 5.0  # wall s to wait for the server's answer to the cancel Ctrl-C sends


def wait_wall(predicate, timeout: float, period: float = 0.01) -> bool:
    """True as soon as predicate() is true, False when `timeout` wall s passed first (ROS time may stall)."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() >= deadline:
            return False
        time.sleep(period)
    return True


class TrajectoryClient:
    def __init__(self, action_name: str):
        self.action_name = action_name
        self.client = actionlib.SimpleActionClient(action_name, TrajectoryAction)

    def wait_for_server(self, timeout: float) -> None:
        """Raise ServerUnavailable naming the action, and what of it was still missing, when it is not ready
        within `timeout` wall s in all (the server's status, its five topics connected, every goal subscriber)."""
        started = time.monotonic()
        # actionlib's own wait runs on ROS time, which stands still until the driver publishes /clock under
        # lockstep: the same readiness checks, bounded in wall-clock time instead.
        if not wait_wall(lambda: not self.missing(ask_master=False), timeout, 0.01):
            missing = self.missing(ask_master=True)
            if missing:
                raise ServerUnavailable(f"action server {self.action_name} not ready: {'; '.join(missing)} "
                                        f"(is the stack up? roslaunch xystage_bringup stage.launch; --ns?)")
        self._wait_for_goal_subscribers(max(0.0, min(timeout - (time.monotonic() - started), 10.0)))

    def missing(self, ask_master: bool = True) -> list:
        """What the action client still lacks to talk to its server, as actionlib checks it ([] when ready):
        a status message from the server, then its goal and cancel subscriptions and its result and feedback
        publications connected to this client. `ask_master`: say why no status came (one call to the master)."""
        client = self.client.action_client
        status = client.last_status_msg
        if status is None:
            return [self._no_status() if ask_master else "no status message"]
        server = status._connection_header["callerid"]
        missing = [f"{topic} not connected to {server}" for topic, pub in (("goal", client.pub_goal),
                                                                           ("cancel", client.pub_cancel))
                   if not pub.impl.has_connection(server)]
        missing += [f"{topic} from {server} not connected" for topic, sub in (("result", client.result_sub),
                                                                              ("feedback", client.feedback_sub))
                    if not any(c.callerid_pub == server for c in sub.impl.connections)]
        return missing

    def _no_status(self) -> str:
        """Why no status message came: nobody publishes it, or it did not arrive (yet)."""
        import rosgraph
        topic = rospy.resolve_name(self.action_name + "/status")
        try:
            publishers, _, _ = rosgraph.Master(rospy.get_name()).getSystemState()
        except Exception as error:   # the master went away: say so rather than guess
            return f"the ROS master did not answer ({error})"
        nodes = dict(publishers).get(topic, [])
        if not nodes:
            return f"the ROS master lists no publisher of {topic}"
        return f"no {topic} message received yet from {', '.join(nodes)}"

    def _wait_for_goal_subscribers(self, timeout: float) -> None:
        """Until every node subscribed to <action>/goal (the server, a recorder) is connected to this client:
        a goal published earlier would not reach a recorder that is still connecting, and the bag would
        hold its result without the goal."""
        import rosgraph
        topic = rospy.resolve_name(self.action_name + "/goal")
        publisher = self.client.action_client.pub_goal

        def connected():
            _, subscribers, _ = rosgraph.Master(rospy.get_name()).getSystemState()
            return publisher.get_num_connections() >= len(dict(subscribers).get(topic, []))
        if not wait_wall(connected, timeout, 0.05):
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
        done = lambda: handle.get_comm_state() == CommState.DONE  # noqa: E731
        try:
            finished = wait_wall(done, timeout if timeout > 0 else math.inf)
        except KeyboardInterrupt:
            # Ctrl-C means "stop the stage", not "leave it running": cancel (the law holds at the next sample) and
            # wait a little for the server's answer, then let the caller report the interruption.
            self.client.cancel_goal()
            wait_wall(done, CANCEL_WAIT, 0.05)
            raise
        if not finished:
            self.client.cancel_goal()
            raise TimeoutError(f"goal did not finish within {timeout:g} s (--goal-timeout); cancelled")
        return handle.get_goal_status(), handle.get_result()


def is_refusal(state: int, result) -> bool:
    return state == GoalStatus.REJECTED or (result is not None and result.error_code == TrajectoryResult.INVALID_GOAL)


def step_moved(goal, start_reference, axis: int) -> bool:
    """Whether `axis` made a step in STEP `goal` that started from `start_reference` (m, per axis; None when
    unknown: then only the axis mask counts)."""
    if not goal.axes & (1 << axis):
        return False
    return start_reference is None or abs(goal.target[axis] - start_reference[axis]) >= MIN_STEP_HEIGHT


def format_result(state: int, result, goal=None, start_reference=None) -> str:
    """Human-readable result; a refusal is one line "REFUSED: <reason>". `goal` and the reference the move
    started from (m) tell which axes of a STEP moved: an axis not in the goal's axes prints its errors as the
    cross-coupling it saw while held, one asked to step by less than MIN_STEP_HEIGHT "did not move", neither
    figures of a zero-height step."""
    if is_refusal(state, result):
        return f"REFUSED: {result.error_string if result is not None and result.error_string else 'no reason given'}"
    lines = [f"state {STATE_NAMES.get(state, state)}"]
    if result is None:
        lines.append("no result received")
        return "\n".join(lines)
    lines[0] += f", error_code {RESULT_NAMES.get(result.error_code, result.error_code)}"
    if result.error_string:
        lines.append(f"reason: {result.error_string}")
    if not result.sample_count:
        # No window is no figure (the server sends NaN and the reason), never a zero error.
        lines.append(f"no figure: {no_figure_reason(result)}")
    else:
        lines.append(f"window: samples {result.window_first_index}..{result.window_last_index} "
                     f"({result.sample_count} samples, {result.window_start:.4f}..{result.window_end:.4f} s of the "
                     f"trajectory), move started at sample {result.trajectory_first_index}; missed deadlines "
                     f"{result.missed_deadlines}, lost samples {result.lost_samples}")
        for axis, name in enumerate("XY"):
            held = goal is not None and not goal.axes & (1 << axis)
            note = axis_note(result, axis)
            if note:
                lines.append(f"{name}: no figure: {note}")
                continue
            lines.append(f"{name}: MTE {result.max_tracking_error[axis]*1e9:9.2f} nm   "
                         f"RMSTE {result.rms_tracking_error[axis]*1e9:9.3f} nm"
                         + ("   (held: cross-coupling error from the moving axis)" if held else ""))
        if result.max_contour_error or result.rms_contour_error:
            lines.append(f"contour error: max {result.max_contour_error*1e9:.2f} nm, "
                         f"rms {result.rms_contour_error*1e9:.3f} nm")
        if goal is not None and goal.type == TrajectoryGoal.STEP:
            lines += _step_lines(goal, start_reference, result)
    if result.line_rms_error:
        lines += _raster_lines(result)
    if getattr(result, "images", None):
        lines += image_lines(result)
    if result.learning_key:
        lines += learning_lines(result, goal)
    return "\n".join(lines)


def no_figure_reason(result) -> str:
    """Why a result has no metrics window (a server that sent no reason: the window holds no sample)."""
    return getattr(result, "no_figure_reason", "") or "the metrics window holds no sample"


def axis_note(result, axis: int) -> str:
    """"" or why the axis has no tracking figure ("Y held at the 0 V rail: not regulated ...")."""
    notes = getattr(result, "axis_note", None)
    return notes[axis] if notes else ""


def format_feedback(feedback) -> str:
    """One line of progress: errors in nm, and an axis that is not regulated named as such instead of a figure."""
    learning = f"pass {feedback.learning_pass}  " if feedback.learning_pass else ""
    text = f"{learning}{100*feedback.progress:5.1f} %  t={feedback.elapsed:7.3f} s"
    for axis, name in enumerate("xy"):
        note = axis_note(feedback, axis)
        if note:
            text += f"  {note}"
        else:
            text += (f"  {name}: error {feedback.error[axis]*1e9:8.1f} nm, running MTE "
                     f"{feedback.max_tracking_error[axis]*1e9:7.1f} nm")
    return text


def learning_lines(result, goal=None):
    """The error per learning pass (nm), which passes were rolled back, the best one, the status and the key."""
    axes = [a for a in (0, 1) if goal is None or goal.axes & (1 << a)]
    names = "XY"
    head = "pass" + "".join(f"   {names[a]} RMSTE nm   {names[a]} MTE nm" for a in axes) + "   alpha"
    lines = [f"learning: {result.learning_passes_run} passes, best pass {result.learning_best_pass}, key "
             f"{result.learning_key}" + (f", file {result.learning_file}" if result.learning_file else ""), head]
    rms = (result.pass_rms_error_x, result.pass_rms_error_y)
    mte = (result.pass_max_error_x, result.pass_max_error_y)
    for j in range(len(result.pass_rms_error_x)):
        row = f"{j + 1:4d}" + "".join(f"   {rms[a][j]*1e9:11.3f}   {mte[a][j]*1e9:8.3f}" for a in axes)
        row += f"   {result.pass_learning_gain[j]:5.3f}" if j < len(result.pass_learning_gain) else ""
        if j < len(result.pass_rolled_back) and result.pass_rolled_back[j]:
            row += "   rolled back"
        if j + 1 == result.learning_best_pass:
            row += "   best"
        lines.append(row)
    lines.append(f"learning status: {result.learning_status}")
    return lines


def image_lines(result):
    """The image's figures: its grid, filled pixels, the range in the input's unit and the trace-retrace shift."""
    first = result.images[0]
    binning = "measured position" if first.binning == first.BINNING_MEASURED else "reference"
    unit = first.input_unit or "V"
    percent = lambda v: f"{100 * v:.1f} %" if math.isfinite(v) else "-"
    filled = f"trace {percent(result.image_trace_filled)}"
    if math.isfinite(result.image_retrace_filled):
        filled += f", retrace {percent(result.image_retrace_filled)}"
    lo, hi = result.image_range
    value_range = f"{lo:.4g} .. {hi:.4g} {unit}" if math.isfinite(lo) and math.isfinite(hi) else "none (no pixel filled)"
    shift = result.image_trace_retrace_shift
    lines = [f"image of {first.input_name!r} by {binning}: {first.image.width} x {first.image.height} pixels of "
             f"{first.pixel_size[0]*1e9:.1f} x {first.pixel_size[1]*1e9:.1f} nm from ({first.origin[0]*1e6:.3f}, "
             f"{first.origin[1]*1e6:.3f}) um; {result.image_samples} samples",
             f"image filled: {filled}; range {value_range}"
             + (f"; trace-retrace shift {shift*1e9:.1f} nm" if math.isfinite(shift) else "")]
    return lines


def _raster_lines(result):
    """Per-line figures of a RASTER (central 80 % of each trace): worst and mean, then one line per scan line."""
    count = len(result.line_rms_error)
    lines = [f"raster: {count} lines; trace RMS error mean {1e9*sum(result.line_rms_error)/count:.3f} nm, worst "
             f"{1e9*max(result.line_rms_error):.3f} nm; max error {1e9*max(result.line_max_error):.3f} nm; slow-axis "
             f"straightness worst {1e9*max(result.line_straightness):.3f} nm"]
    for j in range(count):
        lines.append(f"  line {j:3d}: trace from sample {result.line_first_index[j]}, retrace from "
                     f"{result.retrace_first_index[j]}; RMS {1e9*result.line_rms_error[j]:8.3f} nm, max "
                     f"{1e9*result.line_max_error[j]:8.3f} nm, straightness {1e9*result.line_straightness[j]:7.3f} nm")
    return lines


def _step_lines(goal, start_reference, result):
    lines = []
    for axis, name in enumerate("XY"):
        figures = [result.time_constant[axis], result.rise_time[axis], result.overshoot[axis],
                   result.settling_time[axis]]
        if not goal.axes & (1 << axis):
            note = axis_note(result, axis)
            lines.append(f"{name} step: held (not stepped); " + (note if note else
                         f"cross-coupling MTE {result.max_tracking_error[axis]*1e9:.2f} "
                         f"nm, RMSTE {result.rms_tracking_error[axis]*1e9:.3f} nm"))
            continue
        if not step_moved(goal, start_reference, axis):
            height = "" if start_reference is None else \
                f" (step height {abs(goal.target[axis] - start_reference[axis])*1e9:.2f} nm)"
            lines.append(f"{name} step: did not move{height}")
            continue
        def ms(value):
            return f"{value*1e3:.3f} ms" if math.isfinite(value) else "not reached"
        overshoot = f"{100*result.overshoot[axis]:.2f} %" if math.isfinite(result.overshoot[axis]) else "n/a"
        if not all(math.isfinite(v) for v in figures):
            name += " step (did not settle within the hold)"
        else:
            name += " step"
        lines.append(f"{name}: time constant {ms(result.time_constant[axis])}, rise {ms(result.rise_time[axis])}, "
                     f"overshoot {overshoot}, 2 % settling {ms(result.settling_time[axis])}, steady-state error "
                     f"{result.steady_state_error[axis]*1e9:.2f} nm")
    return lines


def exit_code(state: int, result) -> int:
    """EXIT_OK on success, EXIT_REFUSED (invalid goal), EXIT_ABORTED (fault, not ready), EXIT_PREEMPTED,
    EXIT_UNREACHABLE for anything else (lost goal, no result)."""
    if state == GoalStatus.SUCCEEDED and result is not None and result.error_code == TrajectoryResult.SUCCESS:
        return EXIT_OK
    if is_refusal(state, result):
        return EXIT_REFUSED
    if state == GoalStatus.ABORTED:
        return EXIT_ABORTED
    if state in (GoalStatus.PREEMPTED, GoalStatus.RECALLED):
        return EXIT_PREEMPTED
    return EXIT_UNREACHABLE
