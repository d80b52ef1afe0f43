"""Building xystage_msgs/TrajectoryGoal messages in SI units (used by stage_client and experiment_suite)."""
import copy as _copy
import math

import numpy as np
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
IMAGE_BINNINGS = {"measured": TrajectoryGoal.IMAGE_BINNING_MEASURED,
                  "reference": TrajectoryGoal.IMAGE_BINNING_REFERENCE}
RASTER_IMAGE_PIXELS = 256   # default pixels along a raster's fast axis (at most its trace's samples)
PATH_IMAGE_PIXELS = 128     # default pixels per side of a PATH's image (what a path fills depends on it: give them)
MAX_TURN_RATE = 100.0       # turns/s, default cap of a spiral's rotation near its centre
SPIRAL_BRAKE_TURNS = 1.0    # turns at the end of a spiral over which it slows to its starting speed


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


def path(times, xs, ys, axes="xy", mode="ff+fb", settling_time=0.0, approach_time=0.0,
         image_input="", image_pixels=None, image_binning="measured", image_origin=(0.0, 0.0),
         image_size=(0.0, 0.0)) -> TrajectoryGoal:
    """A PATH goal: positions (m) at `times` (s, strictly increasing), or samples at Ts when `times` is empty.
    An axis not in `axes` gets no array (the server refuses arrays for held axes). image_*: see image()."""
    goal = _base("path", axes, mode)
    goal.path_time = list(times)
    goal.path_x = list(xs) if goal.axes & TrajectoryGoal.AXIS_X else []
    goal.path_y = list(ys) if goal.axes & TrajectoryGoal.AXIS_Y else []
    goal.path_settling_time = settling_time
    goal.approach_time = approach_time
    return image(goal, image_input, image_pixels, image_binning, image_origin, image_size)


def spiral(radius, duration, turns, centre=(CENTRE, CENTRE), mode="ff+fb", max_turn_rate=MAX_TURN_RATE,
           settling_time=0.0, approach_time=0.0, image_input="", image_pixels=None, image_binning="measured",
           image_origin=(0.0, 0.0), image_size=(0.0, 0.0)) -> TrajectoryGoal:
    """An Archimedean spiral PATH from `centre` (m, x y) out to `radius` (m) in `turns` turns (constant turn spacing
    radius / turns) and `duration` s, as samples at Ts (played sample-exact, counter-clockwise).

    The spiral runs at constant linear speed, not constant angular speed: then every Ts sample covers the same
    length of path and, the turns being equally spaced, every unit of area gets the same number of samples, so an
    image's pixels fill evenly (at constant angular speed the outer turns run fastest: the pixels there get the
    fewest samples and are the first left empty, while the centre is oversampled). Near the centre constant linear
    speed would need an ever faster rotation (v / r), so the rotation is capped at `max_turn_rate` turns/s (Hz):
    inside the radius v / (2 pi max_turn_rate) the spiral turns at that rate, outside at the speed that ends it in
    `duration`. In its last turn it slows smoothly to the speed it starts with: a stop from full speed within
    one sample would ask the feedforward for more than the amplifier's range. The speed is what the duration makes
    it, about pi radius^2 / (turn spacing x duration): X, an integrator above 2 Hz, reaches ~220 um/s within the
    amplifier's range (a faster spiral is refused, naming the slowdown that fits). image_*: see image()."""
    xs, ys = spiral_samples(radius, duration, turns, centre, max_turn_rate)
    return path([], xs, ys, "xy", mode, settling_time, approach_time, image_input, image_pixels, image_binning,
                image_origin, image_size)


def _spiral_time(theta, a, speed, omega_max, brake):
    """s to reach each angle of `theta` (rad, ascending from 0) along r = a theta (arc ds/dtheta = a sqrt(1 + theta^2))
    at linear speed `speed`, turning at most at omega_max, and slowing in the last `brake` rad to the speed at the
    centre (a omega_max), v^2 along a raised cosine (a deceleration that starts and ends at zero):
    dt/dtheta = max(1 / omega_max, ds/dtheta / v(theta))."""
    end_speed = min(speed, a * omega_max)
    into_brake = np.clip((theta - (theta[-1] - brake)) / brake, 0.0, 1.0)
    v = np.sqrt(end_speed ** 2 + (speed ** 2 - end_speed ** 2) * 0.5 * (1.0 + np.cos(np.pi * into_brake)))
    dt = np.maximum(1.0 / omega_max, a * np.sqrt(1.0 + theta ** 2) / v)
    return np.concatenate(([0.0], np.cumsum(0.5 * (dt[1:] + dt[:-1]) * np.diff(theta))))


def spiral_samples(radius, duration, turns, centre=(CENTRE, CENTRE), max_turn_rate=MAX_TURN_RATE):
    """(xs, ys) m: the spiral of spiral() at the loop's Ts, from the centre (the first sample) to the outer radius
    (the last). Raises ValueError naming the argument that is out of range."""
    for name, value in (("radius", radius), ("duration", duration), ("turns", turns),
                        ("max_turn_rate", max_turn_rate)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"spiral: {name} must be > 0, got {value}")
    if turns / duration > max_turn_rate:
        raise ValueError(f"spiral: {turns:g} turns in {duration:g} s is more than max_turn_rate "
                         f"{max_turn_rate:g} turns/s")
    a = radius / (2.0 * math.pi * turns)       # m per radian: r = a theta
    end = 2.0 * math.pi * turns
    theta = np.linspace(0.0, end, max(100000, int(2000 * turns)) + 1)
    omega_max = 2.0 * math.pi * max_turn_rate
    brake = 2.0 * math.pi * min(SPIRAL_BRAKE_TURNS, 0.5 * turns)
    # the linear speed that ends the spiral in `duration` (the time falls as the speed rises: bisection)
    lo, hi = 1e-12, 1.0
    for _ in range(80):
        speed = math.sqrt(lo * hi)
        if _spiral_time(theta, a, speed, omega_max, brake)[-1] > duration:
            lo = speed
        else:
            hi = speed
    t_of_theta = _spiral_time(theta, a, hi, omega_max, brake)
    if t_of_theta[-1] > duration * (1.0 + 1e-9):
        raise ValueError(f"spiral: {radius:g} m in {turns:g} turns needs more than 1 m/s to end in {duration:g} s")
    t_of_theta *= duration / t_of_theta[-1]    # the bisection's last relative 1e-15, so that the end is exact
    count = int(round(duration / SAMPLE_PERIOD)) + 1
    angle = np.interp(np.arange(count) * (duration / (count - 1)), t_of_theta, theta)
    r = a * angle
    return list(centre[0] + r * np.cos(angle)), list(centre[1] + r * np.sin(angle))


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
           settling_time=0.0, approach_time=0.0, image_input="", image_pixels=None, image_binning="measured",
           image_origin=(0.0, 0.0), image_size=(0.0, 0.0)) -> TrajectoryGoal:
    """A RASTER goal over the rectangle origin .. origin + size (m, x y), `lines` lines at `line_rate` Hz.
    image_*: see image()."""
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
    return image(goal, image_input, image_pixels, image_binning, image_origin, image_size)


def default_image_pixels(goal: TrajectoryGoal):
    """(columns, rows) of an image when none are asked for: a RASTER's RASTER_IMAGE_PIXELS along its fast axis and
    one row per line along the slow one; a PATH's PATH_IMAGE_PIXELS square."""
    if goal.type == TrajectoryGoal.RASTER:
        pixels = [0, 0]
        pixels[goal.raster_fast_axis], pixels[1 - goal.raster_fast_axis] = RASTER_IMAGE_PIXELS, goal.raster_lines
        return pixels
    return [PATH_IMAGE_PIXELS, PATH_IMAGE_PIXELS]


def image(goal: TrajectoryGoal, input_name="", pixels=None, binning="measured", origin=(0.0, 0.0),
          size=(0.0, 0.0)) -> TrajectoryGoal:
    """`goal` (RASTER or PATH) asking for an image of the auxiliary input `input_name` ("" = none: the image fields
    stay 0): `pixels` (columns along x, rows along y; None = default_image_pixels), `binning` "measured" (by the
    measured position) or "reference", `origin` and `size` (m, x y; both size 0 = the scan's own extent)."""
    if not input_name:
        return goal
    if binning not in IMAGE_BINNINGS:
        raise ValueError(f"image binning must be one of {sorted(IMAGE_BINNINGS)}, got {binning!r}")
    goal.image_input = input_name
    goal.image_pixels = [int(p) for p in (pixels if pixels is not None else default_image_pixels(goal))]
    goal.image_binning = IMAGE_BINNINGS[binning]
    goal.image_origin = [float(v) for v in origin]
    goal.image_size = [float(v) for v in size]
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
