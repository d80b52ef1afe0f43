"""stage_client's goals: a TrajectoryGoal from the parsed command line, and the hints printed under a refusal."""
import math
import os

import rospy

from xystage_bringup import goals, stage_tools
from xystage_bringup.client_args import CSV_UNITS, IMAGE_KINDS, LEARNING_KINDS


def make_goal(args, parser):
    goal = make_shape(args, parser)
    if args.kind in IMAGE_KINDS:
        add_image(args, parser, goal)
    learn = getattr(args, "learn", 0)
    if learn < 0:
        parser.error(f"{args.kind}: --learn must be >= 0 passes")
    if args.kind in LEARNING_KINDS and args.continue_learned and args.play_learned:
        parser.error(f"{args.kind}: --continue-learned and --play-learned exclude each other")
    if args.kind in LEARNING_KINDS and args.continue_learned and not learn:
        parser.error(f"{args.kind}: --continue-learned needs --learn N")
    if args.kind in LEARNING_KINDS and (learn or args.play_learned):
        mode = "play" if args.play_learned else "continue" if args.continue_learned else "zero"
        goals.learning(goal, learn, mode, not args.no_save, args.learning_gain)
    return goal


def make_shape(args, parser):
    def need(name):
        if getattr(args, name) is None:
            parser.error(f"{args.kind}: --{name.replace('_', '-')} (or its -um/-nm form) is required")
        return getattr(args, name)
    if args.kind == "step":
        return goals.step(need("target"), args.axes, args.mode, args.duration, args.approach_time)
    if args.kind == "staircase":
        return goals.staircase(need("start"), need("step_height"), args.count, args.dwell, args.axes, args.mode,
                               args.approach_time)
    if args.kind in ("sine", "triangle"):
        return goals.periodic(args.kind, need("amplitude"), args.frequency, args.offset, args.axes, args.mode,
                              args.cycles, args.settling_cycles, getattr(args, "harmonics", 0), args.approach_time)
    if args.kind == "path":
        return path_goal(args, parser)
    if args.kind == "spiral":
        try:
            return goals.spiral(need("radius"), args.duration, args.turns, args.centre, args.mode, args.max_turn_rate,
                                args.settling_time, args.approach_time)
        except ValueError as error:
            parser.error(str(error))
    if args.kind == "raster":
        return goals.raster(args.fast, args.line_rate, args.lines, need("origin"), need("size"), args.slow,
                            args.turnaround, args.mode, args.settling_time, args.approach_time)
    return goals.circle(need("radius"), args.speed, args.frequency, args.centre,
                        1 if args.direction == "ccw" else -1, args.mode, args.cycles, args.settling_cycles,
                        args.approach_time)


def add_image(args, parser, goal):
    """The --image options into the goal; the controller checks them against the move (and names the field)."""
    given = [name for name, unset in (("--image-pixels", args.image_pixels is None),
                                      ("--image-binning", args.image_binning == "measured"),
                                      ("--image-origin", not any(args.image_origin)),
                                      ("--image-size", not any(args.image_size)),
                                      ("--save-image", not args.save_image)) if not unset]
    if not args.image:
        if given:
            parser.error(f"{args.kind}: {', '.join(given)} needs --image INPUT")
        return
    if args.image_pixels is not None and any(p < 1 for p in args.image_pixels):
        parser.error(f"{args.kind}: --image-pixels must be two positive integers, got {args.image_pixels}")
    goals.image(goal, args.image, args.image_pixels, args.image_binning, args.image_origin, args.image_size)


def path_goal(args, parser):
    name = args.csv
    if name.startswith("package://"):
        package, _, rest = name[len("package://"):].partition("/")
        import rospkg
        try:
            name = os.path.join(rospkg.RosPack().get_path(package), rest)
        except rospkg.ResourceNotFound:
            parser.error(f"path: --csv {args.csv}: no package {package!r}")
    try:
        with open(name, newline="") as stream:
            times, xs, ys = goals.read_path_csv(stream, CSV_UNITS[args.unit])
    except (OSError, ValueError) as error:
        parser.error(f"path: --csv {args.csv}: {error}")
    return goals.path([] if args.samples else times, xs, ys, args.axes, args.mode, args.settling_time,
                      args.approach_time)


def refusal_hints(args, goal, reason):
    """Lines that explain a refusal with what the user did not set: the default settling periods, the reachable
    range of an axis."""
    hints = []
    ns = args.ns
    periodic = goal.type in (goal.SINE, goal.TRIANGLE, goal.CIRCLE)
    if periodic and not goal.settling_cycles and "settling_cycles" in reason:
        t = f"{ns}/controller/trajectory/"
        by_speed = goal.speed > 0 and goal.amplitude > 0
        frequency = goal.speed / (2 * math.pi * goal.amplitude) if by_speed else goal.frequency
        if frequency > 0:
            settling = max(rospy.get_param(t + "default_settling_cycles", 2),
                           math.ceil(rospy.get_param(t + "min_settling_time", 1.0) * frequency))
            hints.append(f"note: settling_cycles defaulted to {settling} at {frequency:g} Hz (max(2, ceil(1 s x f))); "
                         f"--cycles counts them; set --settling-cycles to change it")
    if goal.type in (goal.STEP, goal.STAIRCASE):
        try:
            ranges = stage_tools.reachable_range(ns)
        except stage_tools.Unreachable:
            return hints
        for axis, name in enumerate("XY"):
            lo, hi, gain = ranges[axis]
            levels = [goal.target[axis]]
            if goal.type == goal.STAIRCASE:
                levels.append(goal.target[axis] + goal.step_count * goal.step_height)
            if goal.axes & (1 << axis) and any(not lo <= v <= hi for v in levels):
                hints.append(f"note: {name} reaches {lo*1e6:.2f} .. {hi*1e6:.2f} um in steady state (DC gain "
                             f"{gain*1e6:.3f} um/V x 0..10 V)")
    return hints
