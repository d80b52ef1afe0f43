"""Segment a recorded run per trajectory goal and recompute its metrics from the samples, checking each against
the server's result."""
from typing import Dict, List, Optional

from xystage_bringup import metrics
from xystage_bringup.bagfile import GoalRecord, Recording
from xystage_bringup.limits import CommandLimits, load_limits
from xystage_bringup.report.goals import (AXIS_X, AXIS_Y, CIRCLE, IDENTIFY, RASTER, REPEATABILITY_READING, STAIRCASE,
                                          STEP, GoalAnalysis, describe, goal_label, kind_of)
from xystage_bringup.report.learning import check_last_pass, learned
from xystage_bringup.report.rasters import analyse_raster
from xystage_bringup.report.steps import analyse_step
from xystage_bringup.report.tables import agrees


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
    notes = getattr(result, "axis_note", None) or ["", ""]
    for axis in (0, 1):
        if notes[axis]:
            # A held axis on an amplifier rail is not regulated: its error is no cross-coupling figure (the server
            # sends NaN and says so); the report gives none either.
            analysis.not_regulated[axis] = notes[axis]
            continue
        ours = metrics.tracking_errors(window.reference[axis], window.position[axis])
        analysis.tracking[axis] = ours
        # Held axes too (their error is the cross-coupling); an older server reported 0 for them.
        older_server = axis not in analysis.moving and not result.max_tracking_error[axis] and \
            not result.rms_tracking_error[axis]
        if not older_server:
            for name, mine, theirs in (("MTE", ours.mte, result.max_tracking_error[axis]),
                                       ("RMSTE", ours.rmste, result.rms_tracking_error[axis])):
                if not agrees(mine, theirs):
                    analysis.problems.append(f"{'XY'[axis]} {name}: recomputed {mine*1e9:.2f} nm, "
                                             f"server {theirs*1e9:.2f} nm")
    if learned(analysis):
        check_last_pass(analysis)
    if goal.type == CIRCLE:
        analysis.contour = metrics.contour_errors(window.position[0], window.position[1], goal.offset,
                                                  goal.amplitude)
        if not agrees(analysis.contour.max, result.max_contour_error):
            analysis.problems.append(f"contour max: recomputed {analysis.contour.max*1e9:.2f} nm, "
                                     f"server {result.max_contour_error*1e9:.2f} nm")
    if goal.type == STEP:
        analyse_step(analysis, recording.samples.period, limits or CommandLimits())
    if goal.type == RASTER:
        analyse_raster(analysis, samples)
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



def analyse(recording: Recording, kinds: Optional[Dict[str, str]] = None,
            limits: Optional[CommandLimits] = None) -> List[GoalAnalysis]:
    """`kinds`: table label -> report (experiments.report_kinds()); None or {} classifies every goal by content.
    `limits`: the command's rails and slew rate (default: the package's config/stage.yaml and driver.yaml)."""
    limits = limits or load_limits()
    return [analyse_goal(recording, record, kinds, limits) for record in recording.goals]
