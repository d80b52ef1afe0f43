#!/usr/bin/python3
"""Tests of the imaging core (xystage_bringup.imaging) on synthetic Y-fast raster scans of a known grating, with the
arithmetic done here: the pitch from the image against the specimen's, the registration against the specimen
rendered on the same grid, the trace-retrace shift of a lagging scan binned by reference (twice the lag) and by
measured position (none), and the files read back byte for byte."""
import os
import struct
import sys
import tempfile
import unittest
from types import SimpleNamespace

import numpy as np

from xystage_bringup.imaging import (PixelGrid, Specimen, bin_samples, grating_pitch, read_gsf, registration_shift,
                                     trace_retrace_shift, write_gsf, write_png16)
from xystage_bringup.imaging.binning import scan_images

TS = 5e-5


def y_fast_raster(lines=128, rate=20.0, size=10e-6, origin=(13e-6, 13e-6), lag=30e-9, seed=3):
    """Samples of a triangle raster (trace then retrace per line, the slow X axis a staircase), the stage lagging
    its reference by `lag` m against the direction of motion, sensor noise 1 nm; the detector reads the specimen at
    the true position plus noise."""
    per_line = int(round(1.0 / rate / TS))
    t = np.arange(lines * per_line) * TS
    phase = np.mod(t * rate, 1.0)
    fast = np.where(phase < 0.5, 2.0 * phase, 2.0 - 2.0 * phase) * size
    slow = (np.floor(t * rate) + 0.5) / lines * size
    ref_x, ref_y = origin[0] + slow, origin[1] + fast
    direction = np.where(phase < 0.5, 1.0, -1.0)
    true_x, true_y = ref_x, ref_y - lag * direction
    rng = np.random.default_rng(seed)
    samples = SimpleNamespace(index=np.arange(t.size) + 1000, reference_x=ref_x, reference_y=ref_y,
                              position_x=true_x + rng.normal(0, 1e-9, t.size),
                              position_y=true_y + rng.normal(0, 1e-9, t.size))
    specimen = Specimen("grating", pitch=1e-6, duty=0.5, angle=np.pi / 2, contrast=1.0)
    values = specimen.value(true_x, true_y) + rng.normal(0, 0.02, t.size)
    firsts = [1000 + k * per_line for k in range(lines)]
    retraces = [f + per_line // 2 for f in firsts]
    grid = PixelGrid(origin, (size, size), (lines, lines))
    return samples, values, firsts, retraces, grid, specimen


class BinningTest(unittest.TestCase):
    def test_each_pixel_is_the_mean_of_its_samples_and_empty_pixels_are_nan(self):
        grid = PixelGrid((0.0, 0.0), (4e-6, 2e-6), (4, 2))  # 1 um pixels
        x = np.array([0.5e-6, 0.6e-6, 3.5e-6, 9e-6, np.nan])
        y = np.array([0.5e-6, 0.2e-6, 1.5e-6, 0.5e-6, 0.5e-6])
        image = bin_samples(grid, x, y, np.array([1.0, 3.0, 7.0, 100.0, 100.0]))
        self.assertEqual(image.counts[0, 0], 2)
        self.assertAlmostEqual(image.mean[0, 0], 2.0)
        self.assertAlmostEqual(image.mean[1, 3], 7.0)
        self.assertEqual(int(image.counts.sum()), 3)  # outside and NaN left out
        self.assertTrue(np.isnan(image.mean[0, 1]))
        self.assertAlmostEqual(image.filled_fraction, 2 / 8)

    def test_bad_grids_are_refused_with_the_reason(self):
        with self.assertRaisesRegex(ValueError, "positive"):
            PixelGrid((0.0, 0.0), (-1e-6, 1e-6), (4, 4))
        with self.assertRaisesRegex(ValueError, "pixels"):
            PixelGrid((0.0, 0.0), (1e-6, 1e-6), (0, 4))
        with self.assertRaisesRegex(ValueError, "binning"):
            scan_images(PixelGrid((0, 0), (1e-6, 1e-6), (2, 2)), None, None, [], [], by="commanded")


class QualityTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.samples, cls.values, cls.firsts, cls.retraces, cls.grid, cls.specimen = y_fast_raster()
        cls.truth = cls.specimen.render(cls.grid)
        cls.measured = scan_images(cls.grid, cls.samples, cls.values, cls.firsts, cls.retraces, "measured")
        cls.reference = scan_images(cls.grid, cls.samples, cls.values, cls.firsts, cls.retraces, "reference")

    def test_pitch_from_the_image_is_the_specimens(self):
        pitch = grating_pitch(self.measured["trace"].mean, self.grid.pixel_size[1], axis="y")
        self.assertAlmostEqual(pitch / 1e-6, 1.0, delta=1e-3)

    def test_a_rendered_grating_shifted_by_a_known_amount_registers_at_that_shift(self):
        shifted = Specimen("grating", pitch=1e-6, angle=np.pi / 2, contrast=1.0)
        grid = PixelGrid((13e-6 + 0.0, 13e-6 - 17e-9), self.grid.size, self.grid.pixels)  # content moves +17 nm
        dx, dy = registration_shift(shifted.render(grid), self.truth, self.grid.pixel_size)
        self.assertTrue(np.isnan(dx), "no registration along the grating's lines")
        self.assertAlmostEqual(dy * 1e9, 17.0, delta=1.5)

    def test_measured_position_binning_registers_the_image_on_the_specimen(self):
        _, dy = registration_shift(self.measured["trace"].mean, self.truth, self.grid.pixel_size)
        self.assertLess(abs(dy), 3e-9)
        shift = trace_retrace_shift(self.measured["trace"].mean, self.measured["retrace"].mean,
                                    self.grid.pixel_size, fast_axis="y")
        self.assertLess(abs(shift), 3e-9)

    def test_reference_binning_shows_the_lag_and_twice_it_between_trace_and_retrace(self):
        _, dy = registration_shift(self.reference["trace"].mean, self.truth, self.grid.pixel_size)
        self.assertAlmostEqual(dy * 1e9, 30.0, delta=3.0)  # the trace lags: features appear 30 nm further on
        shift = trace_retrace_shift(self.reference["trace"].mean, self.reference["retrace"].mean,
                                    self.grid.pixel_size, fast_axis="y")
        self.assertAlmostEqual(shift * 1e9, -60.0, delta=4.0)


class FilesTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="imaging_test_")
        grid = PixelGrid((1e-6, 2e-6), (3e-6, 2e-6), (3, 2))
        self.image = bin_samples(grid, np.array([1.5e-6, 3.5e-6, 2.5e-6]), np.array([2.5e-6, 3.5e-6, 3.5e-6]),
                                 np.array([0.25, 1.0, 0.5]))

    def test_gsf_header_and_data_read_back(self):
        path = os.path.join(self.dir, "scan.gsf")
        write_gsf(path, self.image, z_unit="V", title="detector")
        with open(path, "rb") as f:
            blob = f.read()
        self.assertTrue(blob.startswith(b"Gwyddion Simple Field 1.0\n"))
        header_end = blob.index(b"\0")
        data_start = len(blob) - 4 * 6
        self.assertEqual(data_start % 4, 0)
        self.assertTrue(1 <= data_start - header_end <= 4 and set(blob[header_end:data_start]) == {0})
        self.assertEqual(struct.unpack("<f", blob[data_start:data_start + 4])[0], 0.25)  # row 0 = lowest y
        header, data = read_gsf(path)
        self.assertEqual((header["XRes"], header["YRes"], header["XYUnits"], header["ZUnits"]), ("3", "2", "m", "V"))
        self.assertAlmostEqual(float(header["XReal"]), 3e-6)
        self.assertAlmostEqual(float(header["YOffset"]), 2e-6)
        self.assertAlmostEqual(float(data[1, 2]), 1.0)
        self.assertAlmostEqual(float(data[0, 1]), (0.25 + 1.0 + 0.5) / 3, places=6)  # empty: the filled mean

    def test_png_is_16_bit_with_empty_pixels_zero_and_the_range_in_its_text(self):
        from PIL import Image
        path = os.path.join(self.dir, "scan.png")
        write_png16(path, self.image)
        with open(path, "rb") as f:
            ihdr = f.read(33)
        self.assertEqual((ihdr[24], ihdr[25]), (16, 0))  # bit depth 16, colour type grey
        png = Image.open(path)
        pixels = np.array(png)
        self.assertEqual(pixels.shape, (2, 3))
        self.assertEqual(int(pixels[1, 0]), 1)      # lowest y at the bottom: 0.25 = the minimum
        self.assertEqual(int(pixels[0, 2]), 65535)  # 1.0 = the maximum
        self.assertEqual(int(pixels[1, 1]), 0)      # empty
        self.assertEqual(float(png.text["value_max"]), 1.0)


if __name__ == "__main__":
    import rosunit
    rosunit.unitrun("xystage_bringup", "imaging_core", "__main__")
