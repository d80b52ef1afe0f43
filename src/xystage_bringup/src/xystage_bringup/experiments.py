"""The experiments of Sec. V-VI of the paper as trajectory goals (SI units), in the order the suite runs them."""
import math
from dataclasses import dataclass, field
from typing import List

from xystage_bringup import goals, paper

C = goals.CENTRE
FALLBACK_RADII = (7.5e-6, 5e-6, 4e-6, 3e-6, 2e-6)   # m
MEASURED_CYCLES = 3      # periods in the metrics window of every periodic experiment
SETTLING_TIME = 1.0      # s excluded before the window (at least two periods)


def settling_cycles(frequency: float) -> int:
    return max(2, int(math.ceil(SETTLING_TIME * frequency - 1e-9)))


@dataclass
class Experiment:
    name: str           # what it reproduces
    goal: object        # xystage_msgs/TrajectoryGoal
    # Tried in order when the server rejects `goal` as INVALID_GOAL (for example a path whose inverse-model
    # voltage leaves the 0-10 V range): the nearest experiment this stage can do, reported as such.
    fallbacks: List[object] = field(default_factory=list)


def suite(round_trips: int = paper.REPEATABILITY_ROUND_TRIPS, repeatability_dwell: float = 0.1) -> List[Experiment]:
    """Every experiment of the paper's Sec. V-VI. `round_trips` shortens the repeatability test (Fig. 23)."""
    if round_trips < 1:
        raise ValueError(f"round_trips must be >= 1, got {round_trips}")
    if not repeatability_dwell > 0:
        raise ValueError(f"repeatability_dwell must be > 0 s, got {repeatability_dwell}")
    out = []
    # both axes to the middle of the travel first: an axis left at 0 m sits against the 0 V end of its range
    out.append(Experiment("set-up: both axes to the centre", goals.step([C, C], "xy", "fb", duration=0.5)))
    # Fig. 20: 3 nm staircase with the PID only
    out.append(Experiment("Fig. 20 resolution: 3 nm staircase on X",
                          goals.staircase([C, C], paper.RESOLUTION, 10, 0.1, "x", "fb")))
    # Fig. 21: 5 um step on X from a settled start
    out.append(Experiment("Fig. 21 set-up: hold X at 15 um", goals.step([15e-6, C], "x", "fb", duration=0.1)))
    out.append(Experiment("Fig. 21: 5 um step on X", goals.step([15e-6 + paper.STEP_HEIGHT, C], "x", "fb",
                                                              duration=0.2)))
    # Fig. 23 / Table V: 15 positions along X, 2 um apart, back and forth
    first = 5e-6
    last = first + (paper.REPEATABILITY_POSITIONS - 1) * paper.REPEATABILITY_STEP
    count = paper.REPEATABILITY_POSITIONS - 1
    for trip in range(round_trips):
        out.append(Experiment(f"Fig. 23 repeatability: forward pass {trip + 1}/{round_trips}",
                              goals.staircase([first, C], paper.REPEATABILITY_STEP, count, repeatability_dwell,
                                              "x", "fb")))
        out.append(Experiment(f"Fig. 23 repeatability: backward pass {trip + 1}/{round_trips}",
                              goals.staircase([last, C], -paper.REPEATABILITY_STEP, count, repeatability_dwell,
                                              "x", "fb")))
    # Table VI, Figs. 24-25: 5 um p-p sines at 1 and 10 Hz, feedback only and feedforward + feedback.
    # Metrics over MEASURED_CYCLES periods after settling (creep and the integrator need about 1 s).
    for frequency in (1.0, 10.0):
        for mode in ("fb", "ff+fb"):
            settle = settling_cycles(frequency)
            out.append(Experiment(f"Table VI: {frequency:g} Hz sine, {mode.upper()}",
                                  goals.periodic("sine", paper.SINE_AMPLITUDE, frequency, [C, C], "x", mode,
                                                 cycles=settle + MEASURED_CYCLES, settling_cycles=settle)))
    # Eqs. 41-42: triangle with the harmonic feedforward
    for mode in ("fb", "ff+fb"):
        settle = settling_cycles(5.0)
        out.append(Experiment(f"Eq. 42: 5 um p-p 5 Hz triangle, {mode.upper()}",
                              goals.periodic("triangle", paper.SINE_AMPLITUDE, 5.0, [C, C], "x", mode,
                                             cycles=settle + MEASURED_CYCLES, settling_cycles=settle, harmonics=9)))
    # Figs. 26-27: 10 um circles at four speeds (1, 2, 4, 8 Hz). Eq. (37) has a pole near 2 Hz, so at 4 and
    # 8 Hz the inverse needs more than the 0-10 V amplifier input for 10 um; then the same frequency is run
    # with the largest of FALLBACK_RADII the server accepts.
    for speed in paper.CIRCLE_SPEEDS:
        frequency = speed / (2 * math.pi * paper.CIRCLE_RADIUS)
        settle = settling_cycles(frequency)

        def circle(radius):
            return goals.circle(radius, 2 * math.pi * radius * frequency, centre=[C, C], mode="ff+fb",
                                cycles=settle + MEASURED_CYCLES, settling_cycles=settle)
        out.append(Experiment(f"Figs. 26-27: circle at {speed * 1e6:.1f} um/s", circle(paper.CIRCLE_RADIUS),
                              [circle(r) for r in FALLBACK_RADII]))
    # Table V / Fig. 24(a): X over 30 um while Y holds, closed loop
    # slow (0.25 Hz): the harmonics of a 30 um triangle must stay inside 0-10 V through Eq. (37)'s 2 Hz pole
    out.append(Experiment("Table V cross coupling: X triangle over 30 um, Y held",
                          goals.periodic("triangle", 15e-6, 0.25, [C, C], "x", "fb", cycles=2, settling_cycles=1,
                                         harmonics=9)))
    return out
