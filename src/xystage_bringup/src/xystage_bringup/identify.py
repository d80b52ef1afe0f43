"""stage_identify's core: the plan of open-loop IDENTIFY runs, their goals, and the run files
the fit reads, written from a recording: <out>/<name>.csv (index,u_x,u_y,y_x,y_y[,r_x,r_y]: loop index, V, V, m, m,
m, m) and <out>/<name>.yaml (excited_axis, loop, amplitude, bias, excitation). The CSV holds the excitation the
loop played, every period of it (the transient ones too: the YAML's transient_periods says how many lead), and
nothing of the approach and the rest before it. ROS-free except for the messages, so that it is testable."""
import math
import os
from dataclasses import dataclass, field
from typing import List, Optional, Sequence

import numpy as np
import yaml

from xystage_bringup import goals

KIND_NAMES = {value: name for name, value in goals.EXCITATIONS.items()}
OPEN_LOOP_MODE = goals.MODES["ff"]


@dataclass
class ExcitationSettings:
    """What every run of one stage_identify call shares (SI units)."""
    kind: str = "multisine"
    band: Sequence[float] = (1.0, 2000.0)   # Hz
    period: float = 1.0                      # s
    cycles: int = 5                          # periods played ...
    settling_cycles: int = 1                 # ... the first of them the transient
    crest_factor: float = 0.0
    seed: int = 1
    bias: Sequence[float] = (5.0, 5.0)       # V, both axes

    @classmethod
    def short(cls) -> "ExcitationSettings":
        """The CI version: 0.5 s periods from 2 Hz, 3 of them (1 transient)."""
        return cls(band=(2.0, 2000.0), period=0.5, cycles=3, settling_cycles=1)


@dataclass
class Run:
    name: str            # file stem
    axis: str            # "x" | "y"
    amplitude: float     # V peak (open loop)
    goal: object = None  # xystage_msgs/TrajectoryGoal
    result: object = None
    files: List[str] = field(default_factory=list)


def plan(axes: Sequence[str], amplitudes: Sequence[float], settings: ExcitationSettings) -> List[Run]:
    """One open-loop IDENTIFY run per axis and amplitude, named <axis>_<kind>_<amplitude>V."""
    runs = []
    for axis in axes:
        if axis not in ("x", "y"):
            raise ValueError(f"axes: {axis!r} is not x or y")
        for amplitude in amplitudes:
            if not amplitude > 0:
                raise ValueError(f"amplitudes: {amplitude!r} must be > 0 V")
            name = f"{axis}_{settings.kind}_{amplitude:g}V".replace(".", "p")
            goal = goals.identify(axis, settings.kind, amplitude, tuple(settings.bias), tuple(settings.band),
                                  settings.period, settings.cycles, settings.settling_cycles, "ff",
                                  crest_factor=settings.crest_factor, seed=settings.seed)
            goal.label = f"identify/{name}"
            runs.append(Run(name, axis, amplitude, goal))
    return runs


def period_samples(goal, sample_period: float) -> int:
    return int(round(goal.excitation_period / sample_period))


def excitation_span(goal, result, sample_period: float):
    """(first, last) loop indices of the excitation the loop played: the result's window (the measured periods)
    with the transient periods before it."""
    n = period_samples(goal, sample_period)
    first = int(result.window_first_index) - goal.settling_cycles * n
    last = int(result.window_last_index)
    if last - first + 1 != goal.cycles * n:
        raise ValueError(f"the result's window {result.window_first_index}..{result.window_last_index} and "
                         f"{goal.settling_cycles} transient periods hold {last - first + 1} samples, not "
                         f"cycles x period = {goal.cycles * n}")
    return first, last


def run_description(goal, sample_period: float) -> dict:
    """The run's YAML (the format xystage_identify_fit reads)."""
    axis = "x" if goal.axes == goals.AXES["x"] else "y"
    open_loop = goal.mode == OPEN_LOOP_MODE
    return {
        "excited_axis": axis,
        "loop": "open" if open_loop else "closed",
        "amplitude": float(goal.excitation_amplitude),
        "bias": [float(goal.bias[0]), float(goal.bias[1])],
        "excitation": {
            "kind": KIND_NAMES[goal.excitation],
            "sample_period": float(sample_period),
            "amplitude": float(goal.excitation_amplitude),
            "f_min": float(goal.band_min),
            "f_max": float(goal.band_max),
            "period": float(goal.excitation_period),
            "periods": int(goal.cycles),
            "transient_periods": int(goal.settling_cycles),
            "crest_factor": float(goal.crest_factor),
            "seed": int(goal.seed),
        },
    }


def write_run(out: str, name: str, goal, result, samples) -> List[str]:
    """<out>/<name>.csv and .yaml from the recorded SampleSeries `samples`; returns their paths."""
    first, last = excitation_span(goal, result, samples.period)
    window = samples.window(first, last)
    if len(window) != last - first + 1:
        raise ValueError(f"{name}: samples {first}..{last} are not all recorded ({len(window)} of {last - first + 1}; "
                         "skipped slots under real-time pacing?)")
    description = run_description(goal, samples.period)
    closed = description["loop"] == "closed"
    columns = [window.index.astype(np.float64), window.command[0], window.command[1], window.position[0],
               window.position[1]]
    header = "index,u_x,u_y,y_x,y_y"
    if closed:
        columns += [window.reference[0], window.reference[1]]
        header += ",r_x,r_y"
    os.makedirs(out, exist_ok=True)
    csv_path = os.path.join(out, name + ".csv")
    with open(csv_path, "w") as f:
        f.write(header + "\n")
        for row in zip(*columns):
            # repr-exact doubles: the fit sees the very voltages the loop wrote
            f.write(f"{int(row[0])}," + ",".join(repr(float(v)) for v in row[1:]) + "\n")
    yaml_path = os.path.join(out, name + ".yaml")
    with open(yaml_path, "w") as f:
        f.write(f"# stage_identify run {name}: {len(window)} samples in {name}.csv (loop indices {first}..{last})\n")
        yaml.safe_dump(description, f, default_flow_style=None, sort_keys=False)
    return [csv_path, yaml_path]


def read_run_csv(path: str) -> dict:
    """Column name -> numpy array of a run CSV (the reader the tests use)."""
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, k] for k, name in enumerate(header)}


def triangle_amplitude(bias: float) -> float:
    """V peak of the hysteresis triangle about `bias`: as far as the 0-10 V input range allows."""
    amplitude = min(bias, 10.0 - bias)
    if not amplitude > 0:
        raise ValueError(f"bias {bias:g} V leaves no room for the hysteresis triangle inside 0 .. 10 V")
    return amplitude


def hysteresis_settings(bias: float, short: bool = False) -> ExcitationSettings:
    """The triangle runs that come first on a hysteretic stage: 0.1 Hz (short: 0.5 Hz), one transient period then
    one measured."""
    return ExcitationSettings(kind="triangle", period=2.0 if short else 10.0, cycles=2, settling_cycles=1,
                              bias=(bias, bias))


def kind_of(run: Run) -> str:
    return KIND_NAMES[run.goal.excitation]


def pick_for_fit(runs: Sequence[Run], axis: str, kind: Optional[str] = None) -> Optional[Run]:
    """The run of `axis` (and of excitation `kind`, if given) the plant is fitted from: the largest amplitude (the
    large-signal gain, nearest to how the paper identified with square waves); None when the axis has no
    successful run."""
    done = [r for r in runs if r.axis == axis and r.files and (kind is None or kind_of(r) == kind)]
    return max(done, key=lambda r: r.amplitude) if done else None


def describe_run(run: Run, csv: dict) -> str:
    axis = 0 if run.axis == "x" else 1
    u = csv["u_x" if axis == 0 else "u_y"]
    y = csv["y_x" if axis == 0 else "y_y"]
    return (f"{run.name}: {len(u)} samples, u_{run.axis} {u.min():.3f} .. {u.max():.3f} V, "
            f"y_{run.axis} {y.min()*1e6:.3f} .. {y.max()*1e6:.3f} um (peak-to-peak {np.ptp(y)*1e6:.3f} um)")


def parse_list(text: str, kind=float) -> List:
    try:
        values = [kind(v) for v in text.replace(" ", "").split(",") if v]
    except ValueError:
        raise ValueError(f"{text!r} is not a comma-separated list") from None
    if not values or any(isinstance(v, float) and not math.isfinite(v) for v in values):
        raise ValueError(f"{text!r} is not a comma-separated list of finite numbers")
    return values
