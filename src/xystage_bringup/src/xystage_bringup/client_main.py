"""stage_client's run: parse, reach the stack within --timeout, send the goal or the stack command, print the
result, and leave the ROS graph within its budget."""
import os
import sys
import threading
import time

import rospy

from xystage_bringup import stage_tools
from xystage_bringup.action_client import (EXIT_PREEMPTED, EXIT_SAVE_FAILED, EXIT_UNREACHABLE, ServerUnavailable,
                                           format_feedback, TrajectoryClient, exit_code, format_result, is_refusal)
from xystage_bringup.client_args import GOAL_KINDS, build_parser, resolve_lengths
from xystage_bringup.client_goals import make_goal, refusal_hints
from xystage_bringup.image_messages import save_images

SHUTDOWN_BUDGET = 0.3     # s, for leaving the ROS graph after the stack could not be reached
UNREGISTER_BUDGET = 10.0  # s, for leaving it otherwise (the master is there: it answers in ms)


class Progress:
    def __init__(self, quiet):
        self.quiet = quiet
        self.tty = sys.stderr.isatty()
        self.last_decile = -1

    def __call__(self, feedback):
        if self.quiet:
            return
        if feedback.learning_pass != getattr(self, "pass_shown", 0):   # every pass's progress from its start
            self.pass_shown, self.last_decile = feedback.learning_pass, -1
        text = format_feedback(feedback)
        if self.tty:
            sys.stderr.write("\r" + text)
        elif int(feedback.progress * 10) != self.last_decile:
            self.last_decile = int(feedback.progress * 10)
            sys.stderr.write(text + "\n")
        sys.stderr.flush()


def run_goal(args, goal):
    client = TrajectoryClient(args.ns + "/trajectory")
    client.wait_for_server(args.timeout)
    start_reference = None
    if goal.type == goal.STEP:   # which axes move: the step figures of the others mean nothing
        state = stage_tools.wait_for_state(args.ns, max(args.timeout, stage_tools.AFTER_CONTACT))
        start_reference = list(state.reference)
    progress = Progress(args.quiet)
    try:
        state, result = client.run(goal, args.goal_timeout, progress)
    finally:
        if progress.tty and not args.quiet and progress.last_decile >= 0:
            sys.stderr.write("\n")
    text = format_result(state, result, goal, start_reference)
    if goal.type == goal.RASTER and not getattr(args, "all_lines", False):
        text = "\n".join(line for line in text.splitlines() if not line.startswith("  line "))
    print(text)
    directory = getattr(args, "save_image", "")
    if directory and result is not None and result.images:
        try:
            for png, gsf in save_images(result.images, directory, goal.label):
                print(f"wrote {png}\nwrote {gsf}")
        except (OSError, ValueError) as error:
            print(f"stage_client: --save-image {directory}: {error}", file=sys.stderr)
            return EXIT_SAVE_FAILED
    if is_refusal(state, result):
        for hint in refusal_hints(args, goal, result.error_string if result is not None else ""):
            print(hint)
    return exit_code(state, result)


def wait_for_master(deadline: float) -> bool:
    """True once the ROS master answers, False at `deadline` (time.monotonic()); rospy.init_node would wait for a
    master forever. Says once that it waits, so that a command started before its stack is not silent."""
    import rosgraph
    said = False
    while not rosgraph.is_master_online():
        if time.monotonic() >= deadline:
            return False
        if not said:
            print(f"stage_client: waiting for the ROS master at {rosgraph.get_master_uri()} "
                  f"({max(0.0, deadline - time.monotonic()):.0f} s left of --timeout)", file=sys.stderr)
            said = True
        time.sleep(0.25)
    return True


def main(argv, started):
    """`started`: time.monotonic() at the start of the command (--timeout counts from there)."""
    parser = build_parser()
    args = parser.parse_args(rospy.myargv(argv)[1:])
    args.ns = "/" + args.ns.strip("/")
    if args.timeout <= 0:
        parser.error("--timeout must be > 0 s")
    goal = None
    if args.kind in GOAL_KINDS:
        resolve_lengths(args)
        goal = make_goal(args, parser)
        if getattr(args, "save_image", ""):
            try:   # before anything moves: a scan is not run for images that cannot be written
                os.makedirs(args.save_image, exist_ok=True)
            except OSError as error:
                parser.error(f"--save-image {args.save_image}: {error}")
            if not os.access(args.save_image, os.W_OK):
                parser.error(f"--save-image {args.save_image}: not writable")
    if not wait_for_master(started + args.timeout - SHUTDOWN_BUDGET):
        import rosgraph
        print(f"stage_client: no ROS master at {rosgraph.get_master_uri()} within --timeout {args.timeout:g} s "
              "(is the stack up?)", file=sys.stderr)
        return EXIT_UNREACHABLE
    rospy.init_node("stage_client", anonymous=True, disable_signals=True)
    given = args.timeout
    # what is left of --timeout, less the time for leaving the graph: a command that cannot reach the stack ends
    # within --timeout (plus the interpreter's start-up)
    args.timeout = max(0.1, started + args.timeout - time.monotonic() - SHUTDOWN_BUDGET)
    try:
        if goal is not None:
            return run_goal(args, goal)
        if args.kind == "status":
            return stage_tools.status(args.ns, args.timeout)
        if args.kind == "cancel":
            return stage_tools.cancel(args.ns, args.timeout)
        if args.kind == "reset-fault":
            return stage_tools.reset_fault(args.ns, args.timeout)
        if args.gains_action == "get":
            return stage_tools.gains_get(args.ns, args.timeout)
        if args.gains_action == "set":
            return stage_tools.gains_set(args.ns, args.timeout, args.assignments)
        return stage_tools.gains_save(args.ns, args.timeout, args.file)
    except (ServerUnavailable, stage_tools.Unreachable) as error:
        print(f"stage_client: {error} (--timeout {given:g} s from the start of the command)", file=sys.stderr)
        return EXIT_UNREACHABLE
    except TimeoutError as error:
        print(f"stage_client: {error}", file=sys.stderr)
        return EXIT_UNREACHABLE
    except KeyboardInterrupt:
        if goal is None:
            return 130  # the shell's code for SIGINT: nothing was sent that needs undoing
        print("PREEMPTED: interrupted (Ctrl-C); the goal was cancelled and the stage holds where it was")
        return EXIT_PREEMPTED


def shut_down(code):
    """Leave the ROS graph and exit. Unregistering from the master is rospy's pre-shutdown step; what follows it
    (closing the XML-RPC server, whose loop polls every 0.5 s, and a fixed 0.1 s sleep) is not waited for: the
    process ends at once after the master forgot it. A command that could not reach the stack gives the
    unregistering at most SHUTDOWN_BUDGET s, to fail within --timeout."""
    sys.stdout.flush()
    sys.stderr.flush()
    threading.Thread(target=rospy.signal_shutdown, args=("done",), daemon=True).start()
    budget = SHUTDOWN_BUDGET if code == EXIT_UNREACHABLE else UNREGISTER_BUDGET
    deadline = time.monotonic() + budget
    while not rospy.core.is_shutdown() and time.monotonic() < deadline:   # set once the master was told
        time.sleep(0.005)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
