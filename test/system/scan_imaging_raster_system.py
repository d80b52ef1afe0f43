#!/usr/bin/python3
"""System test of the controller's images (test/system/scan_imaging_raster.test): a 10 x 10 um, 256 x 256 image of
the simulator's 1 um grating, scanned Y-fast at 20 Hz lines (256 lines, FF+FB), asked of the controller with
measured-position binning and then, the same goal, with reference binning. From the RESULT's images, with the
imaging core's quality functions against the specimen rendered on the image's own grid: the pitch within 0.5 % of
the truth and the registration within 5 nm by measured position; reference binning printed beside it and worse.
The controller's images are also formed again from the recorded bag by stage_report's imaging (report/images.py, an
independent implementation): the same samples give the same counts and the same means within float32 rounding."""
import os
import time
import unittest

import numpy as np
import roslib.packages
import rospy

from xystage_bringup import goals
from xystage_bringup.action_client import TrajectoryClient
from xystage_bringup.bagfile import read_recording
from xystage_bringup.image_messages import from_message
from xystage_bringup.imaging import grating_pitch, registration_shift, trace_retrace_shift
from xystage_bringup.recording import close_recording, wait_for_recorder
from xystage_bringup.report.analysis import analyse
from xystage_bringup.report.image_cli import load_specimen
from xystage_bringup.report.images import goal_images
from sensor_msgs.msg import Image

NS = "/xystage"
GOAL_TIMEOUT = 180.0
ORIGIN, SIZE, LINES, LINE_RATE = [13e-6, 13e-6], [10e-6, 10e-6], 256, 20.0
FIXTURE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fixtures", "detector_grating_y.yaml")
SIMULATOR = os.path.join(roslib.packages.get_pkg_dir("xystage_bringup"), "config", "simulator.yaml")
TRUE_PITCH = 1e-6                 # m, the fixture's grating
PITCH_TOLERANCE = 0.005           # 0.5 % of the true pitch
REGISTRATION_TOLERANCE = 5e-9     # m
FLOAT32_TOLERANCE = 4e-7          # relative: a mean of float32-accumulated sums against one in float64


class ScanImagingRasterTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("scan_imaging_raster_test", anonymous=True)
        client = TrajectoryClient(NS + "/trajectory")
        client.wait_for_server(90.0)
        cls.bag = rospy.get_param(NS + "/recorder/bag")
        wait_for_recorder(NS + "/recorder", NS + "/samples", 60.0)
        cls.results = {}
        cls.viewer_images = []   # every bare image for rviz published during both goals
        rospy.Subscriber(NS + "/controller/image/trace/mean", Image, cls.viewer_images.append, queue_size=100)
        for binning in ("measured", "reference"):
            goal = goals.raster("y", LINE_RATE, LINES, ORIGIN, SIZE, mode="ff+fb", image_input="detector",
                                image_pixels=(256, 256), image_binning=binning)
            goal.label = f"imaging_raster_{binning}"
            cls.results[binning] = client.run(goal, GOAL_TIMEOUT)
        last = cls.results["reference"][1]
        close_recording(NS + "/recorder", cls.bag, last.window_last_index + 1, 180.0)
        cls.specimen = load_specimen([SIMULATOR, FIXTURE])
        cls.figures = {by: cls.quality(result) for by, (_, result) in cls.results.items()}
        print("\nbinning     pitch nm  (truth 1000)  registration nm  trace-retrace nm (result / core)  filled")
        for by, f in cls.figures.items():
            print(f"{by:10}  {f['pitch'] * 1e9:9.2f}  {'':12}  {f['registration'] * 1e9:15.2f}  "
                  f"{f['result_shift'] * 1e9:8.1f} / {f['core_shift'] * 1e9:8.1f}  {100 * f['filled']:6.1f} %")

    @classmethod
    def tearDownClass(cls):
        if os.path.exists(cls.bag) and not os.environ.get("XYSTAGE_KEEP_BAG"):
            os.remove(cls.bag)

    @classmethod
    def quality(cls, result):
        """Pitch, registration (along the grating vector, y) and trace-retrace shift of a result's images."""
        if result.error_code != 0 or len(result.images) != 2:
            return dict(pitch=np.nan, registration=np.nan, result_shift=np.nan, core_shift=np.nan, filled=np.nan)
        trace, retrace = (from_message(m) for m in result.images)
        truth = cls.specimen.render(trace.grid)
        dy = trace.grid.pixel_size[1]
        return dict(pitch=grating_pitch(trace.mean, dy, "y"),
                    registration=registration_shift(trace.mean, truth, trace.grid.pixel_size)[1],
                    result_shift=result.image_trace_retrace_shift,
                    core_shift=trace_retrace_shift(trace.mean, retrace.mean, trace.grid.pixel_size, "y"),
                    filled=result.image_trace_filled)

    def test_both_rasters_ran_and_returned_complete_256_by_256_images(self):
        for by, (state, result) in self.results.items():
            self.assertEqual(result.error_code, 0, f"{by}: {result.error_string}")
            self.assertEqual([(m.part, m.image.width, m.image.height, m.complete) for m in result.images],
                             [(0, 256, 256, True), (1, 256, 256, True)], by)
            self.assertEqual(result.images[0].binning, goals.IMAGE_BINNINGS[by])
            self.assertEqual(result.image_trace_filled, 1.0, by)   # 500 samples per trace over 256 pixels

    def test_measured_position_binning_meets_the_pitch_and_registration_bars(self):
        f = self.figures["measured"]
        self.assertAlmostEqual(f["pitch"], TRUE_PITCH, delta=PITCH_TOLERANCE * TRUE_PITCH)
        self.assertLess(abs(f["registration"]), REGISTRATION_TOLERANCE)

    def test_reference_binning_registers_worse_and_distorts_the_pitch(self):
        measured, reference = self.figures["measured"], self.figures["reference"]
        # by reference the image sits where the stage was told to be: the tracking lag shifts it along the fast axis
        self.assertGreater(abs(reference["registration"]), 3.0 * abs(measured["registration"]) + 5e-9)
        self.assertGreater(abs(reference["core_shift"]), 5.0 * abs(measured["core_shift"]) + 20e-9)
        # and the lag, larger where the line is fastest, stretches the grating: its pitch is off by more
        self.assertGreater(abs(reference["pitch"] - TRUE_PITCH), 3.0 * abs(measured["pitch"] - TRUE_PITCH))

    def test_the_bare_image_for_rviz_is_the_trace_seen_from_above(self):
        # published while each scan built (frames with empty pixels) and once complete: each goal's complete trace,
        # its rows in an image viewer's order (the top row is the highest y)
        time.sleep(1.0)   # wall time (loop time pauses when idle): the last frames travel beside the result
        frames = [m for m in self.viewer_images if (m.encoding, m.width, m.height) == ("32FC1", 256, 256)]
        self.assertEqual(len(frames), len(self.viewer_images), "a frame of another size or encoding")
        shown = [np.frombuffer(m.data, np.float32).reshape(256, 256) for m in frames]
        self.assertTrue(any(np.isnan(s).any() for s in shown), "no frame while the scan was building")
        for by, (_, result) in self.results.items():
            trace = np.flipud(from_message(result.images[0]).mean.astype(np.float32))
            self.assertTrue(any(np.array_equal(s, trace, equal_nan=True) for s in shown),
                            f"{by}: no frame equals the result's trace, rows from the highest y")
            self.assertFalse(any(np.array_equal(s, trace[::-1], equal_nan=True) for s in shown), by)

    def test_the_result_trace_retrace_shift_agrees_with_the_imaging_core(self):
        for by, f in self.figures.items():
            # the controller's figure is a median over lines, the core's one 2-D correlation: a pixel apart at most
            self.assertAlmostEqual(f["result_shift"], f["core_shift"], delta=SIZE[1] / 256, msg=by)

    def test_the_controller_images_are_the_ones_formed_from_the_bag(self):
        recording = read_recording(self.bag)
        analyses = [a for a in analyse(recording) if a.label.startswith("imaging_raster_")]
        self.assertEqual([a.label for a in analyses], ["imaging_raster_measured", "imaging_raster_reference"])
        for analysis in analyses:
            by = analysis.label.rsplit("_", 1)[1]
            result = self.results[by][1]
            from_bag = goal_images(0, analysis, "detector").images[by]
            for message, part in zip(result.images, ("trace", "retrace")):
                live, offline = from_message(message), from_bag[part]
                self.assertEqual(live.grid, offline.grid)
                np.testing.assert_array_equal(live.counts, offline.counts, err_msg=f"{by} {part}")
                filled = live.counts > 0
                np.testing.assert_allclose(live.mean[filled], offline.mean[filled], rtol=FLOAT32_TOLERANCE,
                                           atol=1e-7, err_msg=f"{by} {part}")
            # image_samples counts the scan's samples that fell in a pixel of either image: of those offered (first
            # trace to the end of the last retrace), not the turnarounds' overshoot beyond the rectangle
            offered = np.count_nonzero((analysis.move.index >= result.line_first_index[0])
                                       & (analysis.move.index <= result.window_last_index))
            binned = int(sum(from_bag[p].counts.sum() for p in from_bag))
            print(f"{by}: {result.image_samples} samples offered, {offered} in the bag's scan, {binned} in pixels")
            self.assertEqual(int(result.image_samples), binned)
            self.assertLessEqual(binned, offered)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "scan_imaging_raster", ScanImagingRasterTest)
