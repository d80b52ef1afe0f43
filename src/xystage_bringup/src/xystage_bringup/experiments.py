"""The experiments of Sec. V-VI of the paper as trajectory goals (SI units), in the order the suite runs them."""
from dataclasses import dataclass
from typing import List

from xystage_bringup import goals, paper

C = goals.CENTRE


@dataclass
class Experiment:
    name: str           # what it reproduces
    goal: object        # xystage_msgs/TrajectoryGoal


def suite(round_trips: int = paper.REPEATABILITY_ROUND_TRIPS, repeatability_dwell: float = 0.05) -> List[Experiment]:
    """Every experiment of the paper's Sec. V-VI. `round_trips` shortens the repeatability test (Fig. 23)."""
    if round_trips < 1:
        raise ValueError(f"round_trips must be >= 1, got {round_trips}")
    if not repeatability_dwell > 0:
        raise ValueError(f"repeatability_dwell must be > 0 s, got {repeatability_dwell}")
    out = []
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
    # Table VI, Figs. 24-25: 5 um p-p sines at 1 and 10 Hz, feedback only and feedforward + feedback
    for frequency, cycles, settling in ((1.0, 3, 1), (10.0, 10, 2)):
        for mode in ("fb", "ff+fb"):
            out.append(Experiment(f"Table VI: {frequency:g} Hz sine, {mode.upper()}",
                                  goals.periodic("sine", paper.SINE_AMPLITUDE, frequency, [C, C], "x", mode,
                                                 cycles=cycles, settling_cycles=settling)))
    # Eqs. 41-42: triangle with the harmonic feedforward
    for mode in ("fb", "ff+fb"):
        out.append(Experiment(f"Eq. 42: 5 um p-p 5 Hz triangle, {mode.upper()}",
                              goals.periodic("triangle", paper.SINE_AMPLITUDE, 5.0, [C, C], "x", mode, cycles=5,
                                             settling_cycles=1, harmonics=9)))
    # Figs. 26-27: 10 um circles at four speeds
    for speed in paper.CIRCLE_SPEEDS:
        out.append(Experiment(f"Figs. 26-27: circle at {speed * 1e6:.1f} um/s",
                              goals.circle(paper.CIRCLE_RADIUS, speed, centre=[C, C], mode="ff+fb", cycles=3,
                                           settling_cycles=1)))
    # Table V / Fig. 24(a): X over 30 um while Y holds, closed loop
    out.append(Experiment("Table V cross coupling: X triangle over 30 um, Y held",
                          goals.periodic("triangle", 15e-6, 0.5, [C, C], "x", "fb", cycles=2, settling_cycles=0,
                                         harmonics=9)))
    return out
