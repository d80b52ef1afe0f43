"""Triangles (Eq. 42: FB, FF+FB, ILC) and the open-loop hysteresis loop width."""
import math
from typing import List

import numpy as np

from xystage_bringup.report.goals import MODE_NAMES, GoalAnalysis
from xystage_bringup.report.learning import controller_of
from xystage_bringup.report.tables import _nm, _um, _table


def triangle_sections(analyses: List[GoalAnalysis]) -> List[str]:
    """The open-loop hysteresis loop widths and the triangle tracking table."""
    out = []
    loops = [a for a in analyses if a.kind == "hysteresis" and math.isfinite(a.loop_width)]
    if loops:
        out.append("\nOpen-loop hysteresis: loop width of position against reference (widest gap between the\n"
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
    return out
