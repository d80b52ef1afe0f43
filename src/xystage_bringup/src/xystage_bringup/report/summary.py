"""The report's numbers as a dict (SI), for tests and results/summary.json."""
import math
from typing import List

from xystage_bringup.bagfile import Recording
from xystage_bringup.report.goals import GoalAnalysis
from xystage_bringup.report.learning import learned
from xystage_bringup.report.rasters import worst_line
from xystage_bringup.report.repeatability import repeatability_of


def summary(recording: Recording, analyses: List[GoalAnalysis]) -> dict:
    """Machine-readable numbers (SI) for tests and results/summary.json."""
    out = {"samples": len(recording.samples), "gaps": len(recording.samples.gaps),
           "skipped": recording.samples.skipped, "duplicates": recording.samples.duplicates, "goals": []}
    for a in analyses:
        entry = {"kind": a.kind, "label": a.label, "description": a.description, "guessed": a.guessed,
                 "status": a.record.status_name, "problems": a.problems,
                 "invalid_goal": a.record.result is not None and a.record.result.error_code == 1}
        if a.window is not None:
            # None: no figure (a held axis on its rail, not regulated: entry["not_regulated"] says why)
            entry["mte"] = [t.mte if t else None for t in a.tracking]
            entry["rmste"] = [t.rmste if t else None for t in a.tracking]
            if any(a.not_regulated):
                entry["not_regulated"] = list(a.not_regulated)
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
