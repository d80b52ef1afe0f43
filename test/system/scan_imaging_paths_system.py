#!/usr/bin/python3
"""System test of images from a spiral PATH, of stage_client --save-image and of bad image requests
(test/system/scan_imaging_paths.test), the stack in lockstep with the simulator's detector over a 1 um grating.

The spiral: Archimedean, 10 um across (the "10 um" of a 10 x 10 um field: the disc inscribed in it, radius 5 um),
2 s, imaged on that field. What it can fill: a pixel of side p is filled for certain when the turn spacing d and the
step between samples are both below p (a turn then crosses the pixel's inscribed disc along a chord of at least
sqrt(p^2 - d^2), longer than a step). A spiral covers its disc with a path pi R^2 / d long. The samples alone allow
p > sqrt(pi R^2 Ts / T) = 44 nm (256 x 256 over 10 um is 39 nm: never in 2 s); the stage allows less: X integrates
above 2 Hz, and the amplifier's range caps its speed about 18 um at ~220 um/s (80 turns at 705 um/s, what 128 x 128
would need, is refused as 3.2 x too fast; 25 turns run, 26 are refused). 220 um/s x 2 s is ~440 um of path,
d >= ~180 nm: 22 turns (d = 227 nm) at
193 um/s (10 nm per sample) fill 40 x 40 pixels of 250 nm (chord >= 105 nm). Checked: every pixel whose centre lies
inside the covered disc less one pixel filled, nothing outside it, and the grating's pitch from the image within 1 %.

--save-image: stage_client on a small raster writes the trace and retrace images as 16-bit PNG and Gwyddion .gsf;
they read back with the image's size, pixel size (the .gsf header) and values (the .gsf's exactly, the PNG's within
its 16-bit quantisation) of the complete image the controller published for that goal.

Bad requests (0 pixels, more pixels than samples per line, an input that does not exist, an unknown binning): refused
with INVALID_GOAL before anything moves, the reason naming the field; the stage's reference stays where it was and no
state shows the goal active."""
import os
import shutil
import subprocess
import tempfile
import threading
import unittest

import numpy as np
import roslib.packages
import rospy
from PIL import Image
from xystage_msgs.msg import ScanImage, StageState, TrajectoryResult, Triggers

from xystage_bringup import goals
from xystage_bringup.action_client import TrajectoryClient, wait_wall
from xystage_bringup.image_messages import from_message
from xystage_bringup.imaging import grating_pitch, read_gsf, registration_shift
from xystage_bringup.report.image_cli import load_specimen

NS = "/xystage"
GOAL_TIMEOUT = 180.0
FIXTURE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fixtures", "detector_grating_y.yaml")
SIMULATOR = os.path.join(roslib.packages.get_pkg_dir("xystage_bringup"), "config", "simulator.yaml")
STAGE_CLIENT = roslib.packages.find_node("xystage_bringup", "stage_client")[0]
CENTRE, RADIUS, DURATION, TURNS, PIXELS = (18e-6, 18e-6), 5e-6, 2.0, 22, 40
FIELD_ORIGIN, FIELD_SIZE = (13e-6, 13e-6), (10e-6, 10e-6)
TRUE_PITCH = 1e-6
SPIRAL_PITCH_TOLERANCE = 0.01   # 1 % of the true pitch
# the small raster of --save-image
SAVE_RASTER = ["raster", "--fast", "y", "--line-rate", "20", "--lines", "16", "--origin-um", "14", "14",
               "--size-um", "3", "3", "--image", "detector", "--image-pixels", "16", "64"]


class ScanImagingPathsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("scan_imaging_paths_test", anonymous=True)
        cls.client = TrajectoryClient(NS + "/trajectory")
        cls.client.wait_for_server(90.0)
        cls.lock = threading.Lock()
        cls.states, cls.published = [], []
        rospy.Subscriber(NS + "/state", StageState, cls.on_state, queue_size=100)
        rospy.Subscriber(NS + "/controller/image/trace", ScanImage, cls.on_image, queue_size=100)
        rospy.Subscriber(NS + "/controller/image/retrace", ScanImage, cls.on_image, queue_size=100)
        cls.specimen = load_specimen([SIMULATOR, FIXTURE])
        cls.out = tempfile.mkdtemp(prefix="scan_imaging_paths_")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.out, ignore_errors=True)

    @classmethod
    def on_state(cls, state):
        with cls.lock:
            cls.states.append(state)

    @classmethod
    def on_image(cls, image):
        with cls.lock:
            cls.published.append(image)

    def test_a_spiral_fills_its_disc_and_images_the_grating_pitch(self):
        goal = goals.spiral(RADIUS, DURATION, TURNS, CENTRE, image_input="detector", image_pixels=(PIXELS, PIXELS),
                            image_origin=FIELD_ORIGIN, image_size=FIELD_SIZE)
        state, result = self.client.run(goal, GOAL_TIMEOUT)
        self.assertEqual(result.error_code, 0, result.error_string)
        self.assertEqual(len(result.images), 1)   # a PATH: the trace image only
        image = from_message(result.images[0])
        xs, ys = image.grid.centres()
        distance = np.hypot(xs[None, :] - CENTRE[0], ys[:, None] - CENTRE[1])
        pixel = image.grid.pixel_size[0]
        inside = distance <= RADIUS - pixel
        empty = inside & (image.counts == 0)
        pitch = grating_pitch(image.mean, image.grid.pixel_size[1], "y")
        registration = registration_shift(image.mean, self.specimen.render(image.grid), image.grid.pixel_size)[1]
        print(f"\nspiral {TURNS} turns, {DURATION:g} s, radius {RADIUS * 1e6:g} um on {PIXELS} x {PIXELS} pixels: "
              f"{inside.sum()} pixels inside the disc less one pixel, {empty.sum()} empty; filled "
              f"{100 * result.image_trace_filled:.1f} % of the field; samples per inside pixel "
              f"{image.counts[inside].min()} .. {image.counts[inside].max()} (median "
              f"{np.median(image.counts[inside]):.0f}); pitch {pitch * 1e9:.2f} nm; registration "
              f"{registration * 1e9:.2f} nm; range {result.image_range[0]:.3f} .. {result.image_range[1]:.3f} V")
        self.assertEqual(int(empty.sum()), 0, f"empty pixels inside the disc at {np.argwhere(empty)[:10]}")
        self.assertAlmostEqual(pitch, TRUE_PITCH, delta=SPIRAL_PITCH_TOLERANCE * TRUE_PITCH)
        # nothing outside the covered disc (plus the tracking error) was filled
        self.assertEqual(int((image.counts[distance > RADIUS + pixel] > 0).sum()), 0)

    def test_stage_client_saves_the_images_as_png_and_gsf_that_read_back(self):
        with self.lock:
            self.published.clear()
        done = subprocess.run([STAGE_CLIENT, *SAVE_RASTER, "--save-image", self.out, "--quiet"],
                              capture_output=True, text=True, timeout=GOAL_TIMEOUT)
        self.assertEqual(done.returncode, 0, done.stdout + done.stderr)
        self.assertIn("image of 'detector' by measured position: 16 x 64 pixels", done.stdout)
        # a staircase steps to the next line during each retrace: the first column has only part of a retrace
        self.assertRegex(done.stdout, r"image filled: trace 100\.0 %, retrace \d+\.\d %; range \S+ \.\. \S+ V; "
                                      r"trace-retrace shift -?\d+\.\d nm")
        self.assertTrue(wait_wall(lambda: len(self.complete_images()) == 2, 30.0), "no complete images published")
        for message in self.complete_images():
            part = "trace" if message.part == ScanImage.TRACE else "retrace"
            base = os.path.join(self.out, f"detector_measured_{part}")
            self.assertIn(f"wrote {base}.png", done.stdout)
            expected = from_message(message)
            filled = expected.counts > 0
            header, data = read_gsf(base + ".gsf")
            self.assertEqual((int(header["XRes"]), int(header["YRes"])), (16, 64))
            self.assertAlmostEqual(float(header["XReal"]) / 16, message.pixel_size[0], delta=1e-15)
            self.assertAlmostEqual(float(header["YReal"]) / 64, message.pixel_size[1], delta=1e-15)
            self.assertAlmostEqual(float(header["XOffset"]), message.origin[0], delta=1e-15)
            self.assertEqual((header["XYUnits"], header["ZUnits"]), ("m", "V"))
            np.testing.assert_array_equal(data[filled], expected.mean[filled].astype(np.float32))
            with Image.open(base + ".png") as png:
                pixels = np.array(png)[::-1].astype(float)   # the PNG's top row is the highest y
                lo, hi = float(png.text["value_min"]), float(png.text["value_max"])
                self.assertAlmostEqual(float(png.text["pixel_size_y_m"]), message.pixel_size[1], delta=1e-15)
            self.assertEqual(pixels.shape, (64, 16))
            step = (hi - lo) / 65534.0
            np.testing.assert_allclose(lo + (pixels[filled] - 1.0) * step, expected.mean[filled], atol=0.5 * step + 1e-7)

    def complete_images(self):
        with self.lock:
            return [m for m in self.published if m.complete]

    def test_bad_image_requests_are_refused_before_anything_moves_naming_the_field(self):
        def raster(**image):
            goal = goals.raster("y", 20.0, 8, [14e-6, 14e-6], [3e-6, 3e-6], image_input="detector",
                                image_pixels=(8, 64))
            for name, value in image.items():
                setattr(goal, name, value)
            return goal
        bad = {"0 pixels": (raster(image_pixels=[0, 64]), "image_pixels[0]"),
               "more pixels than trace samples": (raster(image_pixels=[8, 600]), "image_pixels[1]"),
               "no such input": (raster(image_input="photodiode"), "image_input 'photodiode'"),
               "unknown binning": (raster(image_binning=7), "image_binning"),
               "path pixels beyond its samples": (goals.path([], [18e-6] * 100, [18e-6] * 100, image_input="detector",
                                                            image_pixels=(16, 16), image_origin=FIELD_ORIGIN,
                                                            image_size=FIELD_SIZE), "image_pixels")}
        self.assertTrue(wait_wall(lambda: bool(self.states), 30.0), "no state")
        for name, (goal, field) in bad.items():
            with self.lock:
                before = self.states[-1]
                seen = len(self.states)
            state, result = self.client.run(goal, GOAL_TIMEOUT)
            print(f"{name}: {result.error_string}")
            self.assertEqual(result.error_code, TrajectoryResult.INVALID_GOAL, name)
            self.assertIn(field, result.error_string, name)
            self.assertEqual(result.trajectory_first_index, 0, name)
            self.assertEqual(len(result.images), 0, name)
            with self.lock:
                during = self.states[seen:]
                after = self.states[-1]
            self.assertEqual(list(after.reference), list(before.reference), name)
            self.assertFalse([s.sample_index for s in during if s.triggers & Triggers.GOAL_ACTIVE or s.active_goal],
                             name)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "scan_imaging_paths", ScanImagingPathsTest)
