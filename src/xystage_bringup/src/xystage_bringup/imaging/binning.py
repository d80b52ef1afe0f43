"""Detector samples to an image: every sample goes to the pixel its position falls in, and each pixel is the mean of
its samples. By measured position (the capacitive sensors: the image is where the stage was) or by reference (where
it was told to be: what scanners without position sensors do). A count map goes with every image, so that an empty
pixel reads as empty (NaN), not as a value."""
from dataclasses import dataclass
from typing import Dict, Optional, Sequence

import numpy as np

from .grid import PixelGrid


@dataclass
class ScanImage:
    grid: PixelGrid
    mean: np.ndarray    # [ny, nx] float, NaN where no sample fell
    counts: np.ndarray  # [ny, nx] int, samples per pixel

    @property
    def filled_fraction(self) -> float:
        return float(np.count_nonzero(self.counts)) / self.counts.size

    @property
    def value_range(self):
        """(min, max) over the filled pixels; (nan, nan) for an empty image."""
        filled = self.mean[self.counts > 0]
        if filled.size == 0:
            return float("nan"), float("nan")
        return float(filled.min()), float(filled.max())


def bin_samples(grid: PixelGrid, x, y, values, mask: Optional[np.ndarray] = None) -> ScanImage:
    """Average `values` into the pixels of (x, y) (m); `mask` selects the samples to use (all by default).
    Samples outside the grid or with a non-finite position or value are left out."""
    x, y, values = (np.asarray(a, dtype=float) for a in (x, y, values))
    if not (x.shape == y.shape == values.shape):
        raise ValueError(f"x, y and values must have one shape, got {x.shape}, {y.shape}, {values.shape}")
    ix, iy, inside = grid.pixel_of(x, y)
    use = inside & np.isfinite(values)
    if mask is not None:
        use &= np.asarray(mask, dtype=bool)
    nx, ny = grid.pixels
    flat = iy[use] * nx + ix[use]
    counts = np.bincount(flat, minlength=nx * ny)
    sums = np.bincount(flat, weights=values[use], minlength=nx * ny)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return ScanImage(grid, mean.reshape(ny, nx), counts.reshape(ny, nx))


def trace_mask(index: np.ndarray, line_first_index: Sequence[int], retrace_first_index: Sequence[int]) -> np.ndarray:
    """True for the samples of the traces of a raster: from each line's first index to its retrace's first index."""
    index = np.asarray(index)
    mask = np.zeros(index.shape, dtype=bool)
    for first, retrace in zip(line_first_index, retrace_first_index):
        mask |= (index >= int(first)) & (index < int(retrace))
    return mask


def scan_images(grid: PixelGrid, samples, values: np.ndarray, line_first_index: Sequence[int],
                retrace_first_index: Sequence[int], by: str = "measured") -> Dict[str, ScanImage]:
    """Trace and retrace images of a raster, binned by "measured" position or by "reference". `samples` has index,
    position_x/_y and reference_x/_y arrays (xystage_bringup.samples.SampleSeries); `values` one value per sample.
    The retrace runs from each retrace start to the next line's start (the last: to the last sample)."""
    if by not in ("measured", "reference"):
        raise ValueError(f"binning must be 'measured' or 'reference', got {by!r}")
    if len(line_first_index) != len(retrace_first_index):
        raise ValueError("line_first_index and retrace_first_index must have one entry per line")
    x, y = ((samples.position_x, samples.position_y) if by == "measured"
            else (samples.reference_x, samples.reference_y))
    index = np.asarray(samples.index)
    traces = trace_mask(index, line_first_index, retrace_first_index)
    next_starts = list(line_first_index[1:]) + [int(index[-1]) + 1] if len(line_first_index) else []
    retraces = trace_mask(index, retrace_first_index, next_starts)
    return {"trace": bin_samples(grid, x, y, values, traces), "retrace": bin_samples(grid, x, y, values, retraces)}
