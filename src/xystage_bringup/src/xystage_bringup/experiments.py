"""The paper's experiments (Sec. V-VI) from the one table config/experiments.yaml, which control_bench and the
C++ tests read too (xystage_control/testing/paper_experiments.h); as labelled trajectory goals (SI units), in the order
the suite runs them."""
import os
import re
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import yaml

from xystage_bringup import goals

LABEL_PATTERN = re.compile(r"^[a-z0-9_]+$")
REPORTS = ("setup", "resolution", "step", "repeatability", "sine", "triangle", "circle", "cross_coupling",
           "hysteresis")
ENTRY_KEYS = {"label", "reproduces", "report", "goal", "fallbacks", "round_trips"}
PAIR_FIELDS = ("target", "offset")
FLOAT_FIELDS = ("step_height", "step_dwell", "duration", "amplitude", "frequency", "speed", "approach_time")
INT_FIELDS = ("step_count", "direction", "cycles", "settling_cycles", "harmonics")
ENUM_FIELDS = {"type": goals.TYPES, "axes": goals.AXES, "mode": goals.MODES, "learning_mode": goals.LEARNING_MODES}
# Learning: a goal with learning_passes > 0 is an ILC row; the suite runs it only when asked (--learning)
FLOAT_FIELDS += ("learning_gain",)
INT_FIELDS += ("learning_passes",)
BOOL_FIELDS = ("save_learned",)
GOAL_FIELDS = set(PAIR_FIELDS) | set(FLOAT_FIELDS) | set(INT_FIELDS) | set(ENUM_FIELDS) | set(BOOL_FIELDS)
SEPARATOR = "/"   # goal label = "<experiment label>" or "<experiment label>/<pass or fallback>"


@dataclass
class TableEntry:
    """One experiment of config/experiments.yaml."""
    label: str
    reproduces: str
    report: str
    goal: object                                        # xystage_msgs/TrajectoryGoal, label set
    fallbacks: List[object] = field(default_factory=list)
    round_trips: int = 0


@dataclass
class Experiment:
    """One step of the suite: a labelled goal and, tried in order when the server rejects it as INVALID_GOAL
    (for example a path whose inverse-model voltage leaves the 0-10 V range), the nearest experiments this
    stage can do, reported as such."""
    name: str
    goal: object
    fallbacks: List[object] = field(default_factory=list)


def default_path() -> str:
    """$XYSTAGE_EXPERIMENTS, else config/experiments.yaml of the xystage_bringup package."""
    if os.environ.get("XYSTAGE_EXPERIMENTS"):
        return os.environ["XYSTAGE_EXPERIMENTS"]
    import rospkg
    return os.path.join(rospkg.RosPack().get_path("xystage_bringup"), "config", "experiments.yaml")


def experiment_of(label: str) -> str:
    """The table label a goal label belongs to ("fig23_repeatability/forward_2" -> "fig23_repeatability")."""
    return (label or "").split(SEPARATOR, 1)[0]


def _goal_fields(goal, values, where: str, path: str) -> None:
    if not isinstance(values, dict):
        raise ValueError(f"{path}: {where} must be a mapping of goal fields, got {values!r}")
    for key, value in values.items():
        name = f"{where}.{key}"
        if key not in GOAL_FIELDS:
            raise ValueError(f"{path}: {name}: unknown goal field (known: {', '.join(sorted(GOAL_FIELDS))})")
        try:
            if key in ENUM_FIELDS:
                if str(value).lower() not in ENUM_FIELDS[key]:
                    raise ValueError(f"one of {', '.join(ENUM_FIELDS[key])}")
                setattr(goal, key, ENUM_FIELDS[key][str(value).lower()])
            elif key in PAIR_FIELDS:
                if not isinstance(value, list) or len(value) != 2:
                    raise ValueError("a list [x, y] in m")
                setattr(goal, key, [float(v) for v in value])
            elif key in INT_FIELDS:
                if isinstance(value, bool) or not isinstance(value, int):
                    raise ValueError("an integer")
                if key == "learning_passes" and value < 0:
                    raise ValueError("an integer >= 0")
                setattr(goal, key, value)
            elif key in BOOL_FIELDS:
                if not isinstance(value, bool):
                    raise ValueError("true or false")
                setattr(goal, key, value)
            else:
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise ValueError("a number (SI units)")
                setattr(goal, key, float(value))
        except (TypeError, ValueError) as error:
            raise ValueError(f"{path}: {name} = {value!r} must be {error}") from None


def load_table(path: Optional[str] = None) -> List[TableEntry]:
    """Every entry of the table, validated; ValueError names the file and the key that is wrong."""
    path = path or default_path()
    with open(path) as f:
        document = yaml.safe_load(f)
    if not isinstance(document, dict) or not isinstance(document.get("experiments"), list):
        raise ValueError(f"{path}: needs a list 'experiments'")
    entries, seen = [], set()
    for n, item in enumerate(document["experiments"]):
        where = f"experiments[{n}]"
        if not isinstance(item, dict):
            raise ValueError(f"{path}: {where} must be a mapping")
        unknown = set(item) - ENTRY_KEYS
        if unknown:
            raise ValueError(f"{path}: {where}.{sorted(unknown)[0]}: unknown key (known: {', '.join(sorted(ENTRY_KEYS))})")
        label = item.get("label")
        if not isinstance(label, str) or not LABEL_PATTERN.match(label):
            raise ValueError(f"{path}: {where}.label = {label!r} must be [a-z0-9_]+")
        if label in seen:
            raise ValueError(f"{path}: {where}.label = {label!r} appears twice")
        seen.add(label)
        where = f"experiments[{n}] ({label})"
        if item.get("report") not in REPORTS:
            raise ValueError(f"{path}: {where}.report = {item.get('report')!r} must be one of {', '.join(REPORTS)}")
        for key in ("type", "axes", "mode"):
            if key not in (item.get("goal") or {}):
                raise ValueError(f"{path}: {where}.goal.{key} is missing")
        goal = goals.TrajectoryGoal()
        _goal_fields(goal, item["goal"], where + ".goal", path)
        goal.label = label
        fallbacks = []
        for k, override in enumerate(item.get("fallbacks") or []):
            fallback = goals.copy(goal)
            _goal_fields(fallback, override, f"{where}.fallbacks[{k}]", path)
            fallback.label = f"{label}{SEPARATOR}fallback_{k + 1}"
            fallbacks.append(fallback)
        round_trips = item.get("round_trips", 0)
        if isinstance(round_trips, bool) or not isinstance(round_trips, int) or round_trips < 0:
            raise ValueError(f"{path}: {where}.round_trips = {round_trips!r} must be an integer >= 0")
        if round_trips and goal.type != goals.TYPES["staircase"]:
            raise ValueError(f"{path}: {where}.round_trips needs a staircase goal")
        entries.append(TableEntry(label, str(item.get("reproduces", "")), item["report"], goal, fallbacks,
                                  round_trips))
    return entries


def learns(entry: TableEntry) -> bool:
    """An ILC row: its goal learns over passes (learning_passes > 0 or learning_mode play)."""
    return entry.goal.learning_passes > 0 or entry.goal.learning_mode == goals.LEARNING_MODES["play"]


def report_kinds(entries: List[TableEntry]) -> Dict[str, str]:
    """Table label -> what the report takes from it."""
    return {entry.label: entry.report for entry in entries}


def suite(round_trips: Optional[int] = None, repeatability_dwell: Optional[float] = None,
          path: Optional[str] = None, learning: str = "skip", hysteresis: bool = False) -> List[Experiment]:
    """Every experiment of the table as labelled goals. `round_trips` and `repeatability_dwell` override the
    table's repeatability test (Fig. 23) to shorten it. `learning`: "skip" leaves the ILC rows (learns()) out,
    "also" runs them after the others' places in the table, "only" runs the ILC rows and the set-up moves (report: setup) only. `hysteresis`: also run the open-loop
    hysteresis rows (report: hysteresis), which the default run leaves out (tens of seconds of slow triangle)."""
    if learning not in ("skip", "also", "only"):
        raise ValueError(f"learning must be skip, also or only, got {learning!r}")
    if round_trips is not None and round_trips < 1:
        raise ValueError(f"round_trips must be >= 1, got {round_trips}")
    if repeatability_dwell is not None and not repeatability_dwell > 0:
        raise ValueError(f"repeatability_dwell must be > 0 s, got {repeatability_dwell}")
    out = []
    for entry in load_table(path):
        if learns(entry):
            wanted = learning != "skip"
        elif entry.report == "hysteresis":
            wanted = hysteresis
        else:
            wanted = learning != "only" or entry.report == "setup"
        if not wanted:
            continue
        if not entry.round_trips:
            out.append(Experiment(entry.reproduces, entry.goal, entry.fallbacks))
            continue
        trips = round_trips or entry.round_trips
        forward = goals.copy(entry.goal)
        if repeatability_dwell is not None:
            forward.step_dwell = repeatability_dwell
        backward = goals.copy(forward)
        backward.target = [forward.target[0], forward.target[1]]
        moving = 0 if forward.axes & goals.AXES["x"] else 1
        backward.target[moving] += forward.step_count * forward.step_height
        backward.step_height = -forward.step_height
        for trip in range(1, trips + 1):
            for direction, template in (("forward", forward), ("backward", backward)):
                goal = goals.copy(template)
                goal.label = f"{entry.label}{SEPARATOR}{direction}_{trip}"
                out.append(Experiment(f"{entry.reproduces}: {direction} pass {trip}/{trips}", goal))
    return out
