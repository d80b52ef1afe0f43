"""Image files: a Gwyddion simple field (.gsf: 32-bit floats, pixel size and units in its header, opened directly by
Gwyddion and AFM tools) and a 16-bit grey PNG (its value range in text chunks).
Row order: the GSF's first row is the grid's row 0 (the lowest y), so that Gwyddion's coordinates are the stage's
(Gwyddion draws y downwards); the PNG's top row is the highest y, as an image viewer shows the stage from above."""
import struct
from typing import Dict, Tuple

import numpy as np

from .binning import ScanImage

GSF_MAGIC = b"Gwyddion Simple Field 1.0\n"


def write_gsf(path: str, image: ScanImage, z_unit: str = "V", title: str = "", empty_value: float = None) -> None:
    """Empty pixels are written as `empty_value` (default: the mean of the filled pixels), since GSF readers need a
    number in every pixel; the count map says which they are (write it as a second field if needed)."""
    mean = np.asarray(image.mean, dtype=float)
    filled = np.isfinite(mean)
    if empty_value is None:
        empty_value = float(mean[filled].mean()) if filled.any() else 0.0
    data = np.where(filled, mean, empty_value).astype("<f4")
    ny, nx = data.shape
    header = {
        "XRes": str(nx), "YRes": str(ny),
        "XReal": repr(float(image.grid.size[0])), "YReal": repr(float(image.grid.size[1])),
        "XOffset": repr(float(image.grid.origin[0])), "YOffset": repr(float(image.grid.origin[1])),
        "XYUnits": "m", "ZUnits": z_unit,
    }
    if title:
        header["Title"] = title.replace("\n", " ")
    text = GSF_MAGIC + "".join(f"{k} = {v}\n" for k, v in header.items()).encode("utf-8")
    text += b"\0" * (4 - len(text) % 4)  # one to four NULs: the data start on a multiple of 4
    with open(path, "wb") as f:
        f.write(text)
        f.write(data.tobytes())


def read_gsf(path: str) -> Tuple[Dict[str, str], np.ndarray]:
    """(header fields, [YRes, XRes] float32 data)."""
    with open(path, "rb") as f:
        blob = f.read()
    if not blob.startswith(GSF_MAGIC):
        raise ValueError(f"{path}: not a Gwyddion simple field (no magic line)")
    end = blob.index(b"\0")
    header = {}
    for line in blob[len(GSF_MAGIC):end].decode("utf-8").splitlines():
        if "=" in line:
            key, value = line.split("=", 1)
            header[key.strip()] = value.strip()
    start = (end // 4 + 1) * 4  # one to four NULs after the header
    nx, ny = int(header["XRes"]), int(header["YRes"])
    data = np.frombuffer(blob[start:start + 4 * nx * ny], dtype="<f4")
    if data.size != nx * ny:
        raise ValueError(f"{path}: {data.size} values, the header says {nx} x {ny}")
    return header, data.reshape(ny, nx)


def write_png16(path: str, image: ScanImage, value_range: Tuple[float, float] = None, unit: str = "V") -> None:
    """Filled pixels scaled from value_range (default: the image's own) onto 1..65535; empty pixels 0."""
    from PIL import Image
    from PIL.PngImagePlugin import PngInfo
    lo, hi = value_range if value_range is not None else image.value_range
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ValueError("the image has no filled pixel to scale")
    span = hi - lo if hi > lo else 1.0
    mean = np.asarray(image.mean, dtype=float)
    filled = np.isfinite(mean)
    scaled = np.clip(np.round(1.0 + (np.where(filled, mean, lo) - lo) / span * 65534.0), 1, 65535)
    pixels = np.where(filled, scaled, 0).astype(np.uint16)[::-1]
    info = PngInfo()
    for key, value in (("value_min", lo), ("value_max", hi), ("unit", unit),
                       ("pixel_size_x_m", image.grid.pixel_size[0]), ("pixel_size_y_m", image.grid.pixel_size[1]),
                       ("origin_x_m", image.grid.origin[0]), ("origin_y_m", image.grid.origin[1])):
        info.add_text(key, str(value))
    Image.fromarray(pixels).save(path, pnginfo=info)
