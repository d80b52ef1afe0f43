"""Steps (Fig. 21: the step figures per moving axis, slew-limited rises named) and the resolution staircase
(Fig. 20: the measured increments)."""
from typing import List

import numpy as np

from xystage_bringup import metrics, paper
from xystage_bringup.limits import CommandLimits, limit_of_rise
from xystage_bringup.report.goals import GoalAnalysis
from xystage_bringup.report.tables import _nm, _um, _table


def analyse_step(analysis: GoalAnalysis, period: float, limits: CommandLimits) -> None:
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



def staircase_resolved(a: GoalAnalysis) -> bool:
    """Every measured increment within half a step of the commanded one."""
    increments = np.diff([level.mean for level in a.levels])
    return increments.size > 0 and bool(np.all(np.abs(increments - a.record.goal.step_height)
                                               < 0.5 * abs(a.record.goal.step_height)))


def step_sections(analyses: List[GoalAnalysis]) -> List[str]:
    """Fig. 21's step table and Fig. 20's staircases."""
    out = []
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
    return out
