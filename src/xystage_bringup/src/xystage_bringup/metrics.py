"""Tracking and positioning metrics of the paper's Sec. VI, computed from full-rate samples.

Pure numpy (no ROS), so that the report recomputes every number independently of the controller's own
MetricsObserver and so that the math is unit-tested on closed forms. Inputs in SI (m, s); outputs in SI.
"""
import math
from dataclasses import dataclass, field
from typing import List, Sequence

import numpy as np


@dataclass
class TrackingErrors:
    """Table VI: maximum and root-mean-square tracking error of one axis, m."""
    mte: float
    rmste: float


def tracking_errors(reference: np.ndarray, position: np.ndarray) -> TrackingErrors:
    """MTE = max |r - p|, RMSTE = sqrt(mean((r - p)^2)) over the given samples."""
    error = np.asarray(reference, dtype=float) - np.asarray(position, dtype=float)
    if error.size == 0:
        raise ValueError("tracking_errors: no samples in the window")
    return TrackingErrors(float(np.max(np.abs(error))), float(np.sqrt(np.mean(error * error))))


@dataclass
class ContourErrors:
    """Fig. 27: radial (contour) error of a circle, m."""
    max: float
    rms: float


def contour_errors(x: np.ndarray, y: np.ndarray, centre: Sequence[float], radius: float) -> ContourErrors:
    """Contour error | |p - c| - R | of measured points p about the commanded centre c and radius R."""
    radial = np.hypot(np.asarray(x) - centre[0], np.asarray(y) - centre[1]) - radius
    if radial.size == 0:
        raise ValueError("contour_errors: no samples in the window")
    return ContourErrors(float(np.max(np.abs(radial))), float(np.sqrt(np.mean(radial * radial))))


@dataclass
class StepFigures:
    """Fig. 21 figures of one axis' step response. Times in s from the step edge; NaN when not reached."""
    height: float                # m, final reference - initial position
    rise_time: float             # 10 % to 90 % of the height
    time_constant: float         # to 63.2 % of the height
    overshoot: float             # fraction of the height beyond the final value
    settling_time: float         # last time outside +-2 % of the height
    steady_state_error: float    # m, mean(reference - position) over the last 10 % of the record


def _first_crossing(t: np.ndarray, progress: np.ndarray, level: float) -> float:
    """Time at which `progress` (0 at start, 1 at the final value) first reaches `level`, interpolated."""
    above = np.nonzero(progress >= level)[0]
    if above.size == 0:
        return math.nan
    k = int(above[0])
    if k == 0:
        return float(t[0])
    p0, p1 = progress[k - 1], progress[k]
    fraction = (level - p0) / (p1 - p0) if p1 != p0 else 0.0
    return float(t[k - 1] + fraction * (t[k] - t[k - 1]))


def step_figures(t: np.ndarray, position: np.ndarray, reference: np.ndarray, initial: float,
                 settle_band: float = 0.02) -> StepFigures:
    """Step figures of a response that starts at the step edge t[0] (t relative to the edge).

    `initial` is the position before the step; the final value is the reference at the end of the record.
    """
    t = np.asarray(t, dtype=float)
    position = np.asarray(position, dtype=float)
    reference = np.asarray(reference, dtype=float)
    final = float(reference[-1])
    height = final - initial
    if height == 0.0 or position.size < 3:
        raise ValueError("step_figures: the step has zero height or too few samples")
    progress = (position - initial) / height
    t10 = _first_crossing(t, progress, 0.1)
    t90 = _first_crossing(t, progress, 0.9)
    outside = np.nonzero(np.abs(progress - 1.0) > settle_band)[0]
    if outside.size == 0:
        settling = float(t[0])
    elif outside[-1] == progress.size - 1:
        settling = math.nan           # never settled inside the record
    else:
        settling = float(t[outside[-1] + 1])
    tail = max(1, position.size // 10)
    return StepFigures(
        height=height,
        rise_time=t90 - t10,
        time_constant=_first_crossing(t, progress, 1.0 - math.exp(-1.0)),
        overshoot=max(0.0, float(np.max(progress)) - 1.0),
        settling_time=settling,
        steady_state_error=float(np.mean(reference[-tail:] - position[-tail:])))


@dataclass
class Level:
    """One held level of a staircase: commanded value and the measured mean/deviation over its tail, m."""
    reference: float
    mean: float
    std: float
    other_axis_mean: float       # m, mean of the other (held) axis over the same samples


def staircase_levels(reference: np.ndarray, position: np.ndarray, other_position: np.ndarray,
                     tail_fraction: float = 0.5, min_samples: int = 4, tail_samples: int = 0) -> List[Level]:
    """Split a staircase record at its reference changes and average the last `tail_fraction` of each
    level (after the transient), or its last `tail_samples` samples when > 0 (one short reading, like an
    interferometer's). Levels shorter than `min_samples` are ignored."""
    reference = np.asarray(reference, dtype=float)
    edges = np.nonzero(np.diff(reference) != 0.0)[0] + 1
    bounds = [0, *edges.tolist(), reference.size]
    levels = []
    for start, stop in zip(bounds[:-1], bounds[1:]):
        if stop - start < min_samples:
            continue
        tail = tail_samples if tail_samples > 0 else int((stop - start) * tail_fraction)
        tail_start = stop - min(stop - start, max(min_samples // 2, tail))
        segment = slice(tail_start, stop)
        levels.append(Level(float(reference[start]), float(np.mean(position[segment])),
                            float(np.std(position[segment])), float(np.mean(other_position[segment]))))
    return levels


@dataclass
class RepeatabilityPoint:
    """Fig. 23 at one commanded position: spread over all passes and directions, m."""
    target: float
    mean: float
    repeatability: float          # +- half the range of the per-pass means
    std: float                    # standard deviation of the per-pass means
    deviation: float              # mean - target
    passes: int


@dataclass
class Repeatability:
    points: List[RepeatabilityPoint] = field(default_factory=list)
    repeatability: float = math.nan   # m, worst +- over all positions (Table V: +-19 nm)
    max_deviation: float = math.nan   # m, worst |mean - target| (Table V: 50 nm)
    cross_coupling: float = math.nan  # fraction, range of the held axis / range of the moving axis (Table V: 1.5 %)


def repeatability(passes: Sequence[Sequence[Level]], resolution: float = 1e-9) -> Repeatability:
    """Combine staircase passes (each a list of Levels, any direction) per commanded position.

    Positions are matched by their reference rounded to `resolution`.
    """
    by_target = {}
    other = []
    moving = []
    for levels in passes:
        for level in levels:
            key = round(level.reference / resolution)
            by_target.setdefault(key, []).append(level.mean)
            other.append(level.other_axis_mean)
            moving.append(level.mean)
    result = Repeatability()
    if not by_target:
        return result
    for key in sorted(by_target):
        values = np.asarray(by_target[key])
        target = key * resolution
        result.points.append(RepeatabilityPoint(
            target=target, mean=float(values.mean()), repeatability=float(np.ptp(values) / 2.0),
            std=float(values.std()), deviation=float(values.mean() - target), passes=int(values.size)))
    result.repeatability = max(p.repeatability for p in result.points)
    result.max_deviation = max(abs(p.deviation) for p in result.points)
    travel = float(np.ptp(moving))
    result.cross_coupling = float(np.ptp(other) / travel) if travel > 0 else math.nan
    return result


def moving_average(values: np.ndarray, samples: int) -> np.ndarray:
    """Mean of each run of `samples` consecutive values (valid part only); `samples` <= 1 returns the input."""
    values = np.asarray(values, dtype=float)
    if samples <= 1 or values.size < samples:
        return values
    cumulative = np.cumsum(np.insert(values, 0, 0.0))
    return (cumulative[samples:] - cumulative[:-samples]) / samples


def cross_coupling(moving: np.ndarray, held: np.ndarray, smoothing: int = 1) -> float:
    """Closed-loop cross coupling (Table V): range of the held axis over range of the moving axis, both
    averaged over `smoothing` samples first (a reading, not single noisy samples)."""
    moving, held = moving_average(moving, smoothing), moving_average(held, smoothing)
    travel = float(np.ptp(moving))
    if travel <= 0.0:
        raise ValueError("cross_coupling: the moving axis did not move")
    return float(np.ptp(held)) / travel


@dataclass
class LineErrors:
    """RASTER, one line over the linear part of its trace: the fast axis's RMS and max |error| and the slow axis's
    straightness (max - min of its error), m."""
    rms: float
    max: float
    straightness: float


def central_part(first: int, retrace_first: int, fraction: float = 0.8):
    """Loop indices (first, last inclusive) of the central `fraction` of a trace that starts at `first` and ends
    where its retrace starts: the same margin as the server's (round half the rest of the trace off each end)."""
    trace = retrace_first - first
    margin = int(math.floor(0.5 * (1.0 - fraction) * trace + 0.5))
    if trace - 2 * margin <= 0:
        raise ValueError(f"central_part: a trace of {trace} samples has no central {fraction:g}")
    return first + margin, first + trace - margin - 1


def line_errors(fast_reference: np.ndarray, fast_position: np.ndarray, slow_reference: np.ndarray,
                slow_position: np.ndarray) -> LineErrors:
    """LineErrors over the given samples (the central part of one trace)."""
    fast = np.asarray(fast_reference, dtype=float) - np.asarray(fast_position, dtype=float)
    slow = np.asarray(slow_reference, dtype=float) - np.asarray(slow_position, dtype=float)
    if fast.size == 0:
        raise ValueError("line_errors: no samples in the line")
    return LineErrors(float(np.sqrt(np.mean(fast * fast))), float(np.max(np.abs(fast))), float(np.ptp(slow)))


def loop_width(x: np.ndarray, y: np.ndarray, bins: int = 100) -> float:
    """Hysteresis loop width of y against x: the largest gap between the ascending (x rising)
    and descending branches, each averaged in `bins` equal bins of x over [min x, max x] (bins holding both
    branches only), as a fraction of y's range. The definition of xystage_control's identification::loopWidth
    (prandtl_ishlinskii.h), which the fit tool prints; 0 when x or y does not move or no bin holds both branches."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n = min(x.size, y.size)
    if n < 2 or bins < 1:
        return 0.0
    x, y = x[:n], y[:n]
    span, spread = float(np.ptp(x)), float(np.ptp(y))
    if not (span > 0.0 and spread > 0.0):
        return 0.0
    step = np.diff(x)
    # direction per sample from the second on: 0 rising, 1 falling; where x holds, the previous direction
    direction = np.where(step > 0, 0, np.where(step < 0, 1, -1))
    for k in range(direction.size):   # hold: carry the last direction (the C++ starts at "rising")
        if direction[k] < 0:
            direction[k] = direction[k - 1] if k else 0
    bin_of = np.minimum(bins - 1, ((x[1:] - x.min()) / span * bins).astype(int))
    widest = 0.0
    for b in np.unique(bin_of):
        here = bin_of == b
        up, down = y[1:][here & (direction == 0)], y[1:][here & (direction == 1)]
        if up.size and down.size:
            widest = max(widest, abs(float(up.mean()) - float(down.mean())))
    return widest / spread
