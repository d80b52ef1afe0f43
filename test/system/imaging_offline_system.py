#!/usr/bin/python3
"""System test of imaging from a bag (test/system/imaging_offline.test): a Y-fast 20 Hz RASTER over a 1 um grating
seen by the simulator's detector, recorded; `stage_report --images` forms the images by measured position and by
reference. Checked against the specimen itself: the pitch from the image within 0.5 % of 1 um and the registration
within 5 nm with measured-position binning, the reference binning's trace-retrace shift larger; one pixel's value
recomputed here from the samples, and the Gwyddion file's header."""
import os
import re
import shutil
import subprocess
import tempfile
import unittest

import numpy as np
import rospy
import roslib.packages

from xystage_bringup import goals
from xystage_bringup.action_client import TrajectoryClient
from xystage_bringup.bagfile import read_recording
from xystage_bringup.imaging import read_gsf
from xystage_bringup.recording import close_recording, wait_for_recorder

NS = "/xystage"
GOAL_TIMEOUT = 180.0
ORIGIN, SIZE = [13e-6, 13e-6], [10e-6, 10e-6]
LINES = int(os.environ.get("XYSTAGE_IMAGING_LINES", "64"))  # 256: the full 256 x 256 image (4 x longer)
FIXTURE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fixtures", "detector_grating_y.yaml")
SIMULATOR = os.path.join(roslib.packages.get_pkg_dir("xystage_bringup"), "config", "simulator.yaml")
REPORT = roslib.packages.find_node("xystage_bringup", "stage_report")[0]


class ImagingOfflineTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("imaging_offline_test", anonymous=True)
        client = TrajectoryClient(NS + "/trajectory")
        client.wait_for_server(90.0)
        cls.bag = rospy.get_param(NS + "/recorder/bag")
        wait_for_recorder(NS + "/recorder", NS + "/samples", 60.0)
        cls.status, cls.result = client.run(goals.raster("y", 20.0, LINES, ORIGIN, SIZE, mode="ff+fb"), GOAL_TIMEOUT)
        # the loop pauses after the goal (lockstep idle): its last sample is the end of the recording to wait for
        close_recording(NS + "/recorder", cls.bag, cls.result.window_last_index + 1, 180.0)
        cls.out = tempfile.mkdtemp(prefix="imaging_offline_")
        run = subprocess.run([REPORT, cls.bag, "--images", cls.out, "--specimen", SIMULATOR, "--specimen", FIXTURE],
                             capture_output=True, text=True, timeout=300)
        cls.report, cls.report_status = run.stdout + run.stderr, run.returncode
        print("\n".join(line for line in cls.report.splitlines() if not line.startswith("wrote ")))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.out, ignore_errors=True)
        if os.path.exists(cls.bag) and not os.environ.get("XYSTAGE_KEEP_BAG"):
            os.remove(cls.bag)

    def figures(self, binning):
        """pitch, registration, trace-retrace shift (nm) of the report's row for `binning`."""
        rows = [line for line in self.report.splitlines() if re.match(rf"\s*\d+\s+{binning}\s", line)]
        self.assertEqual(len(rows), 1, self.report)
        fields = rows[0].split()
        return float(fields[-2]), float(fields[-1]), float(fields[-3])

    def test_the_raster_ran_and_the_report_made_its_images(self):
        self.assertEqual(self.result.error_code, 0, self.result.error_string)
        self.assertEqual(self.report_status, 0, self.report)
        names = sorted(os.listdir(self.out))
        for by in ("measured", "reference"):
            for part in ("trace", "retrace"):
                for ext in ("png", "gsf"):
                    self.assertTrue(any(n.endswith(f"_{by}_{part}.{ext}") for n in names), names)

    def test_measured_position_binning_meets_the_pitch_and_registration_bars(self):
        pitch, registration, _ = self.figures("measured")
        self.assertAlmostEqual(pitch, 1000.0, delta=5.0, msg=self.report)  # 0.5 % of the 1 um pitch
        self.assertLess(abs(registration), 5.0, self.report)

    def test_reference_binning_shows_the_tracking_lag_between_trace_and_retrace(self):
        _, _, measured_shift = self.figures("measured")
        _, _, reference_shift = self.figures("reference")
        # by measured position trace and retrace land on one grid (a few nm: the slow axis steps during the retrace);
        # by reference they are apart by the lag of both directions (about 170 nm here at 400 um/s)
        self.assertLess(abs(measured_shift), 10.0, self.report)
        self.assertGreater(abs(reference_shift), 5.0 * abs(measured_shift) + 50.0, self.report)

    def test_a_pixel_is_the_mean_of_the_samples_whose_measured_position_falls_in_it(self):
        samples = read_recording(self.bag).samples
        detector = samples.aux[samples.aux_names.index("detector")]
        gsf = [n for n in os.listdir(self.out) if n.endswith("_measured_trace.gsf")][0]
        header, data = read_gsf(os.path.join(self.out, gsf))
        nx, ny = int(header["XRes"]), int(header["YRes"])
        self.assertEqual((nx, ny), (LINES, 256))
        self.assertAlmostEqual(float(header["XReal"]), SIZE[0], delta=1e-12)
        self.assertEqual((header["XYUnits"], header["ZUnits"]), ("m", "V"))
        dx, dy = SIZE[0] / nx, SIZE[1] / ny
        ix, iy = nx // 2, ny // 3
        traces = np.zeros(samples.index.size, dtype=bool)
        for first, retrace in zip(self.result.line_first_index, self.result.retrace_first_index):
            traces |= (samples.index >= first) & (samples.index < retrace)
        inside = (traces & (np.floor((samples.position_x - ORIGIN[0]) / dx) == ix)
                  & (np.floor((samples.position_y - ORIGIN[1]) / dy) == iy))
        self.assertGreater(inside.sum(), 0)
        self.assertAlmostEqual(float(data[iy, ix]), float(np.mean(detector[inside])), places=5)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "imaging_offline", ImagingOfflineTest)
