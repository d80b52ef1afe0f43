"""Fig. 27: circles, errors against speed (the paper gives these only as a figure)."""
import math
from typing import List

from xystage_bringup.report.goals import GoalAnalysis
from xystage_bringup.report.learning import controller_of
from xystage_bringup.report.tables import _nm, _table


def circle_frequency(goal) -> float:
    return goal.speed / (2 * math.pi * goal.amplitude) if goal.speed > 0 else goal.frequency


def circle_speed(goal) -> float:
    return goal.speed if goal.speed > 0 else 2 * math.pi * goal.amplitude * goal.frequency


def circle_section(analyses: List[GoalAnalysis]) -> List[str]:
    """Fig. 27's table, and the circles that were refused."""
    out = []
    circles = [a for a in analyses if a.kind == "circle" and a.window is not None]
    if circles:
        out.append("\nFig. 27: circles (10 um radius, smaller where the 0-10 V range forced it), errors vs speed (nm).\n"
                   "  The paper gives these only as a figure: errors 'do not increase significantly as the speed increases'.")
        rows = []
        for a in sorted(circles, key=lambda a: circle_speed(a.record.goal)):
            rows.append([f"{circle_speed(a.record.goal)*1e6:.1f}", f"{a.record.goal.amplitude*1e6:.1f}",
                         f"{circle_frequency(a.record.goal):.2f}", controller_of(a),
                         _nm(a.tracking[0].mte), _nm(a.tracking[0].rmste), _nm(a.tracking[1].mte),
                         _nm(a.tracking[1].rmste), _nm(a.contour.max), _nm(a.contour.rms)])
        out.append(_table(["um/s", "radius um", "Hz", "ctrl", "MTE x", "RMSTE x", "MTE y", "RMSTE y",
                           "contour max", "contour rms"], rows))
    for a in analyses:
        if a.kind == "circle" and a.window is None and a.record.result is not None:
            out.append(f"  not run: {a.label or a.description}: {a.record.result.error_string}")
    return out
