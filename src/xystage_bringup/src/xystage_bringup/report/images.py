"""Images of RASTER and PATH goals from a bag: one auxiliary input's samples binned by measured position and by
reference (xystage_bringup.imaging), trace and retrace apart, written as 16-bit PNG and Gwyddion simple field files,
with their figures: filled pixels, the value range, the trace-retrace shift and, for a known specimen (the
simulator's detector section), the grating's pitch and the registration against the specimen on the same grid."""
import os
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Dict, List, Optional, Tuple

import numpy as np

from xystage_bringup.imaging import (PixelGrid, ScanImage, Specimen, bin_samples, grating_pitch, registration_shift,
                                     trace_retrace_shift, write_gsf, write_png16)
from xystage_bringup.imaging.binning import scan_images
from xystage_bringup.report.goals import PATH, RASTER, GoalAnalysis

BINNINGS = ("measured", "reference")


@dataclass
class ImageFigures:
    binning: str
    filled: Tuple[float, float]             # trace, retrace (nan: none)
    value_range: Tuple[float, float]
    trace_retrace_shift: float              # m along the fast axis (nan: no retrace)
    pitch: float = float("nan")             # m, measured along the specimen's grating vector
    registration: float = float("nan")      # m, image against the rendered specimen along the grating vector


@dataclass
class GoalImages:
    number: int
    label: str
    grid: PixelGrid
    fast_axis: str
    images: Dict[str, Dict[str, ScanImage]] = field(default_factory=dict)  # binning -> part -> image
    figures: List[ImageFigures] = field(default_factory=list)


def _grid(analysis: GoalAnalysis, pixels: Optional[Tuple[int, int]]) -> Tuple[PixelGrid, str]:
    """The grid the controller imaged the goal on (its result's images) unless `pixels` asks for another; else a
    raster's rectangle or the path's bounding box."""
    goal, result = analysis.record.goal, analysis.record.result
    fast = "xy"[int(goal.raster_fast_axis)] if goal.type == RASTER else "x"
    images = getattr(result, "images", None)
    if images and pixels is None:
        first = images[0]
        width, height = first.image.width, first.image.height
        return (PixelGrid((float(first.origin[0]), float(first.origin[1])),
                          (float(first.pixel_size[0]) * width, float(first.pixel_size[1]) * height), (width, height)),
                fast)
    if goal.type == RASTER:
        fast = int(goal.raster_fast_axis)
        default = [0, 0]
        default[fast], default[1 - fast] = 256, int(goal.raster_lines)
        return (PixelGrid(tuple(goal.raster_origin), tuple(goal.raster_size), tuple(pixels or default)),
                "xy"[fast])
    window = analysis.window
    lo, hi = window.reference.min(axis=1), window.reference.max(axis=1)
    return PixelGrid((float(lo[0]), float(lo[1])), (float(hi[0] - lo[0]), float(hi[1] - lo[1])),
                     tuple(pixels or (256, 256))), "x"


def goal_images(number: int, analysis: GoalAnalysis, input_name: str, pixels=None,
                specimen: Optional[Specimen] = None) -> Optional[GoalImages]:
    """The images of one RASTER or PATH goal with a result; None for other goals."""
    goal, result = analysis.record.goal, analysis.record.result
    if goal.type not in (RASTER, PATH) or result is None or analysis.move is None:
        return None
    move = analysis.move
    if input_name not in move.aux_names:
        raise ValueError(f"goal {number}: no auxiliary input {input_name!r} in the bag (inputs: {move.aux_names})")
    values = move.aux[move.aux_names.index(input_name)]
    grid, fast = _grid(analysis, pixels)
    out = GoalImages(number, analysis.label or analysis.description, grid, fast)
    samples = SimpleNamespace(index=move.index, position_x=move.position[0], position_y=move.position[1],
                              reference_x=move.reference[0], reference_y=move.reference[1])
    truth = specimen.render(grid) if specimen is not None else None
    for by in BINNINGS:
        if goal.type == RASTER:
            parts = scan_images(grid, samples, values, list(result.line_first_index),
                                list(result.retrace_first_index), by)
        else:
            in_window = (move.index >= result.window_first_index) & (move.index <= result.window_last_index)
            x, y = (move.position if by == "measured" else move.reference)
            parts = {"trace": bin_samples(grid, x, y, values, in_window)}
        out.images[by] = parts
        trace, retrace = parts["trace"], parts.get("retrace")
        shift = (trace_retrace_shift(trace.mean, retrace.mean, grid.pixel_size, fast)
                 if retrace is not None and retrace.filled_fraction > 0 else float("nan"))
        figures = ImageFigures(by, (trace.filled_fraction, retrace.filled_fraction if retrace else float("nan")),
                               trace.value_range, shift)
        if specimen is not None and specimen.kind == "grating":
            axis = specimen.grating_axis
            figures.pitch = grating_pitch(trace.mean, grid.pixel_size[0 if axis == "x" else 1], axis)
            dx, dy = registration_shift(trace.mean, truth, grid.pixel_size)
            figures.registration = dx if axis == "x" else dy
        out.figures.append(figures)
    return out


def write_goal_images(images: GoalImages, directory: str, unit: str) -> List[str]:
    os.makedirs(directory, exist_ok=True)
    stem = "".join(c if c.isalnum() or c in "-_" else "_" for c in f"{images.number:02d}_{images.label}")
    paths = []
    for by, parts in images.images.items():
        for part, image in parts.items():
            if image.filled_fraction == 0:
                continue
            base = os.path.join(directory, f"{stem}_{by}_{part}")
            write_png16(base + ".png", image, unit=unit)
            write_gsf(base + ".gsf", image, z_unit=unit, title=f"{images.label} {part}, by {by} position")
            paths += [base + ".png", base + ".gsf"]
    return paths


def images_section(all_images: List[GoalImages], input_name: str, unit: str) -> List[str]:
    nm = lambda v: "-" if not np.isfinite(v) else f"{v * 1e9:.1f}"
    out = [f"\nImages of {input_name!r} ({unit}), binned by measured position and by reference; pitch and registration "
           "against the specimen along its grating vector (nm)",
           f"{'goal':>4}  {'binning':9}  {'pixels':>9}  {'filled trace/retrace':>20}  {'range':>17}  "
           f"{'trace-retrace':>13}  {'pitch':>8}  {'registration':>12}"]
    for images in all_images:
        for f in images.figures:
            filled = "/".join("-" if not np.isfinite(v) else f"{v * 100:.1f} %" for v in f.filled)
            out.append(f"{images.number:>4}  {f.binning:9}  {images.grid.pixels[0]:>4}x{images.grid.pixels[1]:<4}  "
                       f"{filled:>20}  {f.value_range[0]:>8.4f}..{f.value_range[1]:<7.4f}  "
                       f"{nm(f.trace_retrace_shift):>13}  {nm(f.pitch):>8}  {nm(f.registration):>12}")
    return out
