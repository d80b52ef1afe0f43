"""Fig. 23 / Table V: repeatability along X from the staircase passes, and the X->Y cross coupling."""
import math
from typing import List, Optional

import numpy as np

from xystage_bringup import metrics, paper
from xystage_bringup.bagfile import Recording
from xystage_bringup.report.goals import REPEATABILITY_READING, GoalAnalysis
from xystage_bringup.report.tables import _nm, _um, _table


def repeatability_of(analyses: List[GoalAnalysis]) -> Optional[metrics.Repeatability]:
    passes = [a.levels for a in analyses if a.kind == "repeatability" and a.levels]
    return metrics.repeatability(passes) if passes else None


def repeatability_sections(recording: Recording, analyses: List[GoalAnalysis]) -> List[str]:
    """Fig. 23 / Table V and the cross-coupling readings."""
    out = []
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
    return out
