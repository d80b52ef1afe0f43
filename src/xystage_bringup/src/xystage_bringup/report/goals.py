"""What the report knows about one goal (GoalAnalysis), which paper table it belongs to, and its description.

Which table a goal belongs to comes from its label (TrajectoryGoal.label, set by experiment_suite from
config/experiments.yaml). Goals without a label (bags recorded before goals carried one, or another client's
goals) and labels the table does not know are classified from the goal's content instead (classify()), and
the report says so."""
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

from xystage_bringup import metrics, paper
from xystage_bringup.bagfile import GoalRecord
from xystage_bringup.limits import RiseLimit

# xystage_msgs/Trajectory constants (kept here so that the math runs without generated messages)
STEP, STAIRCASE, SINE, TRIANGLE, CIRCLE, IDENTIFY, PATH, RASTER = range(8)
TYPE_NAMES = {STEP: "step", STAIRCASE: "staircase", SINE: "sine", TRIANGLE: "triangle", CIRCLE: "circle",
              IDENTIFY: "identify", PATH: "path", RASTER: "raster"}
SLOW_MODE_NAMES = {0: "staircase", 1: "ramp"}
LINE_FRACTION = 0.8            # RASTER: per-line metrics over this central part of each trace (as the server's)
EXCITATION_NAMES = {0: "square", 1: "swept sine", 2: "multisine", 3: "PRBS"}
AXIS_X, AXIS_Y = 1, 2
MODE_NAMES = {0: "OFF", 1: "FB", 2: "FF+FB", 3: "FF"}
REPEATABILITY_READING = 1e-3   # s averaged into one reading of a position (Fig. 23)


@dataclass
class GoalAnalysis:
    """What the report knows about one goal: the request, the server's result, our own recomputation."""
    record: GoalRecord
    kind: str = ""                          # experiment class: the table's `report` of its label, or classify()
    description: str = ""                   # human description of the goal
    label: str = ""                         # the goal's label (TrajectoryGoal.label), "" when it had none
    guessed: bool = False                   # kind from classify() (no label, or a label the table does not know)
    moving: List[int] = field(default_factory=list)   # axis numbers 0 (X), 1 (Y) that move
    window: Optional[object] = None         # SampleWindow of the metrics window
    move: Optional[object] = None           # SampleWindow of the whole move (approach + trajectory)
    tracking: List[Optional[metrics.TrackingErrors]] = field(default_factory=lambda: [None, None])
    # per axis, "" or the server's note on a held axis that was not regulated (its tracking is then None)
    not_regulated: List[str] = field(default_factory=lambda: ["", ""])
    contour: Optional[metrics.ContourErrors] = None
    step: List[Optional[metrics.StepFigures]] = field(default_factory=lambda: [None, None])
    step_response: Optional[object] = None  # (axis, t, position, reference, command) of the stepped axis
    rise_limit: List[Optional[RiseLimit]] = field(default_factory=lambda: [None, None])   # per stepped axis
    levels: List[metrics.Level] = field(default_factory=list)
    lines: List[metrics.LineErrors] = field(default_factory=list)   # RASTER, per line (trace j)
    coupling: float = math.nan              # held-axis range / moving-axis range
    loop_width: float = math.nan            # hysteresis: loop width of position against reference, / range
    problems: List[str] = field(default_factory=list)   # disagreements and missing data


def goal_label(goal) -> str:
    """The goal's label; "" for goals without one (also goals of bags older than the field)."""
    return str(getattr(goal, "label", "") or "") if goal is not None else ""


def kind_of(goal, kinds: Optional[Dict[str, str]]) -> Tuple[str, bool]:
    """(experiment class, guessed): the table's `report` for the goal's label, else classify()."""
    from xystage_bringup.experiments import experiment_of   # yaml only when reporting
    kind = (kinds or {}).get(experiment_of(goal_label(goal)))
    return (kind, False) if kind else (classify(goal), True)


def classify(goal) -> str:
    """Experiment class of a goal by its content (thresholds), for goals without a label the table knows."""
    if goal is None:
        return "unknown"
    moving_x = bool(goal.axes & AXIS_X)
    moving_y = bool(goal.axes & AXIS_Y)
    if goal.type == STAIRCASE:
        if abs(goal.step_height) <= 1e-8:
            return "resolution"
        if moving_x and not moving_y and abs(abs(goal.step_height) - paper.REPEATABILITY_STEP) < 1e-9:
            return "repeatability"
        return "staircase"
    if goal.type == STEP:
        return "step"
    if goal.type == CIRCLE:
        return "circle"
    if goal.type == IDENTIFY:
        return "identify"
    if goal.type in (PATH, RASTER):
        return TYPE_NAMES[goal.type]
    if goal.type in (SINE, TRIANGLE):
        if moving_x and not moving_y and 2.0 * goal.amplitude >= 20e-6:
            return "cross_coupling"
        return TYPE_NAMES[goal.type]
    return "unknown"


def describe(goal) -> str:
    if goal is None:
        return "goal not recorded"
    axes = "".join(name for bit, name in ((AXIS_X, "X"), (AXIS_Y, "Y")) if goal.axes & bit) or "-"
    mode = MODE_NAMES.get(goal.mode, str(goal.mode))
    if goal.type == STEP:
        return f"step {axes} to ({goal.target[0]*1e6:.3f}, {goal.target[1]*1e6:.3f}) um, {mode}"
    if goal.type == STAIRCASE:
        return (f"staircase {axes} from ({goal.target[0]*1e6:.3f}, {goal.target[1]*1e6:.3f}) um, "
                f"{goal.step_count} x {goal.step_height*1e9:+.1f} nm, {goal.step_dwell*1e3:.0f} ms each, {mode}")
    if goal.type == CIRCLE:
        speed = goal.speed if goal.speed > 0 else 2 * math.pi * goal.amplitude * goal.frequency
        return f"circle r={goal.amplitude*1e6:.2f} um at {speed*1e6:.1f} um/s, {mode}"
    if goal.type == IDENTIFY:
        peak = (f"{goal.excitation_amplitude:g} V about ({goal.bias[0]:g}, {goal.bias[1]:g}) V" if goal.mode == 3
                else f"{goal.excitation_amplitude*1e6:g} um about {goal.offset[0 if goal.axes & AXIS_X else 1]*1e6:g} um")
        return (f"identify {axes} {EXCITATION_NAMES.get(goal.excitation, goal.excitation)} "
                f"{goal.band_min:g}-{goal.band_max:g} Hz, {peak}, {mode}")
    if goal.type == PATH:
        points = len(goal.joint_trajectory.points) or max(len(goal.path_x), len(goal.path_y))
        timed = bool(goal.path_time) or bool(goal.joint_trajectory.points)
        return (f"path {axes} {points} {'points (spline)' if timed else 'samples at Ts'}"
                + (f", settling {goal.path_settling_time:g} s" if goal.path_settling_time > 0 else "") + f", {mode}")
    if goal.type == RASTER:
        fast = goal.raster_fast_axis
        return (f"raster {goal.raster_size[0]*1e6:.3g} x {goal.raster_size[1]*1e6:.3g} um from "
                f"({goal.raster_origin[0]*1e6:.3g}, {goal.raster_origin[1]*1e6:.3g}) um, {'XY'[fast]} fast at "
                f"{goal.raster_line_rate:g} Hz, {goal.raster_lines} lines, slow "
                f"{SLOW_MODE_NAMES.get(goal.raster_slow_mode, goal.raster_slow_mode)}, {mode}")
    return (f"{TYPE_NAMES.get(goal.type, goal.type)} {axes} {2*goal.amplitude*1e6:.2f} um p-p at "
            f"{goal.frequency:g} Hz, {mode}")

