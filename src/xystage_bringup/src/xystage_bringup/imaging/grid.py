"""The pixel grid of an image: a rectangle of the stage's XY plane cut into nx x ny square-or-not pixels."""
from dataclasses import dataclass
from typing import Tuple

import numpy as np


@dataclass(frozen=True)
class PixelGrid:
    """origin: (x, y) m of the corner of pixel (0, 0); size: (width, height) m; pixels: (nx, ny).
    Row iy of an image covers y in [origin_y + iy * dy, origin_y + (iy + 1) * dy): row 0 is the lowest y."""
    origin: Tuple[float, float]
    size: Tuple[float, float]
    pixels: Tuple[int, int]

    def __post_init__(self):
        nx, ny = self.pixels
        if int(nx) != nx or int(ny) != ny or nx < 1 or ny < 1:
            raise ValueError(f"pixels must be two positive integers, got {self.pixels}")
        if not all(np.isfinite(v) for v in (*self.origin, *self.size)):
            raise ValueError(f"origin {self.origin} and size {self.size} must be finite (m)")
        if self.size[0] <= 0 or self.size[1] <= 0:
            raise ValueError(f"size must be positive (m), got {self.size}")

    @property
    def pixel_size(self) -> Tuple[float, float]:
        """(dx, dy) m."""
        return self.size[0] / self.pixels[0], self.size[1] / self.pixels[1]

    def centres(self) -> Tuple[np.ndarray, np.ndarray]:
        """x of each column's centre, y of each row's centre (m)."""
        dx, dy = self.pixel_size
        return (self.origin[0] + (np.arange(self.pixels[0]) + 0.5) * dx,
                self.origin[1] + (np.arange(self.pixels[1]) + 0.5) * dy)

    def pixel_of(self, x: np.ndarray, y: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Column and row of each point, and a mask of the points inside the grid (NaN positions are outside)."""
        dx, dy = self.pixel_size
        with np.errstate(invalid="ignore"):
            fx = np.floor((np.asarray(x, dtype=float) - self.origin[0]) / dx)
            fy = np.floor((np.asarray(y, dtype=float) - self.origin[1]) / dy)
            inside = (fx >= 0) & (fx < self.pixels[0]) & (fy >= 0) & (fy < self.pixels[1])
        ix = np.where(inside, fx, 0).astype(np.int64)
        iy = np.where(inside, fy, 0).astype(np.int64)
        return ix, iy, inside
