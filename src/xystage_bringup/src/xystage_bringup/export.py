"""Recorded data out as CSV, for any tool: one file per goal with its samples (SI units, the header names
them) and one summary file with the report's metrics per goal (stage_report --csv DIR)."""
import csv
import math
import os
import re
from typing import List

import numpy as np

from xystage_bringup.report import GoalAnalysis

SAMPLE_COLUMNS = ["index", "t [s]", "reference_x [m]", "reference_y [m]", "position_x [m]", "position_y [m]",
                  "command_x [V]", "command_y [V]", "error_x [m]", "error_y [m]"]
SUMMARY_COLUMNS = ["goal", "label", "kind", "description", "status", "file", "trajectory_first_index",
                   "window_first_index", "window_last_index", "samples",
                   "mte_x [m]", "rmste_x [m]", "mte_y [m]", "rmste_y [m]", "contour_max [m]", "contour_rms [m]",
                   "step_axis", "step_height [m]", "time_constant [s]", "rise_time [s]", "overshoot [1]",
                   "settling_time [s]", "steady_state_error [m]", "slew_limited", "cross_coupling [1]", "problems"]
SUMMARY_NAME = "summary.csv"


def goal_file_name(number: int, analysis: GoalAnalysis) -> str:
    """'03_fig21_step_5um.csv': the goal's number (unique, in run order) and its label ('/' of a pass or
    fallback becomes '.'); 'goal' for goals without a label."""
    label = re.sub(r"[^A-Za-z0-9_.-]", "_", (analysis.label or "goal").replace("/", "."))
    return f"{number:02d}_{label}.csv"


def _number(value: float) -> str:
    return "" if value is None or not math.isfinite(value) else repr(float(value))


def sample_columns(move) -> List[str]:
    """SAMPLE_COLUMNS, then one column per auxiliary input ("detector [V]": its name and unit) and "triggers" (the
    Triggers bitmask written in the sample)."""
    aux = [f"{name} [{unit or '1'}]" for name, unit in zip(move.aux_names, move.aux_units)]
    return SAMPLE_COLUMNS + aux + ["triggers"]


def write_goal_samples(path: str, analysis: GoalAnalysis) -> int:
    """The goal's samples from its trajectory's first sample to the end of its metrics window; t from the
    first of them. Returns the number of rows."""
    move = analysis.move
    error = move.reference - move.position
    columns = [move.index, move.t, move.reference[0], move.reference[1], move.position[0], move.position[1],
               move.command[0], move.command[1], error[0], error[1], *move.aux]
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(sample_columns(move))
        for row, triggers in zip(zip(*columns), move.triggers):
            writer.writerow([str(int(row[0]))] + [repr(float(v)) for v in row[1:]] + [str(int(triggers))])
    return len(move)


def _summary_row(number: int, a: GoalAnalysis, file_name: str) -> List[str]:
    result = a.record.result
    row = {"goal": str(number), "label": a.label, "kind": a.kind, "description": a.description,
           "status": a.record.status_name, "file": file_name, "problems": "; ".join(a.problems)}
    if a.move is not None:
        row.update({"trajectory_first_index": str(int(result.trajectory_first_index)),
                    "window_first_index": str(int(result.window_first_index)),
                    "window_last_index": str(int(result.window_last_index)), "samples": str(len(a.window))})
        for axis, name in ((0, "x"), (1, "y")):
            row[f"mte_{name} [m]"] = _number(a.tracking[axis].mte)
            row[f"rmste_{name} [m]"] = _number(a.tracking[axis].rmste)
    if a.contour is not None:
        row["contour_max [m]"], row["contour_rms [m]"] = _number(a.contour.max), _number(a.contour.rms)
    stepped = [axis for axis in (0, 1) if a.step[axis] is not None]
    if stepped:
        axis = stepped[0]
        s = a.step[axis]
        limit = a.rise_limit[axis]
        row.update({"step_axis": "XY"[axis], "step_height [m]": _number(s.height),
                    "time_constant [s]": _number(s.time_constant), "rise_time [s]": _number(s.rise_time),
                    "overshoot [1]": _number(s.overshoot), "settling_time [s]": _number(s.settling_time),
                    "steady_state_error [m]": _number(s.steady_state_error),
                    "slew_limited": "" if limit is None else ("yes" if limit.limited else "no")})
    if math.isfinite(a.coupling):
        row["cross_coupling [1]"] = _number(a.coupling)
    return [row.get(column, "") for column in SUMMARY_COLUMNS]


def write_csv(analyses: List[GoalAnalysis], directory: str) -> List[str]:
    """One CSV per goal that has samples, then summary.csv (every goal, also failed ones). Returns the paths."""
    os.makedirs(directory, exist_ok=True)
    written = []
    rows = []
    for number, a in enumerate(analyses):
        name = ""
        if a.move is not None:
            name = goal_file_name(number, a)
            write_goal_samples(os.path.join(directory, name), a)
            written.append(os.path.join(directory, name))
        rows.append(_summary_row(number, a, name))
    path = os.path.join(directory, SUMMARY_NAME)
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(SUMMARY_COLUMNS)
        writer.writerows(rows)
    written.append(path)
    return written


def read_goal_samples(path: str) -> dict:
    """A per-goal CSV back as column name -> numpy array (for tests and users' scripts)."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        values = np.array([[float(v) for v in row] for row in reader])
    return {name: values[:, k] if values.size else np.zeros(0) for k, name in enumerate(header)}
