"""Table VI: the 5 um p-p sines, FB, FF+FB and ILC, beside the paper's numbers."""
from typing import List

from xystage_bringup import paper
from xystage_bringup.report.goals import GoalAnalysis
from xystage_bringup.report.learning import controller_of
from xystage_bringup.report.tables import _um, _table


def sine_rows(analyses: List[GoalAnalysis]):
    """Table VI rows: (frequency, controller) -> analysis of the last successful goal of that kind."""
    rows = {}
    for a in analyses:
        goal = a.record.goal
        if a.kind == "sine" and a.window is not None and abs(goal.amplitude - paper.SINE_AMPLITUDE) < 1e-9:
            rows[(float(goal.frequency), controller_of(a))] = a
    return rows


def table_vi_section(analyses: List[GoalAnalysis]) -> List[str]:
    """Table VI and what feedforward (and learning) cut against feedback."""
    out = []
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
    return out
