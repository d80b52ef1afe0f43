#!/usr/bin/python3
"""System test of the live view's auxiliary inputs (test/system/live_view_aux.test): a headless Chromium loads the
page; it lists the driver's one input (the simulator's detector) with its name and unit, plots it, and while a
RASTER crosses the grating's lines the plotted buckets (mean and full-rate min/max) are the ones this test
recomputes from the SampleBlocks it receives itself; the read-out shows the latest StageState value."""
import os
import sys
import threading
import time
import unittest

import numpy as np
import rospy
from rospy.numpy_msg import numpy_msg
from xystage_msgs.msg import SampleBlock

from xystage_bringup import goals
from xystage_bringup.devtools import HeadlessChromium

sys.path.insert(0, os.path.join(os.path.dirname(os.path.realpath(os.path.abspath(__file__))), "..", "reliability"))
import stage_testing as st  # noqa: E402

NS = "/xystage"
PAGE_TIMEOUT = 60.0   # wall s
SAME = 1e-12          # V: a bucket's mean recomputed from the same samples (round-off of 200 values near 0.5 V)
RASTER = dict(fast_axis="x", line_rate=5.0, lines=4, origin=[16e-6, 16e-6], size=[4e-6, 2e-6])


class LiveViewAuxTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("live_view_aux_test", anonymous=True)
        cls.aux = {}
        cls.lock = threading.Lock()
        rospy.Subscriber(NS + "/samples", numpy_msg(SampleBlock), cls.on_samples, queue_size=500)
        st.wait_for(lambda: rospy.has_param(NS + "/live_view/url"), 60.0, f"{NS}/live_view/url")
        cls.action = st.trajectory_client(timeout=60.0)
        cls.detector = rospy.get_param(NS + "/driver/simulator/detector")
        cls.input = rospy.get_param(NS + "/driver/aux_inputs")[0]
        cls.browser = HeadlessChromium(rospy.get_param(NS + "/live_view/url"))
        cls.browser.wait_for("liveView.connected && liveView.aux", PAGE_TIMEOUT, "the page to show the aux inputs")

    @classmethod
    def on_samples(cls, block):
        n = len(block.aux_names)
        with cls.lock:
            for k in range(block.count):
                cls.aux[block.first_index + k] = float(block.aux[k * n]) if n else None

    @classmethod
    def tearDownClass(cls):
        cls.browser.close()

    def test_panel_and_plot_name_the_input_with_its_unit(self):
        aux = self.browser.evaluate("liveView.aux")
        self.assertEqual(aux["names"], [self.input["name"]])
        self.assertEqual(aux["units"], [self.input["unit"]])
        rows = self.browser.evaluate("[...document.querySelectorAll('#aux tr')].map(r => r.innerText)")
        self.assertEqual(len(rows), 1)
        self.assertIn(self.input["name"], rows[0])
        self.assertIn(self.input["unit"], rows[0])
        self.assertFalse(self.browser.evaluate("document.getElementById('aux-section').hidden"))
        self.assertEqual(self.browser.evaluate("document.querySelectorAll('canvas.aux').length"), 1)

    def test_plotted_buckets_are_the_samples_envelope_while_a_raster_crosses_lines(self):
        self.action.send_goal(goals.raster(**RASTER, mode="ff+fb"))
        self.assertTrue(self.action.wait_for_result(rospy.Duration(120.0)), "the raster ended")
        # Bright (1 + c)/2 and dark (1 - c)/2 levels of the grating, through gain and offset, in the input's unit.
        d, c = self.detector, self.detector["specimen"]["contrast"]
        scale, offset = self.input["scale"], self.input["offset"]
        bright = scale * (d["gain"] * 0.5 * (1 + c) + d["offset"]) + offset
        dark = scale * (d["gain"] * 0.5 * (1 - c) + d["offset"]) + offset
        noise = 6 * abs(scale) * d["noise_rms"]
        self.browser.wait_for(f"liveView.column('aux_max_0').some(v => v > {bright - noise}) && "
                              f"liveView.column('aux_min_0').some(v => v < {dark + noise})", PAGE_TIMEOUT,
                              "the plotted envelope to reach both levels of the grating")
        time.sleep(1.0)
        rows = self.browser.evaluate("liveView.column('t').map((t, i) => [t, liveView.column('n')[i], "
                                     "liveView.column('aux_0')[i], liveView.column('aux_min_0')[i], "
                                     "liveView.column('aux_max_0')[i]])")
        period = rospy.get_param(NS + "/driver/sample_period")
        checked = 0
        with self.lock:
            for t, n, mean, low, high in rows:
                first = int(round(t / period))
                values = [self.aux.get(first + k) for k in range(int(n))]
                if None in values:
                    continue   # a bucket from before this test subscribed
                self.assertAlmostEqual(mean, float(np.mean(values)), delta=SAME)
                self.assertEqual(low, min(values))
                self.assertEqual(high, max(values))
                self.assertGreaterEqual(low, dark - noise)
                self.assertLessEqual(high, bright + noise)
                checked += 1
        self.assertGreater(checked, 50, "buckets recomputed")

    def test_read_out_shows_the_latest_state_value(self):
        self.browser.wait_for("liveView.state && liveView.state.aux.length === 1", PAGE_TIMEOUT, "a state with aux")
        shown, value = self.browser.evaluate("[document.getElementById('aux-value-0').textContent, "
                                             "liveView.state.aux[0]]")
        self.assertAlmostEqual(float(shown), value, delta=abs(value) * 1e-5 + 1e-9)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "live_view_aux", LiveViewAuxTest)
