#!/usr/bin/python3
"""Unit test of the client's imaging side without a stack (tests/image_goals.test): the spiral goal's samples (from
the centre, constant linear speed, the turn spacing, the capped rotation), the image fields of raster/path goals and
of stage_client's options, xystage_msgs/ScanImage to the imaging core's image, and --save-image's files read back."""
import math
import os
import shlex
import shutil
import subprocess
import tempfile
import unittest

import numpy as np
import roslib.packages
from PIL import Image
from sensor_msgs.msg import Image as ImageMessage
from xystage_msgs.msg import ScanImage as ScanImageMessage
from xystage_msgs.msg import TrajectoryGoal, TrajectoryResult

from xystage_bringup import client_args, client_goals, goals
from xystage_bringup.action_client import format_result
from xystage_bringup.image_messages import from_message, save_images
from xystage_bringup.image_plot import read_image
from xystage_bringup.imaging import read_gsf

TS = goals.SAMPLE_PERIOD
CENTRE = (18e-6, 17e-6)
PLOT_SCAN_IMAGE = roslib.packages.find_node("xystage_bringup", "plot_scan_image")[0]
POSITION_TOLERANCE = 1e-12   # m: the spiral's first and last points are computed, not integrated


def spiral(radius=5e-6, duration=2.0, turns=80, rate=goals.MAX_TURN_RATE):
    xs, ys = goals.spiral_samples(radius, duration, turns, CENTRE, rate)
    return np.array(xs) - CENTRE[0], np.array(ys) - CENTRE[1]


class SpiralTest(unittest.TestCase):
    def test_it_starts_at_the_centre_and_ends_on_the_outer_radius_after_its_duration(self):
        x, y = spiral()
        self.assertEqual(x.size, int(round(2.0 / TS)) + 1)
        self.assertLess(math.hypot(x[0], y[0]), POSITION_TOLERANCE)
        self.assertAlmostEqual(math.hypot(x[-1], y[-1]), 5e-6, delta=POSITION_TOLERANCE)

    def test_outside_the_capped_centre_every_sample_covers_the_same_length(self):
        # Given a spiral whose rotation is capped at 100 turns/s, When the steps outside that radius are measured,
        # Then they are equal (constant linear speed) and the inner ones are shorter.
        x, y = spiral()
        r = np.hypot(x, y)[1:]
        step = np.hypot(np.diff(x), np.diff(y))
        brake = r > 5e-6 - 2 * 5e-6 / 80   # the last turn slows to the starting speed (and the one before it)
        outer = step[(r > 2e-6) & ~brake]
        self.assertLess((outer.max() - outer.min()) / np.median(outer), 1e-3)
        self.assertLess(step[r < 0.5e-6].max(), 0.6 * np.median(outer))
        # Closed form (r = a theta, arc from r1 to r2 ~ (r2^2 - r1^2) / (2 a)): inside r0 = v / w it turns at w, for
        # r0 / (a w); then out to R - d at v; the last turn (2 pi R long) with v^2 falling along a raised cosine to
        # a w. All within T: the v that makes them T, by bisection.
        a, w, big_r, big_t = 5e-6 / (2 * math.pi * 80), 2 * math.pi * goals.MAX_TURN_RATE, 5e-6, 2.0
        u = (np.arange(20000) + 0.5) / 20000

        def total_time(v):
            r0, brake_start = v / w, big_r - 5e-6 / 80
            brake = np.mean(1.0 / np.sqrt((a * w) ** 2 + (v ** 2 - (a * w) ** 2) * 0.5 * (1 + np.cos(np.pi * u))))
            return r0 / (a * w) + (brake_start ** 2 - r0 ** 2) / (2 * a * v) + 2 * math.pi * big_r * brake
        lo, hi = 1e-4, 1e-2
        for _ in range(60):
            lo, hi = ((lo + hi) / 2, hi) if total_time((lo + hi) / 2) > big_t else (lo, (lo + hi) / 2)
        speed = (lo + hi) / 2
        self.assertAlmostEqual(np.median(outer) / TS, speed, delta=5e-3 * speed)
        # it ends at the speed it started with (a w at the centre), not with a stop from full speed
        self.assertAlmostEqual(step[-1] / TS, a * w, delta=0.05 * a * w)
        self.assertAlmostEqual(step[0] / TS, a * w, delta=0.05 * a * w)

    def test_successive_turns_are_the_turn_spacing_apart_and_the_rotation_never_exceeds_its_cap(self):
        x, y = spiral(turns=40, rate=50.0)
        angle = np.unwrap(np.arctan2(y, x))
        r = np.hypot(x, y)
        # the radius grows by radius / turns per turn of angle (r = a theta)
        moving = r > 1e-7
        slope = np.polyfit(angle[moving], r[moving], 1)[0] * 2 * math.pi
        self.assertAlmostEqual(slope, 5e-6 / 40, delta=1e-3 * 5e-6 / 40)
        turn_rate = np.diff(angle) / TS / (2 * math.pi)
        self.assertLessEqual(turn_rate.max(), 50.0 * (1 + 1e-3))
        self.assertGreater(turn_rate.max(), 50.0 * (1 - 1e-2))   # the cap is used near the centre

    def test_impossible_spirals_are_refused_naming_the_argument(self):
        for kwargs, word in ((dict(radius=0.0), "radius"), (dict(duration=-1.0), "duration"),
                             (dict(turns=float("nan")), "turns"), (dict(turns=300, rate=100.0), "max_turn_rate")):
            with self.assertRaisesRegex(ValueError, word):
                spiral(**kwargs)

    def test_the_spiral_goal_is_a_path_of_samples_at_ts_with_its_image_request(self):
        goal = goals.spiral(5e-6, 1.0, 40, CENTRE, image_input="detector", image_pixels=(64, 64))
        self.assertEqual(goal.type, TrajectoryGoal.PATH)
        self.assertEqual(goal.axes, TrajectoryGoal.AXIS_XY)
        self.assertEqual(list(goal.path_time), [])
        self.assertEqual(len(goal.path_x), len(goal.path_y))
        self.assertAlmostEqual(goals.nominal_duration(goal), 1.0, delta=2 * TS)
        self.assertEqual((goal.image_input, list(goal.image_pixels)), ("detector", [64, 64]))


class ImageFieldsTest(unittest.TestCase):
    def test_raster_image_fields_and_their_defaults(self):
        plain = goals.raster("y", 20.0, 64, (13e-6, 13e-6), (10e-6, 10e-6))
        self.assertEqual((plain.image_input, list(plain.image_pixels)), ("", [0, 0]))
        goal = goals.raster("y", 20.0, 64, (13e-6, 13e-6), (10e-6, 10e-6), image_input="detector",
                            image_binning="reference", image_origin=(12e-6, 13e-6), image_size=(11e-6, 10e-6))
        self.assertEqual(list(goal.image_pixels), [64, 256])   # 256 along the fast axis (y), one row per line
        self.assertEqual(goal.image_binning, TrajectoryGoal.IMAGE_BINNING_REFERENCE)
        self.assertEqual(list(goal.image_origin), [12e-6, 13e-6])
        self.assertEqual(list(goal.image_size), [11e-6, 10e-6])
        self.assertEqual(list(goals.path([], [1e-6], [1e-6], image_input="d").image_pixels), [128, 128])

    def test_an_unknown_binning_name_is_refused(self):
        with self.assertRaisesRegex(ValueError, "binning"):
            goals.raster("y", 20.0, 4, (13e-6, 13e-6), (1e-6, 1e-6), image_input="detector", image_binning="nearest")

    def parse(self, line):
        parser = client_args.build_parser()
        args = parser.parse_args(shlex.split(line))
        client_args.resolve_lengths(args)
        return client_goals.make_goal(args, parser)

    def test_stage_client_image_options_fill_the_goal_in_si(self):
        goal = self.parse("raster --fast y --line-rate 20 --lines 16 --origin-um 13 13 --size-um 10 10 --image detector "
                          "--image-pixels 32 16 --image-binning reference --image-origin-um 13 12 --image-size-nm 10000 "
                          "11000")
        self.assertEqual((goal.image_input, list(goal.image_pixels), goal.image_binning), ("detector", [32, 16], 1))
        np.testing.assert_allclose(goal.image_origin, [13e-6, 12e-6], rtol=1e-12)
        np.testing.assert_allclose(goal.image_size, [10e-6, 11e-6], rtol=1e-12)
        goal = self.parse("spiral --radius-um 5 --duration 0.5 --turns 20 --centre-um 18 18 --image detector")
        self.assertEqual((goal.type, list(goal.image_pixels)), (TrajectoryGoal.PATH, [128, 128]))

    def test_image_options_without_image_or_with_zero_pixels_are_usage_errors(self):
        for line in ("raster --fast y --line-rate 20 --lines 4 --origin-um 13 13 --size-um 1 1 --image-pixels 4 4",
                     "raster --fast y --line-rate 20 --lines 4 --origin-um 13 13 --size-um 1 1 --image d "
                     "--image-pixels 0 4",
                     "spiral --radius-um 5 --duration 1 --turns 200 --image d"):
            with self.assertRaises(SystemExit, msg=line):
                self.parse(line)


def scan_image_message(mean, counts, origin=(13e-6, 12e-6), pixel=(40e-9, 50e-9), big_endian=False, pad=0, part=0):
    """A ScanImage as the controller sends it: 32FC1 means (NaN empty) and 32SC1 counts, row 0 the lowest y."""
    def image(values, encoding, dtype):
        m = ImageMessage()
        m.height, m.width = values.shape
        m.encoding, m.is_bigendian = encoding, int(big_endian)
        raw = values.astype((">" if big_endian else "<") + dtype)
        m.step = raw.shape[1] * 4 + pad
        rows = [r.tobytes() + b"\0" * pad for r in raw]
        m.data = b"".join(rows)
        return m
    msg = ScanImageMessage()
    msg.part, msg.binning, msg.input_name, msg.input_unit = part, 0, "detector", "V"
    msg.origin, msg.pixel_size = list(origin), list(pixel)
    msg.image = image(np.asarray(mean), "32FC1", "f4")
    msg.counts = image(np.asarray(counts), "32SC1", "i4")
    return msg


class ScanImageMessageTest(unittest.TestCase):
    def setUp(self):
        rng = np.random.default_rng(7)
        self.counts = rng.integers(0, 4, size=(5, 7))
        self.mean = np.where(self.counts > 0, rng.uniform(0.1, 0.9, size=(5, 7)), np.nan).astype(np.float32)
        self.out = tempfile.mkdtemp(prefix="image_goals_")

    def tearDown(self):
        shutil.rmtree(self.out, ignore_errors=True)

    def test_the_message_becomes_the_core_image_row_for_row(self):
        for big_endian, pad in ((False, 0), (True, 8)):
            image = from_message(scan_image_message(self.mean, self.counts, big_endian=big_endian, pad=pad))
            self.assertEqual(image.grid.pixels, (7, 5))
            np.testing.assert_allclose(image.grid.pixel_size, (40e-9, 50e-9), rtol=1e-12)
            np.testing.assert_allclose(image.grid.origin, (13e-6, 12e-6), rtol=1e-12)
            np.testing.assert_array_equal(image.counts, self.counts)
            np.testing.assert_array_equal(np.isnan(image.mean), self.counts == 0)
            np.testing.assert_array_equal(image.mean[self.counts > 0], self.mean[self.counts > 0])

    def test_inconsistent_messages_are_refused(self):
        bad = scan_image_message(self.mean, self.counts)
        bad.counts.width = 6
        with self.assertRaisesRegex(ValueError, "counts"):
            from_message(bad)
        short = scan_image_message(self.mean, self.counts)
        short.image.data = short.image.data[:-4]
        with self.assertRaisesRegex(ValueError, "bytes"):
            from_message(short)

    def test_saved_files_read_back_with_their_pixel_size_and_values(self):
        (png, gsf), = save_images([scan_image_message(self.mean, self.counts)], self.out, "scan")
        self.assertTrue(png.endswith("scan_detector_measured_trace.png"), png)
        header, data = read_gsf(gsf)
        self.assertEqual((int(header["XRes"]), int(header["YRes"])), (7, 5))
        self.assertAlmostEqual(float(header["XReal"]) / 7, 40e-9, delta=1e-18)
        self.assertAlmostEqual(float(header["YReal"]) / 5, 50e-9, delta=1e-18)
        self.assertEqual((header["XYUnits"], header["ZUnits"]), ("m", "V"))
        filled = self.counts > 0
        np.testing.assert_array_equal(data[filled], self.mean[filled])   # float32 in, float32 out
        with Image.open(png) as picture:
            pixels = np.array(picture)[::-1]   # the PNG's top row is the highest y
            lo, hi = float(picture.text["value_min"]), float(picture.text["value_max"])
        self.assertEqual(pixels.shape, (5, 7))
        self.assertTrue(np.all(pixels[~filled] == 0))
        values = lo + (pixels[filled].astype(float) - 1.0) / 65534.0 * (hi - lo)
        np.testing.assert_allclose(values, self.mean[filled], atol=0.5 * (hi - lo) / 65534.0 + 1e-7)

    def test_plot_scan_image_reads_the_png_back_with_its_empty_pixels_and_draws_it(self):
        (png, gsf), = save_images([scan_image_message(self.mean, self.counts)], self.out)
        image, unit = read_image(png)
        self.assertEqual((image.grid.pixels, unit), ((7, 5), "V"))
        np.testing.assert_allclose(image.grid.pixel_size, (40e-9, 50e-9), rtol=1e-9)
        filled = self.counts > 0
        np.testing.assert_array_equal(np.isnan(image.mean), ~filled)
        lo, hi = np.nanmin(self.mean), np.nanmax(self.mean)
        np.testing.assert_allclose(image.mean[filled], self.mean[filled], atol=0.5 * (hi - lo) / 65534 + 1e-7)
        from_gsf, _ = read_image(gsf)
        np.testing.assert_array_equal(from_gsf.mean[filled], self.mean[filled])
        figure = os.path.join(self.out, "figure.png")
        done = subprocess.run([PLOT_SCAN_IMAGE, png, "--out", figure, "--title", "test"], capture_output=True,
                              text=True, timeout=60)
        self.assertEqual(done.returncode, 0, done.stderr)
        with Image.open(figure) as drawn:
            self.assertGreater(drawn.size[0], 300)
        done = subprocess.run([PLOT_SCAN_IMAGE, os.path.join(self.out, "missing.png")], capture_output=True, text=True)
        self.assertEqual(done.returncode, 2)
        self.assertIn("missing.png", done.stderr)

    def test_an_empty_image_writes_no_file(self):
        empty = scan_image_message(np.full((2, 2), np.nan), np.zeros((2, 2), dtype=int))
        self.assertEqual(save_images([empty], self.out), [])

    def test_the_result_prints_the_image_figures_in_display_units(self):
        result = TrajectoryResult()
        result.sample_count, result.window_last_index = 10, 9
        result.images = [scan_image_message(self.mean, self.counts), scan_image_message(self.mean, self.counts, part=1)]
        result.image_trace_filled, result.image_retrace_filled = 0.75, 0.5
        result.image_range = [0.1, 0.9]
        result.image_trace_retrace_shift = 2.5e-9
        result.image_samples = 1234
        text = format_result(3, result)
        self.assertIn("image of 'detector' by measured position: 7 x 5 pixels of 40.0 x 50.0 nm", text)
        self.assertIn("trace 75.0 %, retrace 50.0 %; range 0.1 .. 0.9 V; trace-retrace shift 2.5 nm", text)
        result.image_retrace_filled = result.image_trace_retrace_shift = float("nan")
        self.assertNotIn("retrace", format_result(3, result))


if __name__ == "__main__":
    import rosunit
    rosunit.unitrun("xystage_bringup", "image_goals", "__main__")
