"""PATH goals (errors over the metrics window) and RASTER goals (errors per line over the central part of each
trace, from the result's line_first_index / retrace_first_index)."""
from typing import List

import numpy as np

from xystage_bringup import metrics
from xystage_bringup.report.goals import LINE_FRACTION, GoalAnalysis
from xystage_bringup.report.tables import _nm, _table, agrees


def analyse_raster(analysis: GoalAnalysis, samples) -> None:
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
        bad = [j for j, (mine, server) in enumerate(zip(ours, theirs)) if not agrees(mine, server)]
        if bad:
            j = bad[0]
            analysis.problems.append(f"line {name} differs on {len(bad)} lines, first line {j}: recomputed "
                                     f"{ours[j]*1e9:.2f} nm, server {theirs[j]*1e9:.2f} nm")


def worst_line(a: GoalAnalysis) -> int:
    """Index of the raster line with the largest trace RMS error (-1 without lines)."""
    return int(np.argmax([line.rms for line in a.lines])) if a.lines else -1


def path_and_raster_sections(analyses: List[GoalAnalysis], period: float) -> List[str]:
    """PATH goals (errors over the metrics window) and RASTER goals (per line, central part of a trace)."""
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
