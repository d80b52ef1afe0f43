"""The live view's scan image, ROS-free: a ScanImage's pixel means (sensor_msgs/Image 32FC1, NaN where no sample fell)
quantised to 8 bits with their value range for the page, and a per-part rate limit that always delivers the latest
frame. SI units on the wire (origin and pixel size in m); the page labels um."""
import base64
import math
from typing import Dict, Hashable, List, Optional, Tuple

import numpy as np

EMPTY_CODE = 0      # a pixel no sample fell in
TOP_CODE = 255      # the range's maximum; codes 1 .. 255 span [lo, hi] linearly
PARTS = {0: "trace", 1: "retrace"}                 # xystage_msgs/ScanImage TRACE, RETRACE
BINNINGS = {0: "measured position", 1: "reference"}   # BINNING_MEASURED, BINNING_REFERENCE
PIXEL_TYPES = {"32FC1": "f4", "32SC1": "i4"}


def image_array(encoding: str, height: int, width: int, step: int, is_bigendian: bool, data: bytes) -> np.ndarray:
    """The (height, width) array of a one-channel sensor_msgs/Image (32FC1 or 32SC1; row 0 first). Raises ValueError
    naming what does not fit (the encoding, or a step or data length too short for the size)."""
    kind = PIXEL_TYPES.get(encoding)
    if kind is None:
        raise ValueError(f"image encoding '{encoding}' is not one of {', '.join(PIXEL_TYPES)}")
    if height < 1 or width < 1:
        raise ValueError(f"image size {width} x {height} has no pixel")
    if step < 4 * width or step % 4 or len(data) < step * height:
        raise ValueError(f"image {width} x {height}: step {step} B and {len(data)} B of data do not hold "
                         f"{height} rows of {width} 4-byte pixels")
    rows = np.frombuffer(bytes(data[:step * height]), dtype=(">" if is_bigendian else "<") + kind)
    return rows.reshape(height, step // 4)[:, :width]


def quantise(means: np.ndarray) -> Tuple[np.ndarray, Optional[float], Optional[float]]:
    """(codes, lo, hi): lo and hi the min and max of the finite means (None when none is), codes uint8 of the same
    shape, EMPTY_CODE where the mean is not finite, else 1 + round(254 (v - lo) / (hi - lo)) (the middle code 128
    when every filled pixel has one value). The page's value of code c is lo + (c - 1) (hi - lo) / 254: within
    (hi - lo) / 508 of the mean."""
    means = np.asarray(means, dtype=float)
    filled = np.isfinite(means)
    codes = np.full(means.shape, EMPTY_CODE, dtype=np.uint8)
    if not filled.any():
        return codes, None, None
    lo, hi = float(means[filled].min()), float(means[filled].max())
    if hi > lo:
        scaled = np.rint((means[filled] - lo) / (hi - lo) * (TOP_CODE - 1))
        codes[filled] = (1 + scaled).astype(np.uint8)
    else:
        codes[filled] = (TOP_CODE + 1) // 2
    return codes, lo, hi


def dequantise(codes: np.ndarray, lo: Optional[float], hi: Optional[float]) -> np.ndarray:
    """The page's values of the codes (NaN for EMPTY_CODE): the inverse of quantise, what the page colours."""
    codes = np.asarray(codes)
    values = np.full(codes.shape, np.nan)
    filled = codes != EMPTY_CODE
    if lo is None or not filled.any():
        return values
    if hi > lo:
        values[filled] = lo + (codes[filled].astype(float) - 1) * (hi - lo) / (TOP_CODE - 1)
    else:
        values[filled] = lo
    return values


def reduce_to(means: np.ndarray, max_side: int) -> Tuple[np.ndarray, int]:
    """(means averaged over k x k blocks, k): k the smallest integer that brings both sides to <= max_side pixels
    (k = 1: the means as they are). A block's mean is over its filled pixels (NaN when none is); the last row and
    column of blocks may cover fewer pixels. Keeps what the page receives small for a 4096-pixel image."""
    means = np.asarray(means, dtype=float)
    k = max(1, -(-max(means.shape) // int(max_side)))
    if k == 1:
        return means, 1
    rows, cols = -(-means.shape[0] // k), -(-means.shape[1] // k)
    padded = np.full((rows * k, cols * k), np.nan)
    padded[:means.shape[0], :means.shape[1]] = means
    blocks = padded.reshape(rows, k, cols, k)
    filled = np.isfinite(blocks)
    counts = filled.sum(axis=(1, 3))
    sums = np.where(filled, blocks, 0.0).sum(axis=(1, 3))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan), k


def frame_payload(means: np.ndarray, meta: dict, max_side: int = 512) -> dict:
    """What the page gets of one image: `meta` (part, goal_id, input_name, input_unit, binning, origin, pixel_size,
    complete, stamp) with filled (fraction of the image's pixels with a sample), width and height (of the image,
    and of the grid sent: shown_width, shown_height, reduced by reduce_to with its factor as `reduction` and the
    shown pixel size as shown_pixel_size), lo, hi (the range of the means shown) and codes (base64 of the grid's uint8
    codes, row 0 = the lowest y first, each row from the lowest x)."""
    means = np.asarray(means, dtype=float)
    shown, k = reduce_to(means, max_side)
    codes, lo, hi = quantise(shown)
    payload = dict(meta)
    payload.update({"width": int(means.shape[1]), "height": int(means.shape[0]),
                    "filled": float(np.count_nonzero(np.isfinite(means))) / means.size,
                    "shown_width": int(codes.shape[1]), "shown_height": int(codes.shape[0]), "reduction": k,
                    "shown_pixel_size": [float(v) * k for v in meta["pixel_size"]], "lo": lo, "hi": hi,
                    "codes": base64.b64encode(np.ascontiguousarray(codes).tobytes()).decode("ascii")})
    return payload


class LatestEach:
    """Per key, the latest item put, handed out at most once per `interval` (wall s, the caller's clock): a frame that
    arrives sooner waits, and is replaced by a newer one, so the last frame of a scan (complete) is always delivered,
    at most `interval` late, and nothing is delivered twice."""

    def __init__(self, interval: float):
        if not interval >= 0 or not math.isfinite(interval):
            raise ValueError(f"interval must be a finite number of s >= 0, got {interval}")
        self.interval = interval
        self._pending: Dict[Hashable, object] = {}
        self._sent_at: Dict[Hashable, float] = {}

    def put(self, key: Hashable, item) -> None:
        self._pending[key] = item

    def take(self, now: float) -> List[Tuple[Hashable, object]]:
        """The (key, item) pairs due at `now`, removed from the pending ones."""
        due = [k for k in self._pending if now - self._sent_at.get(k, -math.inf) >= self.interval]
        for key in due:
            self._sent_at[key] = now
        return [(key, self._pending.pop(key)) for key in due]
