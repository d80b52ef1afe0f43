#!/usr/bin/python3
"""System test of the live view's scan image (test/system/live_view_image.test): a RASTER over the simulator's grating
asks for a 64 x 64 image of the detector; a headless Chromium shows it building while the goal is ACTIVE (frames
with a growing filled fraction, empty pixels drawn apart from the colour map), then complete: its size, origin and
pixel size are the goal's, its pixels the result's image within the page's 8-bit quantisation, the canvas shows
those pixels' colours with row 0 at the bottom, the trace/retrace switch shows the other part, and a page that
connects later gets both complete images; a second raster stopped from the page is shown as incomplete."""
import asyncio
import base64
import json
import os
import sys
import time
import unittest

import numpy as np
import rospy
import tornado.httpclient
import tornado.websocket
from actionlib_msgs.msg import GoalStatus
from xystage_msgs.msg import ScanImage, TrajectoryGoal, TrajectoryResult

from xystage_bringup import goals
from xystage_bringup.devtools import HeadlessChromium
from xystage_bringup.live_view_image import TOP_CODE, image_array, quantise

sys.path.insert(0, os.path.join(os.path.dirname(os.path.realpath(os.path.abspath(__file__))), "..", "reliability"))
import stage_testing as st  # noqa: E402

NS = "/xystage"
PAGE_TIMEOUT = 60.0    # wall s
PIXELS = (64, 64)      # columns (x), rows (y)
ORIGIN = (16e-6, 16e-6)
SIZE = (5e-6, 5e-6)    # m: 78.125 nm pixels
LINE_RATE = 10.0       # Hz: 6.4 s of scan
SAME_LENGTH = 1e-15    # m: the pixel size and origin in the page are the message's float64s
CHECKER = {(0xb9, 0xbe, 0xc7), (0xec, 0xee, 0xf2)}   # live_view.js: how the page draws a pixel without a sample

# In one evaluation (no redraw between): the drawn frame's filled fraction and the canvas colours of up to 20 of its
# pixels without and with a sample.
DRAWN_COLOURS = """(() => {
  const d = liveView.imageDrawn, empty = [], full = [];
  liveView.imageDrawnCodes().forEach((code, k) =>
    (code === 0 ? empty : full).push([k % d.shown_width, Math.floor(k / d.shown_width)]));
  return [d.filled, liveView.imageCanvasColours(empty.slice(0, 20)), liveView.imageCanvasColours(full.slice(0, 20))];
})()"""


def image_goal():
    goal = goals.raster("x", LINE_RATE, PIXELS[1], ORIGIN, SIZE, mode="ff+fb")
    goal.image_input = "detector"
    goal.image_pixels = list(PIXELS)
    goal.image_binning = TrajectoryGoal.IMAGE_BINNING_MEASURED
    goal.image_origin = list(ORIGIN)   # the raster's rectangle, given (the default widens a staircase's rows)
    goal.image_size = list(SIZE)
    return goal


class LiveViewImageTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("live_view_image_test", anonymous=True)
        st.wait_for(lambda: rospy.has_param(NS + "/live_view/url"), 60.0, f"{NS}/live_view/url")
        cls.url = rospy.get_param(NS + "/live_view/url")
        cls.action = st.trajectory_client(timeout=60.0)
        cls.browser = HeadlessChromium(cls.url)
        cls.browser.wait_for("liveView.connected", PAGE_TIMEOUT, "the page to connect")
        # Given the raster running, the page read while it is ACTIVE (wall-clock polls: what the page showed)
        cls.action.send_goal(image_goal())
        st.wait_for(lambda: cls.action.get_state() in (GoalStatus.ACTIVE,) + tuple(st.TERMINAL_STATES), 30.0,
                    "the raster to start")
        cls.seen_active, cls.empty_colours, cls.filled_colours = [], [], []
        while cls.action.get_state() == GoalStatus.ACTIVE:
            drawn = cls.browser.evaluate("liveView.imageDrawn")
            if cls.action.get_state() == GoalStatus.ACTIVE and drawn and not drawn["complete"]:
                cls.seen_active.append(drawn["filled"])
                if 0.1 < drawn["filled"] < 0.9 and not cls.empty_colours:
                    cls.read_partial_colours()
            time.sleep(0.05)
        st.wait_for(lambda: cls.action.get_result() is not None, 10.0, "the raster's result")
        cls.result = cls.action.get_result()
        rospy.loginfo("live_view_image: %d polls of the page saw %d different partial frames while ACTIVE "
                      "(filled %.3f .. %.3f)", len(cls.seen_active), len(set(cls.seen_active)),
                      min(cls.seen_active, default=float("nan")), max(cls.seen_active, default=float("nan")))

    @classmethod
    def read_partial_colours(cls):
        """Canvas colours of the pixels with and without a sample in the frame on the canvas."""
        _, empty, full = cls.browser.evaluate(DRAWN_COLOURS)
        cls.empty_colours = [tuple(c) for c in empty]
        cls.filled_colours = [tuple(c) for c in full]

    @classmethod
    def tearDownClass(cls):
        cls.browser.close()

    def trace(self):
        self.assertEqual(self.result.error_code, TrajectoryResult.SUCCESS, self.result.error_string)
        traces = [i for i in self.result.images if i.part == ScanImage.TRACE]
        self.assertEqual(len(traces), 1, "one trace image in the result")
        return traces[0]

    def frames(self, part):
        goal_id = self.trace().goal_id
        return [f for f in self.browser.evaluate("liveView.imageFrames")
                if f["goal_id"] == goal_id and f["part"] == part]

    def test_the_image_builds_while_the_raster_is_active(self):
        # Then the page drew at least two different partial frames while the goal was ACTIVE
        self.assertGreaterEqual(len(set(self.seen_active)), 2, f"partial frames drawn: {self.seen_active}")
        # and received frames whose filled fraction grows, with the complete frame last
        self.browser.wait_for(f"liveView.images.trace && liveView.images.trace.complete && "
                              f"liveView.images.trace.goal_id === {self.trace().goal_id!r}", PAGE_TIMEOUT,
                              "the complete trace image on the page")
        frames = self.frames("trace")
        filled = [f["filled"] for f in frames]
        self.assertEqual(filled, sorted(filled), "the filled fraction never falls")
        partial = [f for f in frames if not f["complete"]]
        self.assertGreaterEqual(len({f["filled"] for f in partial}), 2)
        self.assertTrue(frames[-1]["complete"])
        self.assertGreaterEqual(len([f for f in partial if f["goal_state"] == "ACTIVE"]), 2,
                                "partial frames arrived while the page's goal status was ACTIVE")
        self.assertLess(partial[0]["filled"], 0.9 * frames[-1]["filled"], "the first partial frame was partial")

    def test_empty_pixels_are_drawn_apart_from_every_colour_of_the_map(self):
        self.assertTrue(self.empty_colours, "a partial frame was on the canvas")
        self.assertTrue(set(self.empty_colours) <= CHECKER, f"empty pixels drawn {set(self.empty_colours)}")
        map_colours = {tuple(c) for c in self.browser.evaluate("CODE_COLOURS.slice(1)")}
        self.assertFalse(map_colours & CHECKER, "no colour of the map is a checker grey")
        self.assertTrue(set(self.filled_colours) <= map_colours, f"filled pixels drawn {set(self.filled_colours)}")

    def test_the_complete_image_is_the_results_with_the_goals_grid(self):
        trace = self.trace()
        self.browser.wait_for(f"liveView.imageDrawn && liveView.imageDrawn.complete && "
                              f"liveView.imageDrawn.goal_id === {trace.goal_id!r}", PAGE_TIMEOUT,
                              "the complete image on the canvas")
        shown = self.browser.evaluate("liveView.images.trace")
        self.assertEqual((shown["width"], shown["height"]), PIXELS)
        self.assertEqual(shown["input_name"], "detector")
        self.assertEqual(shown["input_unit"], "V")
        self.assertEqual(shown["binning"], "measured position")
        for axis in (0, 1):
            self.assertAlmostEqual(shown["pixel_size"][axis], SIZE[axis] / PIXELS[axis], delta=SAME_LENGTH)
            self.assertAlmostEqual(shown["origin"][axis], ORIGIN[axis], delta=SAME_LENGTH)
        self.assertAlmostEqual(shown["filled"], self.result.image_trace_filled, delta=1e-12)
        self.assertGreater(shown["filled"], 0.9, "a raster fills its own rectangle")
        # the page's pixel values are the result's means within half a quantisation step, empty where they are NaN
        means = image_array(trace.image.encoding, trace.image.height, trace.image.width, trace.image.step,
                            trace.image.is_bigendian, trace.image.data).astype(float)
        values = np.array([np.nan if v is None else v for v in self.browser.evaluate("liveView.imageValues('trace')")])
        values = values.reshape(means.shape)
        np.testing.assert_array_equal(np.isnan(values), np.isnan(means))
        lo, hi = np.nanmin(means), np.nanmax(means)
        self.assertAlmostEqual(shown["lo"], lo, delta=1e-12)
        self.assertAlmostEqual(shown["hi"], hi, delta=1e-12)
        self.assertGreater(hi - lo, 0.5, "V: the grating's bright and dark lines are in the image")
        step = (hi - lo) / (TOP_CODE - 1)
        self.assertLessEqual(np.nanmax(np.abs(values - means)), 0.5 * step * (1 + 1e-6))
        # and the canvas shows them: the darkest and brightest pixels in the map's end colours, row 0 at the bottom
        darkest, brightest = np.unravel_index(np.nanargmin(means), means.shape), \
            np.unravel_index(np.nanargmax(means), means.shape)
        colours = self.browser.evaluate(f"liveView.imageCanvasColours([[{darkest[1]}, {darkest[0]}], "
                                        f"[{brightest[1]}, {brightest[0]}]])")
        ends = self.browser.evaluate(f"[CODE_COLOURS[1], CODE_COLOURS[{TOP_CODE}]]")
        self.assertEqual(colours, ends)
        # and the canvas is not one colour
        distinct = self.browser.evaluate(
            "(() => { const l = liveView.imageLayout, d = window.devicePixelRatio || 1; const px = document"
            ".getElementById('image-canvas').getContext('2d').getImageData(Math.ceil(l.x * d), Math.ceil(l.y * d), "
            "Math.floor(l.w * d) - 1, Math.floor(l.h * d) - 1).data; const seen = new Set(); "
            "for (let i = 0; i < px.length; i += 4) seen.add((px[i] << 16) | (px[i + 1] << 8) | px[i + 2]); "
            "return seen.size; })()")
        self.assertGreaterEqual(distinct, 2)
        text = self.browser.evaluate("document.getElementById('image-section').innerText")
        for words in ("complete", "64 × 64 pixels", "78.1 × 78.1 nm", "detector", trace.goal_id):
            self.assertIn(words, text)

    def test_the_switch_shows_the_retrace(self):
        trace = self.trace()
        self.browser.wait_for(f"liveView.images.retrace && liveView.images.retrace.complete && "
                              f"liveView.images.retrace.goal_id === {trace.goal_id!r}", PAGE_TIMEOUT,
                              "the complete retrace image on the page")
        try:
            self.browser.evaluate("document.querySelector('input[name=image-part][value=retrace]').click()")
            self.browser.wait_for("liveView.imageDrawn && liveView.imageDrawn.part === 'retrace'", PAGE_TIMEOUT,
                                  "the retrace on the canvas")
            self.assertIn("retrace", self.browser.evaluate("document.getElementById('image-section').innerText"))
            self.assertGreater(len(self.frames("retrace")), 1)
        finally:
            self.browser.evaluate("document.querySelector('input[name=image-part][value=trace]').click()")
        self.browser.wait_for("liveView.imageDrawn.part === 'trace'", PAGE_TIMEOUT, "the trace on the canvas again")

    def test_a_page_that_connects_later_gets_the_complete_images(self):
        trace = self.trace()
        self.browser.wait_for(f"liveView.images.trace && liveView.images.trace.complete && "
                              f"liveView.images.trace.goal_id === {trace.goal_id!r}", PAGE_TIMEOUT,
                              "the complete trace image on the page")
        hello = first_message(self.url.replace("http://", "ws://") + "ws", self.url.rstrip("/"))
        self.assertEqual(hello["type"], "hello")
        for part in ("trace", "retrace"):
            frame = hello["topics"]["image_" + part]
            self.assertEqual(frame["goal_id"], trace.goal_id)
            self.assertTrue(frame["complete"], part)
        frame = hello["topics"]["image_trace"]
        means = image_array(trace.image.encoding, trace.image.height, trace.image.width, trace.image.step,
                            trace.image.is_bigendian, trace.image.data).astype(float)
        codes = np.frombuffer(base64.b64decode(frame["codes"]), dtype=np.uint8).reshape(means.shape)
        np.testing.assert_array_equal(codes, quantise(means)[0])

    # (named to run last: it replaces the images the other tests read with a stopped goal's)
    def test_when_stopped_mid_scan_the_image_says_incomplete(self):
        first = self.trace().goal_id
        self.action.send_goal(image_goal())
        self.browser.wait_for(f"liveView.imageDrawn && liveView.imageDrawn.part === 'trace' && "
                              f"liveView.imageDrawn.goal_id !== {first!r} && liveView.imageDrawn.filled > 0.05",
                              PAGE_TIMEOUT, "a partial image of the second raster")
        self.assertEqual(self.browser.evaluate("document.getElementById('image-state').textContent"), "building")
        self.browser.evaluate("document.getElementById('stop').click()")
        st.wait_for(lambda: self.action.get_state() in st.TERMINAL_STATES, 30.0, "the raster to end after Stop")
        self.assertEqual(self.action.get_state(), GoalStatus.PREEMPTED)
        self.browser.wait_for("document.getElementById('image-state').textContent === 'incomplete: goal PREEMPTED'",
                              PAGE_TIMEOUT, "the panel to say the stopped image is incomplete")
        shown = self.browser.evaluate("liveView.images.trace")
        self.assertNotEqual(shown["goal_id"], first)
        self.assertFalse(shown["complete"])
        self.assertLess(shown["filled"], 0.9)


def first_message(url, origin):
    """The first message the live view's websocket sends a page that connects (its hello)."""
    async def read():
        connection = await tornado.websocket.websocket_connect(
            tornado.httpclient.HTTPRequest(url, headers={"Origin": origin}), max_message_size=1 << 26)
        text = await connection.read_message()
        connection.close()
        return json.loads(text)
    return asyncio.new_event_loop().run_until_complete(asyncio.wait_for(read(), PAGE_TIMEOUT))


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "live_view_image", LiveViewImageTest)
