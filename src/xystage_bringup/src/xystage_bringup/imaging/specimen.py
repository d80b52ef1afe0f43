"""A specimen's field f(x, y) on the stage's plane, rendered onto a pixel grid as the mean over each pixel (what the
binning of a scan that visits the whole pixel measures). The same kinds as the simulator's specimen."""
from dataclasses import dataclass

import numpy as np

from .grid import PixelGrid

KINDS = ("grating", "checkerboard")


@dataclass(frozen=True)
class Specimen:
    """kind: "grating" (lines of period `pitch` m, the bright fraction `duty`, varying along the direction at
    `angle` rad from x) or "checkerboard" (squares of side pitch / 2). Values: `low` in dark, `high` in bright."""
    kind: str = "grating"
    pitch: float = 1.0e-6
    duty: float = 0.5
    angle: float = 0.0
    low: float = 0.0
    high: float = 1.0

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"specimen kind must be one of {KINDS}, got {self.kind!r}")
        if not (np.isfinite(self.pitch) and self.pitch > 0):
            raise ValueError(f"specimen pitch must be positive (m), got {self.pitch}")
        if not 0.0 < self.duty < 1.0:
            raise ValueError(f"specimen duty must be in (0, 1), got {self.duty}")

    def value(self, x, y) -> np.ndarray:
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if self.kind == "grating":
            u = x * np.cos(self.angle) + y * np.sin(self.angle)
            bright = np.mod(u / self.pitch, 1.0) < self.duty
        else:
            half = self.pitch / 2.0
            bright = (np.floor(x / half) + np.floor(y / half)) % 2 == 0
        return np.where(bright, self.high, self.low)

    def render(self, grid: PixelGrid, supersample: int = 8) -> np.ndarray:
        """[ny, nx] mean of the field over each pixel, from supersample x supersample points per pixel."""
        dx, dy = grid.pixel_size
        sub = (np.arange(supersample) + 0.5) / supersample
        xs = grid.origin[0] + (np.arange(grid.pixels[0])[:, None] + sub[None, :]).ravel() * dx
        ys = grid.origin[1] + (np.arange(grid.pixels[1])[:, None] + sub[None, :]).ravel() * dy
        field = self.value(xs[None, :], ys[:, None])
        ny, nx = grid.pixels[1], grid.pixels[0]
        return field.reshape(ny, supersample, nx, supersample).mean(axis=(1, 3))
