"""Building xystage_msgs/TrajectoryGoal messages in SI units (used by stage_client and experiment_suite)."""
import copy as _copy
import math

from xystage_msgs.msg import ControllerMode, TrajectoryGoal

MODES = {"fb": ControllerMode.FEEDBACK, "feedback": ControllerMode.FEEDBACK,
         "ff+fb": ControllerMode.FEEDFORWARD_FEEDBACK, "fffb": ControllerMode.FEEDFORWARD_FEEDBACK,
         "feedforward_feedback": ControllerMode.FEEDFORWARD_FEEDBACK,
         "ff": ControllerMode.FEEDFORWARD, "feedforward": ControllerMode.FEEDFORWARD}
AXES = {"x": TrajectoryGoal.AXIS_X, "y": TrajectoryGoal.AXIS_Y, "xy": TrajectoryGoal.AXIS_XY}
TYPES = {"step": TrajectoryGoal.STEP, "staircase": TrajectoryGoal.STAIRCASE, "sine": TrajectoryGoal.SINE,
         "triangle": TrajectoryGoal.TRIANGLE, "circle": TrajectoryGoal.CIRCLE, "identify": TrajectoryGoal.IDENTIFY,
         "path": TrajectoryGoal.PATH, "raster": TrajectoryGoal.RASTER}
SLOW_MODES = {"staircase": TrajectoryGoal.RASTER_STAIRCASE, "ramp": TrajectoryGoal.RASTER_RAMP}
SAMPLE_PERIOD = 5e-5   # s, the loop's Ts: a PATH without times is one sample per Ts
# IDENTIFY excitations, by the names of the identification run files (identification/excitation.h)
EXCITATIONS = {"square": TrajectoryGoal.EXCITATION_SQUARE, "swept_sine": TrajectoryGoal.EXCITATION_SWEPT_SINE,
               "multisine": TrajectoryGoal.EXCITATION_MULTISINE, "prbs": TrajectoryGoal.EXCITATION_PRBS,
               "triangle": TrajectoryGoal.EXCITATION_TRIANGLE}
CENTRE = 20.5e-6   # m, middle of the 41 um travel
# learning_mode of a learning goal
LEARNING_MODES = {"zero": TrajectoryGoal.LEARN_FROM_ZERO, "continue": TrajectoryGoal.LEARN_CONTINUE,
                  "play": TrajectoryGoal.LEARN_PLAY_SAVED}


def _base(kind: str, axes: str, mode: str) -> TrajectoryGoal:
    goal = TrajectoryGoal()
    goal.type = TYPES[kind]
    goal.axes = AXES[axes.lower()]
    goal.mode = MODES[mode.lower()]
    return goal


def step(target, axes="x", mode="fb", duration=0.0, approach_time=0.0) -> TrajectoryGoal:
    goal = _base("step", axes, mode)
    goal.target = list(target)
    goal.duration = duration
    goal.approach_time = approach_time
    return goal


def staircase(start, step_height, step_count, step_dwell, axes="x", mode="fb", approach_time=0.0):
    goal = _base("staircase", axes, mode)
    goal.target = list(start)
    goal.step_height = step_height
    goal.step_count = step_count
    goal.step_dwell = step_dwell
    goal.approach_time = approach_time
    return goal


def periodic(kind, amplitude, frequency, offset=(CENTRE, CENTRE), axes="x", mode="fb", cycles=0,
             settling_cycles=0, harmonics=0, approach_time=0.0):
    goal = _base(kind, axes, mode)
    goal.amplitude = amplitude
    goal.frequency = frequency
    goal.offset = list(offset)
    goal.cycles = cycles
    goal.settling_cycles = settling_cycles
    goal.harmonics = harmonics
    goal.approach_time = approach_time
    return goal


def circle(radius, speed=0.0, frequency=0.0, centre=(CENTRE, CENTRE), direction=1, mode="ff+fb",
           cycles=0, settling_cycles=0, approach_time=0.0):
    goal = periodic("circle", radius, frequency, centre, "xy", mode, cycles, settling_cycles, 0, approach_time)
    goal.speed = speed
    goal.direction = direction
    return goal


def path(times, xs, ys, axes="xy", mode="ff+fb", settling_time=0.0, approach_time=0.0) -> TrajectoryGoal:
    """A PATH goal: positions (m) at `times` (s, strictly increasing), or samples at Ts when `times` is empty.
    An axis not in `axes` gets no array (the server refuses arrays for held axes)."""
    goal = _base("path", axes, mode)
    goal.path_time = list(times)
    goal.path_x = list(xs) if goal.axes & TrajectoryGoal.AXIS_X else []
    goal.path_y = list(ys) if goal.axes & TrajectoryGoal.AXIS_Y else []
    goal.path_settling_time = settling_time
    goal.approach_time = approach_time
    return goal


def identify(axis, excitation="multisine", amplitude=1.0, bias=(5.0, 5.0), band=(1.0, 2000.0), period=1.0,
             cycles=5, settling_cycles=1, mode="ff", offset=(CENTRE, CENTRE), crest_factor=0.0, seed=1,
             rest=0.0, approach_time=0.0) -> TrajectoryGoal:
    """An IDENTIFY goal on one axis ("x" or "y"): open loop (mode "ff": amplitude and bias in V) or closed loop
    ("fb", "ff+fb": amplitude in m about offset). cycles = periods played, the first settling_cycles of them the
    transient; rest = s at the working point before the excitation (0 = the server's default)."""
    goal = _base("identify", axis, mode)
    goal.excitation = EXCITATIONS[excitation]
    goal.excitation_amplitude = amplitude
    goal.bias = list(bias)
    goal.band_min, goal.band_max = band
    goal.excitation_period = period
    goal.cycles = cycles
    goal.settling_cycles = settling_cycles
    goal.offset = list(offset)
    goal.crest_factor = crest_factor
    goal.seed = seed
    goal.duration = rest
    goal.approach_time = approach_time
    return goal


def raster(fast_axis, line_rate, lines, origin, size, slow_mode="staircase", turnaround=0.0, mode="ff+fb",
           settling_time=0.0, approach_time=0.0) -> TrajectoryGoal:
    """A RASTER goal over the rectangle origin .. origin + size (m, x y), `lines` lines at `line_rate` Hz."""
    goal = _base("raster", "xy", mode)
    goal.raster_fast_axis = {"x": 0, "y": 1}[fast_axis.lower()]
    goal.raster_line_rate = line_rate
    goal.raster_lines = lines
    goal.raster_origin = list(origin)
    goal.raster_size = list(size)
    goal.raster_slow_mode = SLOW_MODES[slow_mode.lower()]
    goal.raster_turnaround = turnaround
    goal.path_settling_time = settling_time
    goal.approach_time = approach_time
    return goal


def read_path_csv(stream, scale=1.0):
    """(times s, xs m, ys m) from CSV rows t,x,y (a first row that is not numbers is a header; '#' lines are
    comments); positions are multiplied by `scale` (1e-6 for um). Raises ValueError naming the line."""
    import csv
    times, xs, ys = [], [], []
    header = False
    for number, row in enumerate(csv.reader(stream), start=1):
        if not row or row[0].lstrip().startswith("#"):
            continue
        try:
            t, x, y = (float(v) for v in row[:3])
        except ValueError:
            if not times and not header:
                header = True   # one header row before the data
                continue
            raise ValueError(f"line {number}: expected three numbers t,x,y, got {','.join(row)!r}")
        times.append(t)
        xs.append(x * scale)
        ys.append(y * scale)
    if not times:
        raise ValueError("no rows t,x,y")
    return times, xs, ys


def learning(goal: TrajectoryGoal, passes: int, mode: str = "zero", save: bool = True,
             learning_gain: float = 0.0) -> TrajectoryGoal:
    """`goal` with iterative learning: `passes` passes (ignored by mode "play": the saved correction once), mode
    "zero" / "continue" / "play" (LEARNING_MODES), save the best correction, alpha (0: the controller's)."""
    goal.learning_passes = passes
    goal.learning_mode = LEARNING_MODES[mode]
    goal.save_learned = save
    goal.learning_gain = learning_gain
    return goal


def copy(goal: TrajectoryGoal) -> TrajectoryGoal:
    """An independent copy (the arrays too), label included."""
    return _copy.deepcopy(goal)


def nominal_duration(goal: TrajectoryGoal) -> float:
    """s, length of the trajectory proper (without approach), for progress displays and timeouts."""
    if goal.type == TrajectoryGoal.STEP:
        return goal.duration
    if goal.type == TrajectoryGoal.STAIRCASE:
        return (goal.step_count + 1) * goal.step_dwell
    if goal.type == TrajectoryGoal.PATH:
        if goal.path_time:
            return goal.path_time[-1] - goal.path_time[0]
        return max(len(goal.path_x), len(goal.path_y)) * SAMPLE_PERIOD
    if goal.type == TrajectoryGoal.RASTER:
        return goal.raster_lines / goal.raster_line_rate if goal.raster_line_rate > 0 else 0.0
    if goal.type == TrajectoryGoal.IDENTIFY:
        return goal.duration + (goal.cycles or 5) * goal.excitation_period
    frequency = goal.frequency
    if goal.type == TrajectoryGoal.CIRCLE and goal.speed > 0 and goal.amplitude > 0:
        frequency = goal.speed / (2 * math.pi * goal.amplitude)
    return goal.cycles / frequency if frequency > 0 else 0.0
