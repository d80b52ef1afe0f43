"""Figures of merit of a scan image: the period of a grating (the peak of its spectrum, refined on the continuous
transform), the registration of an image against a reference image (cross-correlation peak refined on an upsampled
transform), and the shift between trace and retrace images."""
import warnings
from typing import Tuple

import numpy as np

_UPSAMPLE = 50  # sub-pixel steps of the registration refinement (1/50 pixel)


def _filled(image: np.ndarray) -> np.ndarray:
    """The image with empty (NaN) pixels set to the mean of the filled ones, mean removed."""
    image = np.asarray(image, dtype=float)
    finite = np.isfinite(image)
    if not finite.any():
        raise ValueError("the image has no filled pixel")
    out = np.where(finite, image, image[finite].mean())
    return out - out.mean()


def _profile(image: np.ndarray, axis: str) -> np.ndarray:
    """Mean across the lines of the grating: along y for a grating varying in x, and vice versa."""
    if axis not in ("x", "y"):
        raise ValueError(f"axis must be 'x' or 'y', got {axis!r}")
    image = np.asarray(image, dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an empty column: NaN, filled below
        profile = np.nanmean(image, axis=0 if axis == "x" else 1)
    finite = np.isfinite(profile)
    if finite.sum() < 4:
        raise ValueError("fewer than 4 filled columns/rows: no period can be measured")
    return np.where(finite, profile, profile[finite].mean())


def _dtft_magnitude(signal: np.ndarray, frequency: float) -> float:
    n = np.arange(signal.size)
    return float(abs(np.sum(signal * np.exp(-2j * np.pi * frequency * n))))


def grating_pitch(image: np.ndarray, pixel_size: float, axis: str = "x") -> float:
    """Period (m) of the strongest periodic component along `axis`, from the profile across the lines, Hann-windowed:
    the peak of a 16x zero-padded FFT, refined by a golden-section search of the continuous transform's magnitude."""
    if not (np.isfinite(pixel_size) and pixel_size > 0):
        raise ValueError(f"pixel_size must be positive (m), got {pixel_size}")
    p = _profile(image, axis)
    p = (p - p.mean()) * np.hanning(p.size)
    pad = 16 * p.size
    spectrum = np.abs(np.fft.rfft(p, pad))
    spectrum[: 2 * 16] = 0.0  # DC and the window's own lobe: below 2 periods per field
    k = int(np.argmax(spectrum))
    lo, hi = (k - 1) / pad, (k + 1) / pad  # cycles per pixel
    g = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = lo + (1 - g) * (hi - lo), lo + g * (hi - lo)
    fa, fb = _dtft_magnitude(p, a), _dtft_magnitude(p, b)
    for _ in range(60):
        if fa > fb:
            hi, b, fb = b, a, fa
            a = lo + (1 - g) * (hi - lo)
            fa = _dtft_magnitude(p, a)
        else:
            lo, a, fa = a, b, fb
            b = lo + g * (hi - lo)
            fb = _dtft_magnitude(p, b)
    return pixel_size / (0.5 * (lo + hi))


def _nearest_strong_peak(correlation: np.ndarray, pixel_size) -> np.ndarray:
    """The signed (row, column) shift of the local maximum of the correlation nearest to zero shift among those within
    80 % of the highest: a periodic specimen correlates almost as well one period away (and, where the scan's error
    varies along a line, sometimes better), and the displacement a scan can cause is the smallest one."""
    shape = np.array(correlation.shape)
    neighbours = [np.roll(correlation, (dr, dc), axis=(0, 1)) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]
    local = np.all([correlation >= n for n in neighbours], axis=0) & (correlation >= 0.8 * correlation.max())
    rows, cols = np.nonzero(local)
    rows = np.where(rows > shape[0] // 2, rows - shape[0], rows)
    cols = np.where(cols > shape[1] // 2, cols - shape[1], cols)
    distance = np.hypot(rows * pixel_size[1], cols * pixel_size[0])
    k = int(np.argmin(distance))
    return np.array([rows[k], cols[k]], dtype=float)


def registration_shift(image: np.ndarray, reference: np.ndarray, pixel_size: Tuple[float, float]) -> Tuple[float, float]:
    """(dx, dy) m by which `image` is displaced from `reference` (same grid): the cross-correlation's peak nearest to
    zero shift among the strong ones, refined to 1/50 pixel on the upsampled transform around it. Empty pixels count as the mean.
    Along a direction in which both images are uniform (the lines of a grating) the figure means nothing."""
    a, r = _filled(image), _filled(reference)
    if a.shape != r.shape:
        raise ValueError(f"image {a.shape} and reference {r.shape} must be on one grid")
    # Zero-padded to twice the size: a linear, not circular, correlation, whose overlap shrinks with the shift, so
    # that a periodic specimen's peak at zero shift beats its copies one period away.
    padded = (2 * a.shape[0], 2 * a.shape[1])
    cross = np.fft.fft2(a, padded) * np.conj(np.fft.fft2(r, padded))
    correlation = np.fft.ifft2(cross).real
    shape = np.array(correlation.shape)
    peak = _nearest_strong_peak(correlation, pixel_size)  # signed integer shift (rows, columns)
    # Correlation on a fine grid of +-1.5 pixels about the integer peak, by explicit DFTs of `cross`.
    offsets = np.arange(-1.5 * _UPSAMPLE, 1.5 * _UPSAMPLE + 1) / _UPSAMPLE
    rows = peak[0] + offsets
    cols = peak[1] + offsets
    fr = np.fft.fftfreq(shape[0])
    fc = np.fft.fftfreq(shape[1])
    kernel_r = np.exp(2j * np.pi * np.outer(rows, fr))
    kernel_c = np.exp(2j * np.pi * np.outer(fc, cols))
    fine = (kernel_r @ cross @ kernel_c).real
    i, j = np.unravel_index(int(np.argmax(fine)), fine.shape)
    dx, dy = float(cols[j] * pixel_size[0]), float(rows[i] * pixel_size[1])
    # A direction along which the reference does not vary (a grating's lines) has no registration: NaN.
    energy_x = float(np.sum(np.diff(r, axis=1) ** 2))
    energy_y = float(np.sum(np.diff(r, axis=0) ** 2))
    total = energy_x + energy_y
    if total == 0.0:
        return float("nan"), float("nan")
    return (dx if energy_x > 1e-6 * total else float("nan"), dy if energy_y > 1e-6 * total else float("nan"))


def trace_retrace_shift(trace: np.ndarray, retrace: np.ndarray, pixel_size: Tuple[float, float],
                        fast_axis: str = "x") -> float:
    """Shift (m) of the retrace image against the trace image along the fast axis."""
    dx, dy = registration_shift(retrace, trace, pixel_size)
    if fast_axis not in ("x", "y"):
        raise ValueError(f"fast_axis must be 'x' or 'y', got {fast_axis!r}")
    return dx if fast_axis == "x" else dy
