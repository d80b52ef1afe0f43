"""xystage_msgs/ScanImage to the imaging core's ScanImage, and a result's images to files (16-bit PNG and Gwyddion
.gsf). Reads the messages' fields only (no ROS calls), so it is tested on messages built in the test."""
import os
from typing import List, Tuple

import numpy as np

from xystage_bringup.imaging import PixelGrid, ScanImage, write_gsf, write_png16

PARTS = {0: "trace", 1: "retrace"}         # ScanImage.TRACE, RETRACE
BINNINGS = {0: "measured", 1: "reference"}  # ScanImage.BINNING_MEASURED, BINNING_REFERENCE
_ENCODINGS = {"32FC1": "f4", "32SC1": "i4"}


def _pixels(image, encoding: str) -> np.ndarray:
    """[height, width] array of a sensor_msgs/Image of `encoding` (rows as sent: row 0 = the lowest y)."""
    if image.encoding != encoding:
        raise ValueError(f"expected a {encoding} image, got {image.encoding!r}")
    dtype = np.dtype((">" if image.is_bigendian else "<") + _ENCODINGS[encoding])
    row_bytes = image.width * dtype.itemsize
    if image.step < row_bytes or len(image.data) < image.step * image.height:
        raise ValueError(f"a {image.width} x {image.height} {encoding} image needs {image.step} x {image.height} "
                         f"bytes (step >= {row_bytes}), got {len(image.data)}")
    raw = np.frombuffer(bytes(image.data), dtype=np.uint8)[: image.step * image.height].reshape(image.height, image.step)
    return raw[:, :row_bytes].copy().view(dtype).reshape(image.height, image.width)


def from_message(message) -> ScanImage:
    """The core's ScanImage of a xystage_msgs/ScanImage: means (NaN where empty), counts, and its grid from the
    message's origin and pixel size (m)."""
    width, height = message.image.width, message.image.height
    if (message.counts.width, message.counts.height) != (width, height):
        raise ValueError(f"counts {message.counts.width} x {message.counts.height} and image {width} x {height} "
                         "differ")
    grid = PixelGrid((float(message.origin[0]), float(message.origin[1])),
                     (float(message.pixel_size[0]) * width, float(message.pixel_size[1]) * height), (width, height))
    mean = _pixels(message.image, "32FC1").astype(float)
    counts = _pixels(message.counts, "32SC1").astype(np.int64)
    return ScanImage(grid, np.where(counts > 0, mean, np.nan), counts)


def image_name(message) -> str:
    """"<input>_<binning>_<part>", e.g. detector_measured_trace."""
    name = "".join(c if c.isalnum() or c in "-_" else "_" for c in message.input_name) or "input"
    return f"{name}_{BINNINGS.get(message.binning, message.binning)}_{PARTS.get(message.part, message.part)}"


def save_images(messages, directory: str, stem: str = "") -> List[Tuple[str, str]]:
    """Each image with a filled pixel as DIR/[stem_]<input>_<binning>_<part>.png and .gsf; [(png, gsf)] written."""
    os.makedirs(directory, exist_ok=True)
    written = []
    for message in messages:
        image = from_message(message)
        if image.filled_fraction == 0:
            continue
        unit = message.input_unit or "V"
        base = os.path.join(directory, (stem + "_" if stem else "") + image_name(message))
        write_png16(base + ".png", image, unit=unit)
        part = PARTS.get(message.part, "image")
        write_gsf(base + ".gsf", image, z_unit=unit,
                  title=f"{message.input_name} {part}, by {BINNINGS.get(message.binning, '?')} position")
        written.append((base + ".png", base + ".gsf"))
    return written
