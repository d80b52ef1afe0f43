"""A specimen's field f(x, y) on the stage's plane, as the simulator's detector sees it (config/simulator.yaml,
detector/specimen: the same kinds and parameters), in detector volts, rendered onto a pixel grid as the mean over
each pixel (what binning a scan that visits the whole pixel measures)."""
from dataclasses import dataclass
from typing import Tuple

import numpy as np

from .grid import PixelGrid

KINDS = ("grating", "checkerboard")


@dataclass(frozen=True)
class Specimen:
    """kind "grating": lines of period `pitch` m, bright for the first `duty` of each period along the grating vector
    at `angle` rad from x; "checkerboard": squares of side `square` m rotated by `angle`, the one at the origin bright.
    Levels: bright (1 + contrast) / 2, dark (1 - contrast) / 2, times `gain` plus `offset` (V)."""
    kind: str = "grating"
    origin: Tuple[float, float] = (0.0, 0.0)
    contrast: float = 0.8
    pitch: float = 1.0e-6
    duty: float = 0.5
    square: float = 2.0e-6
    angle: float = 0.0
    gain: float = 1.0
    offset: float = 0.0

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"specimen kind must be one of {KINDS} here, got {self.kind!r}")
        if not (np.isfinite(self.pitch) and self.pitch > 0 and np.isfinite(self.square) and self.square > 0):
            raise ValueError(f"specimen pitch and square must be positive (m), got {self.pitch}, {self.square}")
        if not 0.0 < self.duty < 1.0:
            raise ValueError(f"specimen duty must be in (0, 1), got {self.duty}")

    @classmethod
    def from_detector(cls, detector: dict) -> "Specimen":
        """From a detector section (simulator.yaml's `detector`, or the `simulator/detector` of an aux_config file)."""
        spec = detector.get("specimen", {})
        kind = spec.get("kind", "grating")
        section = spec.get(kind, {})
        return cls(kind=kind, origin=tuple(spec.get("origin", (0.0, 0.0))), contrast=float(spec.get("contrast", 0.8)),
                   pitch=float(section.get("pitch", 1e-6)), duty=float(section.get("duty", 0.5)),
                   square=float(section.get("square", 2e-6)), angle=float(section.get("angle", 0.0)),
                   gain=float(detector.get("gain", 1.0)), offset=float(detector.get("offset", 0.0)))

    @property
    def grating_axis(self) -> str:
        """The image axis a grating varies along ("x" or "y"), when its vector is within 1 degree of one."""
        c, s = abs(np.cos(self.angle)), abs(np.sin(self.angle))
        if c > np.cos(np.radians(1.0)):
            return "x"
        if s > np.cos(np.radians(1.0)):
            return "y"
        raise ValueError(f"the grating's vector ({self.angle} rad) is along neither image axis")

    def value(self, x, y) -> np.ndarray:
        dx = np.asarray(x, dtype=float) - self.origin[0]
        dy = np.asarray(y, dtype=float) - self.origin[1]
        c, s = np.cos(self.angle), np.sin(self.angle)
        if self.kind == "grating":
            u = (dx * c + dy * s) / self.pitch
            bright = (u - np.floor(u)) < self.duty
        else:
            u = np.floor((dx * c + dy * s) / self.square)
            v = np.floor((-dx * s + dy * c) / self.square)
            bright = np.mod(np.abs(u + v), 2.0) < 0.5
        level = np.where(bright, 0.5 * (1.0 + self.contrast), 0.5 * (1.0 - self.contrast))
        return self.gain * level + self.offset

    def render(self, grid: PixelGrid, supersample: int = 8) -> np.ndarray:
        """[ny, nx] mean of the field over each pixel, from supersample x supersample points per pixel."""
        dx, dy = grid.pixel_size
        sub = (np.arange(supersample) + 0.5) / supersample
        xs = grid.origin[0] + (np.arange(grid.pixels[0])[:, None] + sub[None, :]).ravel() * dx
        ys = grid.origin[1] + (np.arange(grid.pixels[1])[:, None] + sub[None, :]).ravel() * dy
        field = self.value(xs[None, :], ys[:, None])
        ny, nx = grid.pixels[1], grid.pixels[0]
        return field.reshape(ny, supersample, nx, supersample).mean(axis=(1, 3))
