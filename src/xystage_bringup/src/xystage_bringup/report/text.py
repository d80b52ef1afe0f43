"""The printed report: the recording, every goal, then the paper's tables in the paper's order."""
from typing import List

from xystage_bringup.bagfile import Recording
from xystage_bringup.report.circles import circle_section
from xystage_bringup.report.goals import GoalAnalysis
from xystage_bringup.report.learning import learning_sections
from xystage_bringup.report.rasters import path_and_raster_sections
from xystage_bringup.report.repeatability import repeatability_sections
from xystage_bringup.report.sines import table_vi_section
from xystage_bringup.report.steps import step_sections
from xystage_bringup.report.tables import _nm, _table
from xystage_bringup.report.triangles import triangle_sections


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
                if a.tracking[axis] else f"{'XY'[axis]} not regulated (on its rail)"
                for axis in (0, 1) if a.record.goal is not None and axis not in a.moving and
                (a.tracking[axis] or a.not_regulated[axis])]
        rows.append([str(n), (a.label or "-") + (" ?" if a.guessed else ""), a.description, a.record.status_name,
                     _nm(tx.mte) if tx else "-", _nm(tx.rmste, 2) if tx else "-",
                     _nm(ty.mte) if ty else "-", _nm(ty.rmste, 2) if ty else "-", ", ".join(held) or "-",
                     "ok" if not a.problems else "; ".join(a.problems)])
    out.append(_table(["#", "label", "goal", "status", "MTE x", "RMSTE x", "MTE y", "RMSTE y",
                       "held: cross-coupling MTE / RMSTE", "check"], rows))
    out.extend(table_vi_section(analyses))
    out.extend(circle_section(analyses))
    out.extend(triangle_sections(analyses))
    out.extend(learning_sections(analyses))
    out.extend(step_sections(analyses))
    out.extend(path_and_raster_sections(analyses, samples.period))
    out.extend(repeatability_sections(recording, analyses))
    return "\n".join(out)
