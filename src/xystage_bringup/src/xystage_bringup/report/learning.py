"""Learned goals (iterative learning control): the "ILC" controller name beside FB and FF+FB, and the error per
pass from the result's pass_*_error arrays, the last pass recomputed from the bag (the window is the last pass's)."""
import math
from typing import List, Tuple

from xystage_bringup.report.goals import MODE_NAMES, GoalAnalysis
from xystage_bringup.report.tables import _nm, _table, agrees


def learned(a: GoalAnalysis) -> bool:
    """The goal learned over passes: its result carries the error per pass."""
    result = a.record.result
    return result is not None and bool(getattr(result, "learning_passes_run", 0))


def controller_of(a: GoalAnalysis) -> str:
    """FB, FF+FB, FF, or ILC for a learned goal (FF+FB plus the learned correction)."""
    return "ILC" if learned(a) else MODE_NAMES.get(a.record.goal.mode, "?")


def pass_errors(result) -> List[Tuple[float, float, float, float]]:
    """(RMSTE x, MTE x, RMSTE y, MTE y) per pass played, from the result's arrays (m)."""
    return list(zip(result.pass_rms_error_x, result.pass_max_error_x, result.pass_rms_error_y,
                    result.pass_max_error_y))


def check_last_pass(analysis: GoalAnalysis) -> None:
    """The window is the last pass's: its recomputed errors must be the last entry of the per-pass arrays."""
    passes = pass_errors(analysis.record.result)
    if len(passes) != analysis.record.result.learning_passes_run:
        analysis.problems.append(f"learning: {len(passes)} pass entries for {analysis.record.result.learning_passes_run}"
                                 " passes run")
    if not passes:
        return
    last = passes[-1]
    for axis in (0, 1):
        if analysis.tracking[axis] is None:
            continue  # not regulated (held on a rail): no figure to check
        for name, mine, theirs in (("RMSTE", analysis.tracking[axis].rmste, last[2 * axis]),
                                   ("MTE", analysis.tracking[axis].mte, last[2 * axis + 1])):
            if not agrees(mine, theirs):
                analysis.problems.append(f"{'XY'[axis]} last pass {name}: recomputed {mine*1e9:.2f} nm, "
                                         f"pass_*_error {theirs*1e9:.2f} nm")



def learning_sections(analyses: List[GoalAnalysis]) -> List[str]:
    """Per learned goal: its error per pass."""
    out = []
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
    return out
