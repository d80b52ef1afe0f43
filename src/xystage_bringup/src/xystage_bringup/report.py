"""Segment a recorded run per trajectory goal, recompute its metrics from the samples, and print the
paper-style tables (Table VI, Fig. 27, Figs. 20-21, Fig. 23 / Table V) beside the paper's numbers, and the
PATH and RASTER goals of issue 13 (a PATH's MTE / RMSTE over its window; a RASTER's errors per line over the
central 80 % of each trace, from the result's line_first_index / retrace_first_index), and the learned goals of
issue 14 (an "ILC" row beside FB and FF+FB in the sine, triangle and circle tables; the error per pass from the
result's pass_*_error arrays, the last pass recomputed from the bag: the result's window is the last pass's).

Which table a goal belongs to comes from its label (TrajectoryGoal.label, set by experiment_suite from
config/experiments.yaml). Goals without a label (bags recorded before goals carried one, or another client's
goals) and labels the table does not know are classified from the goal's content instead (classify()), and
the report says so.

Over 400 lines: the analysis and the printing of each paper table (and of the PATH / RASTER sections) sit
together so that a table prints what was computed for it; the CSV export is in export.py, the figures in plots.py."""
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from xystage_bringup import metrics, paper
from xystage_bringup.bagfile import GoalRecord, Recording
from xystage_bringup.limits import CommandLimits, RiseLimit, limit_of_rise, load_limits

# xystage_msgs/Trajectory constants (kept here so that the math runs without generated messages)
STEP, STAIRCASE, SINE, TRIANGLE, CIRCLE, IDENTIFY, PATH, RASTER = range(8)
TYPE_NAMES = {STEP: "step", STAIRCASE: "staircase", SINE: "sine", TRIANGLE: "triangle", CIRCLE: "circle",
              IDENTIFY: "identify", PATH: "path", RASTER: "raster"}
SLOW_MODE_NAMES = {0: "staircase", 1: "ramp"}
LINE_FRACTION = 0.8            # RASTER: per-line metrics over this central part of each trace (as the server's)
EXCITATION_NAMES = {0: "square", 1: "swept sine", 2: "multisine", 3: "PRBS"}
AXIS_X, AXIS_Y = 1, 2
MODE_NAMES = {0: "OFF", 1: "FB", 2: "FF+FB", 3: "FF"}
# A recomputed metric differing from the server's by more than this (relative, and 0.5 nm absolute) is flagged.
AGREEMENT_RELATIVE = 0.02
AGREEMENT_ABSOLUTE = 0.5e-9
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


def _agrees(ours: float, theirs: float) -> bool:
    return abs(ours - theirs) <= max(AGREEMENT_ABSOLUTE, AGREEMENT_RELATIVE * abs(theirs))


def analyse_goal(recording: Recording, record: GoalRecord, kinds: Optional[Dict[str, str]] = None,
                 limits: Optional[CommandLimits] = None) -> GoalAnalysis:
    goal, result = record.goal, record.result
    kind, guessed = kind_of(goal, kinds)
    analysis = GoalAnalysis(record, kind=kind, description=describe(goal), label=goal_label(goal), guessed=guessed)
    if goal is not None:
        analysis.moving = [axis for axis, bit in ((0, AXIS_X), (1, AXIS_Y)) if goal.axes & bit]
        if goal.type == IDENTIFY and goal.mode == 3:
            analysis.moving = [0, 1]   # open loop: the other axis plays its bias voltage, it is not held in closed loop
    if result is None:
        analysis.problems.append("no result recorded")
        return analysis
    if not record.succeeded:
        analysis.problems.append(f"{record.status_name}: {result.error_string or 'no reason given'}")
        return analysis
    if goal is None:
        analysis.problems.append("the goal is not in the recording (sent before the recorder connected)")
        return analysis
    samples = recording.samples
    try:
        analysis.window = samples.window(int(result.window_first_index), int(result.window_last_index))
        analysis.move = samples.window(int(result.trajectory_first_index), int(result.window_last_index))
    except ValueError as error:
        analysis.problems.append(str(error))
        return analysis
    window = analysis.window
    if len(window) != result.sample_count:
        analysis.problems.append(f"window holds {len(window)} samples, result says {result.sample_count}")
    for axis in (0, 1):
        ours = metrics.tracking_errors(window.reference[axis], window.position[axis])
        analysis.tracking[axis] = ours
        # Held axes too (their error is the cross-coupling); a server from before issue 11 item 8 reported 0 for them.
        older_server = axis not in analysis.moving and not result.max_tracking_error[axis] and \
            not result.rms_tracking_error[axis]
        if not older_server:
            for name, mine, theirs in (("MTE", ours.mte, result.max_tracking_error[axis]),
                                       ("RMSTE", ours.rmste, result.rms_tracking_error[axis])):
                if not _agrees(mine, theirs):
                    analysis.problems.append(f"{'XY'[axis]} {name}: recomputed {mine*1e9:.2f} nm, "
                                             f"server {theirs*1e9:.2f} nm")
    if learned(analysis):
        _check_last_pass(analysis)
    if goal.type == CIRCLE:
        analysis.contour = metrics.contour_errors(window.position[0], window.position[1], goal.offset,
                                                  goal.amplitude)
        if not _agrees(analysis.contour.max, result.max_contour_error):
            analysis.problems.append(f"contour max: recomputed {analysis.contour.max*1e9:.2f} nm, "
                                     f"server {result.max_contour_error*1e9:.2f} nm")
    if goal.type == STEP:
        _analyse_step(analysis, recording.samples.period, limits or CommandLimits())
    if goal.type == RASTER:
        _analyse_raster(analysis, samples)
    if goal.type == STAIRCASE and analysis.moving:
        axis = analysis.moving[0]
        # repeatability: one reading per visit, the mean of the level's last REPEATABILITY_READING s (sensor
        # noise included, as in a single interferometer reading); resolution: the settled half of each level
        tail = int(round(REPEATABILITY_READING / recording.samples.period)) if analysis.kind == "repeatability" else 0
        analysis.levels = metrics.staircase_levels(window.reference[axis], window.position[axis],
                                                   window.position[1 - axis], tail_samples=tail)
    if analysis.kind == "hysteresis" and analysis.moving:
        axis = analysis.moving[0]
        analysis.loop_width = metrics.loop_width(window.reference[axis], window.position[axis])
    if analysis.kind == "cross_coupling":
        reading = int(round(REPEATABILITY_READING / recording.samples.period))
        analysis.coupling = metrics.cross_coupling(window.position[0], window.position[1], reading)
    return analysis


def learned(a: GoalAnalysis) -> bool:
    """The goal learned over passes (issue 14): its result carries the error per pass."""
    result = a.record.result
    return result is not None and bool(getattr(result, "learning_passes_run", 0))


def controller_of(a: GoalAnalysis) -> str:
    """FB, FF+FB, FF, or ILC for a learned goal (FF+FB plus the learned correction)."""
    return "ILC" if learned(a) else MODE_NAMES.get(a.record.goal.mode, "?")


def pass_errors(result) -> List[Tuple[float, float, float, float]]:
    """(RMSTE x, MTE x, RMSTE y, MTE y) per pass played, from the result's arrays (m)."""
    return list(zip(result.pass_rms_error_x, result.pass_max_error_x, result.pass_rms_error_y,
                    result.pass_max_error_y))


def _check_last_pass(analysis: GoalAnalysis) -> None:
    """The window is the last pass's: its recomputed errors must be the last entry of the per-pass arrays."""
    passes = pass_errors(analysis.record.result)
    if len(passes) != analysis.record.result.learning_passes_run:
        analysis.problems.append(f"learning: {len(passes)} pass entries for {analysis.record.result.learning_passes_run}"
                                 " passes run")
    if not passes:
        return
    last = passes[-1]
    for axis in (0, 1):
        for name, mine, theirs in (("RMSTE", analysis.tracking[axis].rmste, last[2 * axis]),
                                   ("MTE", analysis.tracking[axis].mte, last[2 * axis + 1])):
            if not _agrees(mine, theirs):
                analysis.problems.append(f"{'XY'[axis]} last pass {name}: recomputed {mine*1e9:.2f} nm, "
                                         f"pass_*_error {theirs*1e9:.2f} nm")


def _analyse_step(analysis: GoalAnalysis, period: float, limits: CommandLimits) -> None:
    """Step figures per moving axis, from the step edge: the first sample of the move whose reference
    is the target (a jump when the approach is instantaneous), with the position just before it; and
    whether the command sat at a rail or the slew limit during the rise (edge to 90 %)."""
    goal, move = analysis.record.goal, analysis.move
    for axis in analysis.moving:
        reference = move.reference[axis]
        at_target = np.nonzero(np.abs(reference - goal.target[axis]) <= 1e-12)[0]
        if at_target.size == 0:
            analysis.problems.append(f"{'XY'[axis]}: the reference never reaches the target")
            continue
        edge = int(at_target[0])
        initial = float(move.position[axis][max(edge - 1, 0)])
        t = move.t[edge:] - move.t[edge]
        try:
            analysis.step[axis] = metrics.step_figures(t, move.position[axis][edge:], reference[edge:], initial)
        except ValueError as error:
            analysis.problems.append(f"{'XY'[axis]}: {error}")
            continue
        progress = (move.position[axis][edge:] - initial) / analysis.step[axis].height
        reached = np.nonzero(progress >= 0.9)[0]
        rise_end = edge + (int(reached[0]) + 1 if reached.size else progress.size)
        analysis.rise_limit[axis] = limit_of_rise(move.command[axis][max(edge - 1, 0):rise_end], period, axis, limits)
        if analysis.step_response is None:   # for the plot: from a few ms before the edge
            before = min(edge, 100)
            analysis.step_response = (axis, move.t[edge - before:] - move.t[edge],
                                      move.position[axis][edge - before:], reference[edge - before:],
                                      move.command[axis][edge - before:])


def _analyse_raster(analysis: GoalAnalysis, samples) -> None:
    """Per line j: the central LINE_FRACTION of trace j (line_first_index[j] .. retrace_first_index[j]) from the
    bag's samples, checked against the server's line_rms_error / line_max_error / line_straightness."""
    goal, result = analysis.record.goal, analysis.record.result
    starts, retraces = [int(i) for i in result.line_first_index], [int(i) for i in result.retrace_first_index]
    if not starts or len(starts) != len(retraces):
        analysis.problems.append(f"raster result has {len(starts)} line starts and {len(retraces)} retrace starts")
        return
    fast = int(goal.raster_fast_axis)
    for j, (first, retrace) in enumerate(zip(starts, retraces)):
        try:
            window = samples.window(*metrics.central_part(first, retrace, LINE_FRACTION))
        except ValueError as error:
            analysis.problems.append(f"line {j}: {error}")
            analysis.lines = []
            return
        analysis.lines.append(metrics.line_errors(window.reference[fast], window.position[fast],
                                                  window.reference[1 - fast], window.position[1 - fast]))
    for name, attribute, field_name in (("RMS", "rms", "line_rms_error"), ("max", "max", "line_max_error"),
                                        ("straightness", "straightness", "line_straightness")):
        theirs = list(getattr(result, field_name))
        ours = [getattr(line, attribute) for line in analysis.lines]
        if len(theirs) != len(ours):
            analysis.problems.append(f"{field_name}: {len(theirs)} entries for {len(ours)} lines")
            continue
        bad = [j for j, (mine, server) in enumerate(zip(ours, theirs)) if not _agrees(mine, server)]
        if bad:
            j = bad[0]
            analysis.problems.append(f"line {name} differs on {len(bad)} lines, first line {j}: recomputed "
                                     f"{ours[j]*1e9:.2f} nm, server {theirs[j]*1e9:.2f} nm")


def worst_line(a: GoalAnalysis) -> int:
    """Index of the raster line with the largest trace RMS error (-1 without lines)."""
    return int(np.argmax([line.rms for line in a.lines])) if a.lines else -1


def analyse(recording: Recording, kinds: Optional[Dict[str, str]] = None,
            limits: Optional[CommandLimits] = None) -> List[GoalAnalysis]:
    """`kinds`: table label -> report (experiments.report_kinds()); None or {} classifies every goal by content.
    `limits`: the command's rails and slew rate (default: the package's config/stage.yaml and driver.yaml)."""
    limits = limits or load_limits()
    return [analyse_goal(recording, record, kinds, limits) for record in recording.goals]


# ---------------------------------------------------------------------------------------- printing

def _nm(value: float, digits: int = 1) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value*1e9:.{digits}f}"


def _um(value: float, digits: int = 4) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value*1e6:.{digits}f}"


def _is_number(cell) -> bool:
    try:
        float(str(cell).replace("+-", "").replace("%", ""))
        return True
    except ValueError:
        return str(cell) == "-"


def _table(header: List[str], rows: List[List[str]]) -> str:
    columns = list(zip(header, *rows))
    widths = [max(len(str(cell)) for cell in column) for column in columns]
    numeric = [all(_is_number(cell) for cell in column[1:]) for column in columns]
    line = lambda cells: "  ".join(str(c).rjust(w) if right else str(c).ljust(w)
                                   for c, w, right in zip(cells, widths, numeric)).rstrip()
    return "\n".join([line(header), line(["-" * w for w in widths]), *map(line, rows)])


def sine_rows(analyses: List[GoalAnalysis]):
    """Table VI rows: (frequency, controller) -> analysis of the last successful goal of that kind."""
    rows = {}
    for a in analyses:
        goal = a.record.goal
        if a.kind == "sine" and a.window is not None and abs(goal.amplitude - paper.SINE_AMPLITUDE) < 1e-9:
            rows[(float(goal.frequency), controller_of(a))] = a
    return rows


def format_report(recording: Recording, analyses: List[GoalAnalysis]) -> str:
    out = []
    samples = recording.samples
    out.append(f"Recording {recording.path}: {len(samples)} samples (indices {samples.first_index}.."
               f"{samples.last_index}, Ts = {samples.period*1e6:.1f} us, {len(samples)*samples.period:.2f} s), "
               f"{len(samples.gaps)} gaps, {samples.duplicates} duplicate blocks, {len(analyses)} goals")
    for gap in samples.gaps:
        out.append(f"  GAP: {gap.count} samples missing from index {gap.first_missing} "
                   f"(driver reported {gap.reported_lost} lost)")
    if samples.skips:
        out.append(f"  {samples.skipped} indices skipped on purpose in {len(samples.skips)} places (real-time loop "
                   f"kept on the wall-clock grid after late cycles; flagged SAMPLES_SKIPPED; not gaps)")

    unlabelled = [a for a in analyses if a.guessed and a.record.goal is not None]
    if unlabelled:
        without = sum(1 for a in unlabelled if not a.label)
        out.append(f"NOTE: {len(unlabelled)} of {len(analyses)} goals ({without} without a label, "
                   f"{len(unlabelled) - without} with a label config/experiments.yaml does not have) are assigned to "
                   "the paper's tables by their content (thresholds), not by a label: marked '?' below")

    out.append("\nEvery goal (errors recomputed from the recorded samples over the result's window; nm). An axis the goal\n"
               "does not move is held in closed loop: its MTE / RMSTE is the cross-coupling it saw ('held' column)")
    rows = []
    for n, a in enumerate(analyses):
        tx, ty = a.tracking
        held = [f"{'XY'[axis]} {_nm(a.tracking[axis].mte)} / {_nm(a.tracking[axis].rmste, 2)}"
                for axis in (0, 1) if a.record.goal is not None and axis not in a.moving and a.tracking[axis]]
        rows.append([str(n), (a.label or "-") + (" ?" if a.guessed else ""), a.description, a.record.status_name,
                     _nm(tx.mte) if tx else "-", _nm(tx.rmste, 2) if tx else "-",
                     _nm(ty.mte) if ty else "-", _nm(ty.rmste, 2) if ty else "-", ", ".join(held) or "-",
                     "ok" if not a.problems else "; ".join(a.problems)])
    out.append(_table(["#", "label", "goal", "status", "MTE x", "RMSTE x", "MTE y", "RMSTE y",
                       "held: cross-coupling MTE / RMSTE", "check"], rows))

    table6 = sine_rows(analyses)
    if table6:
        out.append("\nTable VI: 5 um p-p sine tracking (moving axis; um). paper | this stack (ILC: FF+FB with the learned\n"
                   "correction, its last pass; the paper has no ILC row)")
        rows = []
        for (freq, ctrl), a in sorted(table6.items()):
            axis = a.moving[0] if a.moving else 0
            ours = a.tracking[axis]
            ref = paper.TABLE_VI.get((freq, ctrl))
            rows.append([f"{freq:g}", ctrl, "XY"[axis],
                         _um(ref[0], 3) if ref else "-", _um(ours.mte),
                         _um(ref[1], 6) if ref else "-", _um(ours.rmste, 5)])
        out.append(_table(["Hz", "controller", "axis", "paper MTE", "MTE", "paper RMSTE", "RMSTE"], rows))
        for freq in sorted({f for f, _ in table6}):
            fb, ff = table6.get((freq, "FB")), table6.get((freq, "FF+FB"))
            if fb and ff:
                axis = fb.moving[0] if fb.moving else 0
                cut_mte = 1.0 - ff.tracking[axis].mte / fb.tracking[axis].mte
                cut_rms = 1.0 - ff.tracking[axis].rmste / fb.tracking[axis].rmste
                paper_note = ""
                if (freq, "FB") in paper.TABLE_VI:
                    p_fb, p_ff = paper.TABLE_VI[(freq, "FB")], paper.TABLE_VI[(freq, "FF+FB")]
                    paper_note = (f" (paper: {100*(1-p_ff[0]/p_fb[0]):.0f} % and "
                                  f"{100*(1-p_ff[1]/p_fb[1]):.0f} %)")
                out.append(f"  {freq:g} Hz: FF+FB cuts MTE by {100*cut_mte:.0f} % and RMSTE by "
                           f"{100*cut_rms:.0f} % against FB{paper_note}")
            ilc = table6.get((freq, "ILC"))
            if ff and ilc:
                axis = ff.moving[0] if ff.moving else 0
                out.append(f"  {freq:g} Hz: ILC cuts MTE by {100*(1-ilc.tracking[axis].mte/ff.tracking[axis].mte):.0f} % "
                           f"and RMSTE by {100*(1-ilc.tracking[axis].rmste/ff.tracking[axis].rmste):.0f} % against FF+FB")

    circles = [a for a in analyses if a.kind == "circle" and a.window is not None]
    if circles:
        out.append("\nFig. 27: circles (10 um radius, smaller where the 0-10 V range forced it), errors vs speed (nm).\n"
                   "  The paper gives these only as a figure: errors 'do not increase significantly as the speed increases'.")
        rows = []
        for a in sorted(circles, key=lambda a: _circle_speed(a.record.goal)):
            rows.append([f"{_circle_speed(a.record.goal)*1e6:.1f}", f"{a.record.goal.amplitude*1e6:.1f}",
                         f"{_circle_frequency(a.record.goal):.2f}", controller_of(a),
                         _nm(a.tracking[0].mte), _nm(a.tracking[0].rmste), _nm(a.tracking[1].mte),
                         _nm(a.tracking[1].rmste), _nm(a.contour.max), _nm(a.contour.rms)])
        out.append(_table(["um/s", "radius um", "Hz", "ctrl", "MTE x", "RMSTE x", "MTE y", "RMSTE y",
                           "contour max", "contour rms"], rows))
    for a in analyses:
        if a.kind == "circle" and a.window is None and a.record.result is not None:
            out.append(f"  not run: {a.label or a.description}: {a.record.result.error_string}")

    out.extend(_triangle_and_learning_sections(analyses))

    steps = [a for a in analyses if a.kind == "step" and any(a.step)]
    if steps:
        out.append("\nFig. 21: step responses (paper, 5 um on X: time constant < 15 ms, low overshoot)")
        rows = []
        for a in steps:
            for axis in a.moving:
                s = a.step[axis]
                if s is None:
                    continue
                server = a.record.result
                limited = a.rise_limit[axis] is not None and a.rise_limit[axis].limited
                rows.append([a.description, "XY"[axis], _um(s.height, 3),
                             "slew-limited" if limited else f"{s.time_constant*1e3:.2f}",
                             "-" if limited else f"{server.time_constant[axis]*1e3:.2f}", f"{s.rise_time*1e3:.2f}",
                             f"{100*s.overshoot:.2f}", f"{s.settling_time*1e3:.2f}",
                             _nm(s.steady_state_error, 2)])
        out.append(_table(["goal", "axis", "height um", "tau ms", "server tau ms", "rise ms", "overshoot %",
                           "settle 2% ms", "ss error nm"], rows))
        for a in steps:
            for axis in a.moving:
                if a.rise_limit[axis] is not None and a.rise_limit[axis].limited:
                    out.append(f"  {a.label or a.description} {'XY'[axis]}: {a.rise_limit[axis].describe()}: "
                               "the rise is the amplifier's ramp, no time constant (ours or the server's) is read off it")

    resolution = [a for a in analyses if a.kind == "resolution" and a.levels]
    for a in resolution:
        increments = np.diff([level.mean for level in a.levels])
        noise = np.mean([level.std for level in a.levels])
        nominal = a.record.goal.step_height
        out.append(f"\nFig. 20: {a.description}")
        out.append(f"  measured increments (nm): {' '.join(f'{v*1e9:+.2f}' for v in increments)}")
        out.append(f"  mean increment {np.mean(increments)*1e9:+.2f} nm (commanded {nominal*1e9:+.2f} nm, "
                   f"paper resolution {paper.RESOLUTION*1e9:.0f} nm), worst increment error "
                   f"{np.max(np.abs(increments - nominal))*1e9:.2f} nm, noise within a level {noise*1e9:.2f} nm rms"
                   f" -> {'resolved' if staircase_resolved(a) else 'NOT resolved'}")

    out.extend(_path_and_raster_sections(analyses, samples.period))

    rep = repeatability_of(analyses)
    if rep is not None and rep.points:
        passes = [a for a in analyses if a.kind == "repeatability" and a.levels]
        out.append(f"\nFig. 23 / Table V: repeatability along X, {len(rep.points)} positions, "
                   f"{len(passes)} passes (both directions)")
        rows = [[_um(p.target, 1), _nm(p.deviation), f"+-{_nm(p.repeatability)}", _nm(p.std), str(p.passes)]
                for p in rep.points]
        out.append(_table(["target um", "mean dev nm", "repeatability nm", "std nm", "passes"], rows))
        out.append(_table(["Table V", "paper", "this stack"], [
            ["repeatability", f"+-{_nm(paper.REPEATABILITY, 0)} nm", f"+-{_nm(rep.repeatability)} nm"],
            ["max deviation", f"{_nm(paper.DEVIATION, 0)} nm", f"{_nm(rep.max_deviation)} nm"],
            ["X->Y cross coupling (staircase)", f"{100*paper.CROSS_COUPLING:.1f} %",
             f"{100*rep.cross_coupling:.3f} %"]]))
        out.append(f"  (one reading per visit: the mean of the last {REPEATABILITY_READING*1e3:g} ms of the level, from the "
                   "recorded capacitive-sensor position the loop regulates, noise included;\n   the paper read an "
                   "independent laser interferometer, which also sees what the sensor does not)")
    for a in analyses:
        if a.kind == "cross_coupling" and math.isfinite(a.coupling):
            reading = int(round(REPEATABILITY_READING / recording.samples.period))
            y = metrics.moving_average(a.window.position[1], reading)
            x = metrics.moving_average(a.window.position[0], reading)
            out.append(f"\nTable V cross coupling: {a.description}: Y range {_nm(np.ptp(y))} nm over X range "
                       f"{_um(np.ptp(x), 2)} um ({REPEATABILITY_READING*1e3:g} ms readings) = {100*a.coupling:.3f} % "
                       f"(paper: about {100*paper.CROSS_COUPLING:.1f} %)")
    return "\n".join(out)


def _triangle_and_learning_sections(analyses: List[GoalAnalysis]) -> List[str]:
    """Eq. 42 triangles (FB, FF+FB, ILC) and, per learned goal, the error per pass (issue 14)."""
    out = []
    loops = [a for a in analyses if a.kind == "hysteresis" and math.isfinite(a.loop_width)]
    if loops:
        out.append("\nOpen-loop hysteresis (issue 14): loop width of position against reference (widest gap between the\n"
                   "rising and falling branches over the position range), measured with the controller as it ran: with\n"
                   "feedforward/hysteresis_file '' this is the uncompensated loop, with a hysteresis file the compensated one")
        rows = []
        for a in loops:
            goal, axis = a.record.goal, a.moving[0]
            rows.append([a.label or "-", f"{goal.frequency:g}", _um(2 * goal.amplitude, 1), MODE_NAMES.get(goal.mode, "?"),
                         "XY"[axis], _um(float(np.ptp(a.window.position[axis])), 2), f"{100*a.loop_width:.2f}"])
        out.append(_table(["label", "Hz", "p-p um", "mode", "axis", "position range um", "loop width %"], rows))
    triangles = [a for a in analyses if a.kind == "triangle" and a.window is not None]
    if triangles:
        out.append("\nEq. 42: triangle tracking (moving axis; nm, and RMSTE in % of the p-p range; ILC: last pass)")
        rows = []
        for a in triangles:
            goal, axis = a.record.goal, (a.moving[0] if a.moving else 0)
            span = 2 * goal.amplitude
            rows.append([a.label or "-", f"{goal.frequency:g}", _um(span, 2), controller_of(a), "XY"[axis],
                         _nm(a.tracking[axis].mte), _nm(a.tracking[axis].rmste, 2),
                         f"{100*a.tracking[axis].rmste/span:.3f}" if span > 0 else "-"])
        out.append(_table(["label", "Hz", "p-p um", "controller", "axis", "MTE", "RMSTE", "RMSTE %"], rows))
    for n, a in enumerate(analyses):
        if not learned(a) or a.window is None:
            continue
        result = a.record.result
        out.append(f"\nILC {a.label or a.description}: error per pass (nm; from the result's pass_*_error arrays; "
                   f"'bag' = the last pass recomputed from the recorded samples)\n  {result.learning_status}; best pass "
                   f"{result.learning_best_pass} of {result.learning_passes_run}"
                   + (f"; correction {result.learning_file}" if result.learning_file else ""))
        rows = []
        for k, (rms_x, mte_x, rms_y, mte_y) in enumerate(pass_errors(result)):
            marks = [m for m, on in (("best", k + 1 == result.learning_best_pass),
                                     ("rolled back", k < len(result.pass_rolled_back) and result.pass_rolled_back[k]))
                     if on]
            gain = result.pass_learning_gain[k] if k < len(result.pass_learning_gain) else math.nan
            rows.append([str(k + 1), _nm(mte_x), _nm(rms_x, 2), _nm(mte_y), _nm(rms_y, 2),
                         f"{gain:.2f}" if math.isfinite(gain) else "-", ", ".join(marks) or "-"])
        tx, ty = a.tracking
        rows.append(["bag", _nm(tx.mte), _nm(tx.rmste, 2), _nm(ty.mte), _nm(ty.rmste, 2), "-", "last pass"])
        out.append(_table(["pass", "MTE x", "RMSTE x", "MTE y", "RMSTE y", "alpha", "note"], rows))
    return out


def _path_and_raster_sections(analyses: List[GoalAnalysis], period: float) -> List[str]:
    """Issue 13: PATH goals (errors over the metrics window) and RASTER goals (per line, central part of a trace)."""
    out = []
    paths = [(n, a) for n, a in enumerate(analyses) if a.kind == "path" and a.window is not None]
    if paths:
        out.append("\nPATH goals: errors recomputed over the metrics window (the path after its settling time; the\n"
                   "preview/post-view rests excluded), nm")
        rows = []
        for n, a in paths:
            start = a.move.index[0]
            rows.append([str(n), a.label or "-", a.description,
                         f"{(a.window.index[0] - start) * period:.3f}-{(a.window.index[-1] - start) * period:.3f}",
                         str(len(a.window)), _nm(a.tracking[0].mte, 2), _nm(a.tracking[0].rmste, 2),
                         _nm(a.tracking[1].mte, 2), _nm(a.tracking[1].rmste, 2)])
        out.append(_table(["#", "label", "goal", "window s from the move's start", "samples", "MTE x", "RMSTE x", "MTE y", "RMSTE y"], rows))
    rasters = [(n, a) for n, a in enumerate(analyses) if a.kind == "raster" and a.lines]
    if rasters:
        out.append(f"\nRASTER goals: per line over the central {100*LINE_FRACTION:.0f} % of each trace (from the result's "
                   "line_first_index / retrace_first_index):\nthe fast axis's RMS and max error, the slow axis's "
                   "straightness (max - min of its error); nm, and % of the line length")
        rows = []
        for n, a in rasters:
            goal = a.record.goal
            length = goal.raster_size[goal.raster_fast_axis]
            j = worst_line(a)
            rms = [line.rms for line in a.lines]
            rows.append([str(n), a.label or "-", a.description, str(len(a.lines)), _nm(float(np.mean(rms)), 2),
                         _nm(rms[j], 2), f"{100*rms[j]/length:.4f}" if length > 0 else "-", str(j),
                         _nm(max(line.max for line in a.lines), 2),
                         _nm(max(line.straightness for line in a.lines), 2)])
        out.append(_table(["#", "label", "goal", "lines", "RMS mean", "RMS worst", "worst %", "worst line",
                           "max", "straightness worst"], rows))
    return out


def _circle_frequency(goal) -> float:
    return goal.speed / (2 * math.pi * goal.amplitude) if goal.speed > 0 else goal.frequency


def _circle_speed(goal) -> float:
    return goal.speed if goal.speed > 0 else 2 * math.pi * goal.amplitude * goal.frequency


def staircase_resolved(a: GoalAnalysis) -> bool:
    """Every measured increment within half a step of the commanded one."""
    increments = np.diff([level.mean for level in a.levels])
    return increments.size > 0 and bool(np.all(np.abs(increments - a.record.goal.step_height)
                                               < 0.5 * abs(a.record.goal.step_height)))


def repeatability_of(analyses: List[GoalAnalysis]) -> Optional[metrics.Repeatability]:
    passes = [a.levels for a in analyses if a.kind == "repeatability" and a.levels]
    return metrics.repeatability(passes) if passes else None


def summary(recording: Recording, analyses: List[GoalAnalysis]) -> dict:
    """Machine-readable numbers (SI) for tests and results/summary.json."""
    out = {"samples": len(recording.samples), "gaps": len(recording.samples.gaps),
           "skipped": recording.samples.skipped, "duplicates": recording.samples.duplicates, "goals": []}
    for a in analyses:
        entry = {"kind": a.kind, "label": a.label, "description": a.description, "guessed": a.guessed,
                 "status": a.record.status_name, "problems": a.problems,
                 "invalid_goal": a.record.result is not None and a.record.result.error_code == 1}
        if a.window is not None:
            entry["mte"] = [t.mte for t in a.tracking]
            entry["rmste"] = [t.rmste for t in a.tracking]
        if a.contour is not None:
            entry["contour_max"], entry["contour_rms"] = a.contour.max, a.contour.rms
        if learned(a):
            result = a.record.result
            entry["learning"] = {"passes_run": result.learning_passes_run, "best_pass": result.learning_best_pass,
                                 "status": result.learning_status,
                                 "pass_rmste": [list(p) for p in zip(result.pass_rms_error_x, result.pass_rms_error_y)],
                                 "pass_mte": [list(p) for p in zip(result.pass_max_error_x, result.pass_max_error_y)]}
        for axis, s in enumerate(a.step):
            if s is not None:
                limit = a.rise_limit[axis]
                entry.setdefault("step", {})["XY"[axis]] = dict(vars(s), slew_limited=bool(limit and limit.limited))
        if a.lines:
            entry["lines"] = {"rms": [line.rms for line in a.lines], "max": [line.max for line in a.lines],
                              "straightness": [line.straightness for line in a.lines], "worst_line": worst_line(a)}
        if a.levels:
            entry["level_means"] = [level.mean for level in a.levels]
        if math.isfinite(a.coupling):
            entry["cross_coupling"] = a.coupling
        if math.isfinite(a.loop_width):
            entry["loop_width"] = a.loop_width
        out["goals"].append(entry)
    rep = repeatability_of(analyses)
    if rep is not None:
        out["repeatability"] = {"repeatability": rep.repeatability, "max_deviation": rep.max_deviation,
                                "cross_coupling": rep.cross_coupling, "positions": len(rep.points)}
    return out
