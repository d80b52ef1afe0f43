"""Drive the XY stage from the command line: send one trajectory goal (step, staircase, sine, triangle,
circle, path, spiral, raster) and print its result, or look at / act on the stack (status, cancel, reset-fault, gains).

Lengths are SI (m) unless given with a unit suffix option: --amplitude 2.5e-6 == --amplitude-um 2.5
== --amplitude-nm 2500 (speeds likewise: --speed m/s, --speed-um um/s). Global options (--ns, --timeout,
--goal-timeout, --quiet) go anywhere on the line. Reachable positions: 0 .. DC gain x 10 V per axis
(~37.1 um on X, ~36.6 um on Y with config/plant.yaml), less than the 41 um travel; `status` prints them.
Periodic shapes leave their first settling_cycles periods out of the metrics: by default max(2, ceil(1 s x f))
(10 at 10 Hz), and --cycles counts them too (default: settling + 5).

Examples (each is run by test/system/stage_client_cli.py):
  stage_client status
  stage_client step --axes xy --target-um 20.5 20.5
  stage_client step --target-um 10 20.5
  stage_client staircase --start-um 20 20.5 --step-height-nm 3 --count 10 --dwell 0.05
  stage_client sine --amplitude-um 2.5 --frequency 10 --mode ff+fb --cycles 15
  stage_client triangle --amplitude-um 5 --frequency 2 --harmonics 9 --mode ff+fb
  stage_client circle --radius-um 10 --speed-um 62.8 --cycles 3 --settling-cycles 1
  stage_client circle --radius-um 10 --frequency 2 --direction cw --cycles 4 --settling-cycles 2
  stage_client step --target-um 45 20          # exit 3, REFUSED: beyond the 41 um travel
  stage_client step --target-um 39 20.5        # exit 3, REFUSED: X reaches only ~37.1 um at 10 V
  stage_client circle --radius-um 10 --speed-um 251.2   # exit 3, REFUSED: needs more than 0 .. 10 V (4 Hz)
  stage_client path --csv package://xystage_bringup/examples/path_figure8.csv --unit um
  stage_client path --csv package://xystage_bringup/examples/path_figure8.csv --unit um --axes x --mode ff
  stage_client raster --fast y --line-rate 10 --lines 6 --origin-um 16 8.3 --size-um 5 20 --all-lines
  stage_client raster --fast x --line-rate 5 --lines 4 --origin-um 13.5 13.3 --size-um 10 10 --slow ramp
  stage_client raster --fast x --line-rate 10 --lines 4 --origin-um 8.5 8.3 --size-um 20 20   # exit 3, REFUSED: names the fastest line rate
  stage_client raster --fast y --line-rate 20 --lines 16 --origin-um 14 14 --size-um 3 3 --image detector --image-pixels 16 64 --save-image /tmp/xystage_images
  stage_client spiral --radius-um 5 --duration 2 --turns 22 --centre-um 18 18 --image detector --image-pixels 40 40
  stage_client spiral --radius-um 5 --duration 2 --turns 80 --centre-um 18 18   # exit 3, REFUSED: x needs more than 0 .. 10 V
  stage_client raster --fast y --line-rate 20 --lines 4 --origin-um 14 14 --size-um 3 3 --image photodiode   # exit 3, REFUSED: names the driver's inputs
  stage_client sine --amplitude-um 2.5 --frequency 10 --mode ff+fb --cycles 12 --learn 3
  stage_client sine --amplitude-um 2.5 --frequency 10 --mode ff+fb --cycles 12 --play-learned
  stage_client gains get
  stage_client gains set x_kp=1.2e7 x_ki=3.0e9
  stage_client gains save /tmp/controller_tuned.yaml
  stage_client cancel
  stage_client reset-fault
  stage_client status --ns xystage --timeout 5
"""
import argparse

from xystage_bringup import goals
from xystage_bringup.action_client import EXIT_CODES

UNITS = {"": 1.0, "-um": 1e-6, "-nm": 1e-9}
GOAL_KINDS = ("step", "staircase", "sine", "triangle", "circle", "path", "spiral", "raster")
LEARNING_KINDS = ("sine", "triangle", "circle", "path", "spiral", "raster")   # the ones with --learn
IMAGE_KINDS = ("path", "spiral", "raster")   # the ones with --image
CSV_UNITS = {"m": 1.0, "um": 1e-6, "nm": 1e-9}
# s: a loaded machine (load 20) or a graph of two stages takes seconds to connect an action client's five topics
DEFAULT_TIMEOUT = 30.0
# (this module's docstring is stage_client's --help: its description and its Examples)


class Formatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """Keeps the epilog's layout and appends "(default: ...)" to every option that has one."""

    def _get_help_string(self, action):
        if "(default:" in (action.help or ""):   # stated by hand (the global options of the subcommands)
            return action.help
        return super()._get_help_string(action)


def add_length(parser, name, help_text, nargs=None, default=None, unit="m"):
    """--name (m), --name-um (um), --name-nm (nm); resolved into args.<name> in SI. `unit` "m/s" for speeds."""
    group = parser.add_mutually_exclusive_group()
    for suffix in UNITS:
        shown = unit.replace("m", {"": "m", "-um": "um", "-nm": "nm"}[suffix], 1)
        group.add_argument(f"--{name}{suffix}", type=float, nargs=nargs, metavar=shown.upper().replace("/S", "/s"),
                           dest=f"{name.replace('-', '_')}{suffix.replace('-', '_')}", default=argparse.SUPPRESS,
                           help=f"{help_text}, {shown}" + (f" (default: {_show(default)})" if default is not None
                                                           else " (required)")
                           if suffix == "" else f"same in {shown}")
    parser.set_defaults(**{f"_length_{name.replace('-', '_')}": default})


def _show(value):
    """A default in SI for a help text: 2.05e-05 (m)."""
    return " ".join(f"{v:g}" for v in value) if isinstance(value, (list, tuple)) else f"{value:g}"


def resolve_lengths(args):
    for key in [k for k in vars(args) if k.startswith("_length_")]:
        name = key[len("_length_"):]
        value = getattr(args, key)
        for suffix, scale in UNITS.items():
            given = getattr(args, name + suffix.replace("-", "_"), None)
            if given is not None:
                value = [v * scale for v in given] if isinstance(given, list) else given * scale
        setattr(args, name, value)


def global_options(parser, suppress):
    """The options every command takes; on the subcommands their defaults are SUPPRESSed so that an option
    given before the command is not overwritten, and one given after it still counts."""
    def default(value):
        return argparse.SUPPRESS if suppress else value
    g = parser.add_argument_group("global options (anywhere on the line)")
    g.add_argument("--ns", default=default("xystage"),
                   help="stage namespace (action <ns>/trajectory) (default: xystage)")
    g.add_argument("--timeout", type=float, default=default(DEFAULT_TIMEOUT),
                   help="wall-clock s, from the start of the command, to wait for the stack (action server, state, "
                        f"services); then exit 6 naming what was missing (default: {DEFAULT_TIMEOUT:g})")
    g.add_argument("--goal-timeout", type=float, default=default(0.0),
                   help="wall-clock s to wait for a goal's result, 0: no limit; then cancel and exit 6 (default: 0)")
    g.add_argument("--quiet", action="store_true", default=default(False), help="no progress line")


def build_parser():
    doc = __doc__.split("Examples")
    codes = "".join(f"  {code}  {text}\n" for code, text in EXIT_CODES.items())
    epilog = "Examples" + doc[1] + "\nExit codes:\n" + codes
    parser = argparse.ArgumentParser(description=doc[0], epilog=epilog, prog="stage_client", formatter_class=Formatter)
    global_options(parser, suppress=False)
    sub = parser.add_subparsers(dest="kind", required=True, metavar="command")

    def command(name, help_text):
        p = sub.add_parser(name, help=help_text, description=help_text, formatter_class=Formatter)
        global_options(p, suppress=True)
        return p

    def common(p, axes_default="x", mode_default="fb"):
        if axes_default is not None:
            p.add_argument("--axes", default=axes_default, choices=["x", "y", "xy"],
                           help="axes that move; the others hold where they are")
        p.add_argument("--mode", default=mode_default, choices=sorted(goals.MODES), help="controller mode")
        p.add_argument("--approach-time", type=float, default=0.0,
                       help="s of smooth approach to the first point (0: from the approach speed, 100 um/s)")

    p = command("step", "go to a position and hold it")
    common(p)
    add_length(p, "target", "X Y target (the value of an axis that does not move is ignored)", nargs=2)
    p.add_argument("--duration", type=float, default=0.0, help="s to hold (0: the server's 0.2 s)")

    p = command("staircase", "levels start + k * step_height, k = 0 .. count")
    common(p)
    add_length(p, "start", "X Y first level", nargs=2)
    add_length(p, "step-height", "level increment (may be negative)")
    p.add_argument("--count", type=int, default=10, help="number of increments")
    p.add_argument("--dwell", type=float, default=0.05, help="s per level")

    def learning_options(p):
        g = p.add_argument_group("iterative learning (the goal repeated, a correction learned from each pass's error)")
        g.add_argument("--learn", type=int, default=0, metavar="N",
                       help="play N passes, learning from each (0: play once without learning); needs --mode ff+fb "
                            "or ff")
        g.add_argument("--continue-learned", action="store_true",
                       help="with --learn: start from the correction saved for this goal")
        g.add_argument("--play-learned", action="store_true",
                       help="play the correction saved for this goal once, without learning")
        g.add_argument("--no-save", action="store_true", help="do not save the learned correction")
        g.add_argument("--learning-gain", type=float, default=0.0,
                       help="alpha in (0, 1] per pass (0: the controller's learning/learning_gain)")

    def periodic_counts(p):
        p.add_argument("--cycles", type=int, default=0,
                       help="periods in all, settling ones included (0: settling + 5)")
        p.add_argument("--settling-cycles", type=int, default=0,
                       help="leading periods left out of the metrics (0: max(2, ceil(1 s x frequency)))")

    for kind in ("sine", "triangle"):
        p = command(kind, f"offset + amplitude * {kind}(2 pi f t) on the moving axes")
        common(p)
        add_length(p, "amplitude", "half peak-to-peak")
        add_length(p, "offset", "X Y centre", nargs=2, default=[goals.CENTRE, goals.CENTRE])
        p.add_argument("--frequency", type=float, required=True, help="Hz (required)")
        periodic_counts(p)
        if kind == "triangle":
            p.add_argument("--harmonics", type=int, default=0, help="odd harmonics in the feedforward, Eq. (42) (0: 5)")
        learning_options(p)

    p = command("circle", "circle of a radius about a centre, at a speed or a frequency (X and Y)")
    common(p, axes_default=None, mode_default="ff+fb")
    add_length(p, "radius", "radius")
    add_length(p, "centre", "X Y centre", nargs=2, default=[goals.CENTRE, goals.CENTRE])
    add_length(p, "speed", "tangential speed (0: use --frequency)", default=0.0, unit="m/s")
    p.add_argument("--frequency", type=float, default=0.0, help="Hz, used when no speed is given")
    p.add_argument("--direction", choices=["ccw", "cw"], default="ccw", help="counter-clockwise or clockwise")
    periodic_counts(p)
    learning_options(p)

    p = command("path", "the path of a CSV file, rows t,x,y (s, and m or --unit); clamped cubic spline to 20 kHz")
    common(p, axes_default="xy", mode_default="ff+fb")
    p.add_argument("--csv", required=True, metavar="FILE",
                   help="rows t,x,y (a header row and '#' lines are skipped); package://PKG/path is resolved "
                        "(required)")
    p.add_argument("--unit", choices=sorted(CSV_UNITS), default="m", help="unit of the x and y columns")
    p.add_argument("--samples", action="store_true",
                   help="the rows are samples at the loop's 50 us (the t column is ignored, played sample-exact)")
    p.add_argument("--settling-time", type=float, default=0.0, help="s of the path left out of the metrics")
    learning_options(p)
    path_parser = p

    def image_options(p):
        g = p.add_argument_group("image of an auxiliary input (the controller bins its full-rate samples by position)")
        g.add_argument("--image", metavar="INPUT", default="",
                       help="name of the driver's auxiliary input to image (its ~aux_inputs, e.g. detector); "
                            "'' = no image")
        g.add_argument("--image-pixels", type=int, nargs=2, metavar=("NX", "NY"), default=None,
                       help="columns (along x) and rows (along y) (default: a raster's "
                            f"{goals.RASTER_IMAGE_PIXELS} along its fast axis x one row per line; a path's "
                            f"{goals.PATH_IMAGE_PIXELS} x {goals.PATH_IMAGE_PIXELS})")
        g.add_argument("--image-binning", choices=sorted(goals.IMAGE_BINNINGS), default="measured",
                       help="each sample to the pixel of its measured position or of its reference")
        add_length(g, "image-origin", "X Y corner of the image (with --image-size)", nargs=2, default=[0.0, 0.0])
        add_length(g, "image-size", "X Y extent of the image (0 0: the scan's own: a raster's rectangle, a path's "
                   "bounding box)", nargs=2, default=[0.0, 0.0])
        g.add_argument("--save-image", metavar="DIR", default="",
                       help="write each image of the result to DIR as a 16-bit PNG and a Gwyddion .gsf")

    image_options(path_parser)

    p = command("spiral", "Archimedean spiral from a centre outwards at constant linear speed (X and Y)")
    common(p, axes_default=None, mode_default="ff+fb")
    add_length(p, "radius", "outer radius")
    add_length(p, "centre", "X Y centre", nargs=2, default=[goals.CENTRE, goals.CENTRE])
    p.add_argument("--duration", type=float, required=True, help="s from the centre to the outer radius (required)")
    p.add_argument("--turns", type=float, required=True,
                   help="turns (the turn spacing is radius / turns; keep it below the pixel size) (required)")
    p.add_argument("--max-turn-rate", type=float, default=goals.MAX_TURN_RATE,
                   help="turns/s near the centre, where constant linear speed would turn ever faster")
    p.add_argument("--settling-time", type=float, default=0.0, help="s of the spiral left out of the metrics")
    image_options(p)
    learning_options(p)

    p = command("raster", "raster scan: fast axis triangle at a line rate, slow axis staircase or ramp")
    common(p, axes_default=None, mode_default="ff+fb")
    p.add_argument("--fast", choices=["x", "y"], default="y", help="fast (line) axis")
    p.add_argument("--line-rate", type=float, required=True, help="Hz, lines (trace + retrace) per second (required)")
    p.add_argument("--lines", type=int, default=10, help="number of lines")
    add_length(p, "origin", "X Y corner of the rectangle", nargs=2)
    add_length(p, "size", "X Y extent of the rectangle", nargs=2)
    p.add_argument("--slow", choices=sorted(goals.SLOW_MODES), default="staircase", help="slow-axis motion")
    p.add_argument("--turnaround", type=float, default=0.0,
                   help="fraction of a trace per rounded turnaround, <= 0.1 (0: 0.1; negative: sharp corners)")
    p.add_argument("--settling-time", type=float, default=0.0, help="s of the raster left out of the metrics")
    p.add_argument("--all-lines", action="store_true", help="print every line's figures (default: the summary)")
    image_options(p)
    learning_options(p)

    command("status", "state, faults, active goal and reachable range of the stage")
    command("cancel", "cancel the active goal (the stage holds where it is)")
    command("reset-fault", "leave the safe state after a fault (refused while the fault is present)")
    p = command("gains", "the controller's gains through dynamic_reconfigure (SI: V/m, V/(m s), V s/m, s, Hz)")
    gains = p.add_subparsers(dest="gains_action", required=True, metavar="action")
    q = gains.add_parser("get", help="print every gain, its unit and range", formatter_class=Formatter)
    global_options(q, suppress=True)
    q = gains.add_parser("set", help="change gains live: NAME=VALUE ... (refused values are reported, nothing "
                                     "is changed)", formatter_class=Formatter)
    global_options(q, suppress=True)
    q.add_argument("assignments", nargs="+", metavar="NAME=VALUE",
                   help="e.g. x_kp=1.2e7 x_anti_windup=back_calculation")
    q = gains.add_parser("save", formatter_class=Formatter,
                         help="write the gains in force as a controller YAML (schema of config/controller.yaml)")
    global_options(q, suppress=True)
    q.add_argument("file", help="output YAML file")
    return parser
