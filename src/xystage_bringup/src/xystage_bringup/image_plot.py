"""A scan image as a figure: the image files that stage_client --save-image and stage_report --images write (16-bit
PNG or Gwyddion .gsf) read back into the imaging core's ScanImage, and drawn with axes in um, empty pixels shown as
empty and a colour bar in the input's unit (matplotlib, Agg: files only)."""
import textwrap
from typing import Tuple

import numpy as np

from xystage_bringup.imaging import PixelGrid, ScanImage, read_gsf


def read_png16(path: str) -> Tuple[ScanImage, str]:
    """(image, unit) of a PNG of write_png16: 1..65535 onto its value_min..value_max, 0 = empty; top row = highest y.
    Values within the 16-bit quantisation, (value_max - value_min) / 65534."""
    from PIL import Image
    with Image.open(path) as png:
        pixels = np.array(png)[::-1].astype(float)
        text = dict(png.text)
    try:
        lo, hi = float(text["value_min"]), float(text["value_max"])
        dx, dy = float(text["pixel_size_x_m"]), float(text["pixel_size_y_m"])
        origin = (float(text["origin_x_m"]), float(text["origin_y_m"]))
    except KeyError as missing:
        raise ValueError(f"{path}: no {missing.args[0]} text chunk (not a scan image PNG of stage_client or "
                         "stage_report)") from None
    ny, nx = pixels.shape
    span = hi - lo if hi > lo else 1.0
    filled = pixels > 0
    mean = np.where(filled, lo + (pixels - 1.0) / 65534.0 * span, np.nan)
    grid = PixelGrid(origin, (dx * nx, dy * ny), (nx, ny))
    return ScanImage(grid, mean, filled.astype(np.int64)), text.get("unit", "V")


def read_image(path: str) -> Tuple[ScanImage, str]:
    """(image, unit) of a .png (see read_png16) or a .gsf (every pixel filled: a GSF has no empty pixel)."""
    if path.lower().endswith(".gsf"):
        header, data = read_gsf(path)
        nx, ny = int(header["XRes"]), int(header["YRes"])
        grid = PixelGrid((float(header.get("XOffset", 0.0)), float(header.get("YOffset", 0.0))),
                         (float(header["XReal"]), float(header["YReal"])), (nx, ny))
        return ScanImage(grid, data.astype(float), np.ones((ny, nx), dtype=np.int64)), header.get("ZUnits", "")
    return read_png16(path)


def plot_image(image: ScanImage, unit: str, path: str, title: str = "", cmap: str = "viridis") -> None:
    """The image with x and y in um (row 0, the lowest y, at the bottom), empty pixels light grey, a colour bar
    labelled with the unit, and the grid in the caption."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (x0, y0), (w, h) = image.grid.origin, image.grid.size
    extent = [x0 * 1e6, (x0 + w) * 1e6, y0 * 1e6, (y0 + h) * 1e6]
    colours = plt.get_cmap(cmap).copy()
    colours.set_bad("0.85")
    fig, ax = plt.subplots(figsize=(5.6, 4.8), dpi=120)
    shown = ax.imshow(np.ma.masked_invalid(image.mean), origin="lower", extent=extent, cmap=colours,
                      interpolation="nearest")
    ax.set_xlabel("x (µm)")
    ax.set_ylabel("y (µm)")
    ax.set_aspect("equal")
    nx, ny = image.grid.pixels
    dx, dy = image.grid.pixel_size
    ax.set_title("\n".join(textwrap.wrap(title or "scan image", 60)), fontsize=10)
    fig.text(0.5, 0.01, f"{nx} x {ny} pixels of {dx * 1e9:.0f} x {dy * 1e9:.0f} nm; "
             f"{100 * image.filled_fraction:.1f} % filled (grey: no sample)", ha="center", fontsize=8)
    bar = fig.colorbar(shown, ax=ax, fraction=0.046, pad=0.04)
    bar.set_label(f"detector ({unit})" if unit else "value")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.savefig(path)
    plt.close(fig)
