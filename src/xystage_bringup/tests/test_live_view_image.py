#!/usr/bin/python3
"""The live view's scan image core (xystage_bringup.live_view_image): a ScanImage's 32FC1 means read back from the
message's bytes, quantised to 8 bits with empty pixels apart from the lowest value and recovered within half a step,
a large image averaged to the page's size, and the per-part rate limit that always delivers the latest frame.
Runs under rostest (tests/live_view_image_core.test)."""
import base64
import unittest

import numpy as np

from xystage_bringup.live_view_image import (EMPTY_CODE, TOP_CODE, LatestEach, dequantise, frame_payload,
                                             image_array, quantise, reduce_to)

META = {"part": "trace", "goal_id": "g1", "input_name": "detector", "input_unit": "V", "binning": "measured position",
        "origin": [1e-5, 2e-5], "pixel_size": [7.8125e-8, 5e-8], "complete": False, "stamp": 3.5}


def grating(rows, cols, seed=3):
    """A 0.1 .. 0.9 V stripe pattern with noise, the upper half of the rows not scanned yet (NaN)."""
    rng = np.random.default_rng(seed)
    means = 0.5 + 0.4 * np.sign(np.sin(np.arange(cols) / 3.0))[None, :] + rng.normal(0, 0.01, (rows, cols))
    means[rows // 2:] = np.nan
    return means


class QuantiseTest(unittest.TestCase):
    def test_codes_span_the_range_and_come_back_within_half_a_step(self):
        # Given half an image of means
        means = grating(16, 20)
        # When quantised and recovered as the page does
        codes, lo, hi = quantise(means)
        back = dequantise(codes, lo, hi)
        # Then the range is the means' own, the extremes take the end codes, and each value is within half a step
        filled = np.isfinite(means)
        self.assertEqual((lo, hi), (np.nanmin(means), np.nanmax(means)))
        self.assertEqual(codes[filled].min(), 1)
        self.assertEqual(codes[filled].max(), TOP_CODE)
        half_step = (hi - lo) / (2 * (TOP_CODE - 1))
        self.assertLessEqual(np.max(np.abs(back[filled] - means[filled])), half_step * (1 + 1e-9))

    def test_empty_pixels_have_their_own_code_not_the_lowest_value(self):
        means = grating(16, 20)
        codes, lo, hi = quantise(means)
        self.assertTrue(np.all(codes[~np.isfinite(means)] == EMPTY_CODE))
        self.assertTrue(np.all(codes[np.isfinite(means)] != EMPTY_CODE))
        self.assertTrue(np.all(np.isnan(dequantise(codes, lo, hi)[~np.isfinite(means)])))

    def test_an_image_of_one_value_and_an_empty_image(self):
        codes, lo, hi = quantise(np.array([[0.3, np.nan], [0.3, 0.3]]))
        self.assertEqual((lo, hi), (0.3, 0.3))
        self.assertEqual(codes.tolist(), [[128, EMPTY_CODE], [128, 128]])
        self.assertEqual(dequantise(codes, lo, hi)[1, 1], 0.3)
        codes, lo, hi = quantise(np.full((3, 4), np.nan))
        self.assertIsNone(lo)
        self.assertIsNone(hi)
        self.assertTrue(np.all(codes == EMPTY_CODE))


class ImageArrayTest(unittest.TestCase):
    def test_rows_are_read_past_the_step_padding_in_either_byte_order(self):
        means = grating(5, 7).astype(np.float32)
        for order in "<>":
            padded = np.zeros((5, 9), dtype=order + "f4")
            padded[:, :7] = means
            read = image_array("32FC1", 5, 7, 9 * 4, order == ">", padded.tobytes())
            np.testing.assert_array_equal(read, means)   # NaN where NaN
        counts = np.arange(12, dtype="<i4").reshape(3, 4)
        np.testing.assert_array_equal(image_array("32SC1", 3, 4, 16, False, counts.tobytes()), counts)

    def test_a_message_that_does_not_hold_its_size_is_refused_naming_why(self):
        with self.assertRaisesRegex(ValueError, "encoding 'mono8'"):
            image_array("mono8", 2, 2, 2, False, bytes(4))
        with self.assertRaisesRegex(ValueError, "step 8 B and 12 B of data"):
            image_array("32FC1", 2, 2, 8, False, bytes(12))
        with self.assertRaisesRegex(ValueError, "step 4 B"):
            image_array("32FC1", 2, 2, 4, False, bytes(64))
        with self.assertRaisesRegex(ValueError, "no pixel"):
            image_array("32FC1", 0, 2, 8, False, b"")


class ReduceTest(unittest.TestCase):
    def test_a_large_image_is_averaged_over_blocks_of_its_filled_pixels(self):
        # Given a 1030 x 600 image (rows x columns) with one empty block and one half-filled block
        means = np.arange(1030 * 600, dtype=float).reshape(1030, 600)
        means[0:3, 0:3] = np.nan
        means[3:6, 3:6] = np.nan
        means[3, 3] = 7.0
        # When reduced to at most 512 a side
        shown, k = reduce_to(means, 512)
        # Then blocks of 3 x 3 (1030 / 512 rounded up), the last row of blocks partial
        self.assertEqual(k, 3)
        self.assertEqual(shown.shape, (344, 200))
        self.assertTrue(np.isnan(shown[0, 0]))
        self.assertEqual(shown[1, 1], 7.0)
        self.assertAlmostEqual(shown[5, 7], means[15:18, 21:24].mean(), delta=1e-9)
        self.assertAlmostEqual(shown[343, 0], means[1029, 0:3].mean(), delta=1e-9)
        small = grating(8, 8)
        self.assertIs(reduce_to(small, 512)[0], small)


class FramePayloadTest(unittest.TestCase):
    def test_payload_carries_the_codes_row_zero_first_and_the_filled_fraction(self):
        means = grating(16, 20)
        payload = frame_payload(means, META)
        codes = np.frombuffer(base64.b64decode(payload["codes"]), dtype=np.uint8).reshape(16, 20)
        np.testing.assert_array_equal(codes, quantise(means)[0])
        self.assertEqual((payload["width"], payload["height"], payload["reduction"]), (20, 16, 1))
        self.assertEqual(payload["filled"], 0.5)
        self.assertEqual(payload["shown_pixel_size"], META["pixel_size"])
        self.assertEqual(payload["goal_id"], "g1")

    def test_a_reduced_payload_keeps_the_images_size_and_filled_fraction(self):
        means = np.full((1024, 64), 0.5)
        means[:, 0] = np.nan
        payload = frame_payload(means, META, max_side=256)
        self.assertEqual((payload["width"], payload["height"]), (64, 1024))
        self.assertEqual((payload["shown_width"], payload["shown_height"], payload["reduction"]), (16, 256, 4))
        self.assertAlmostEqual(payload["filled"], 63 / 64, delta=1e-12)
        self.assertEqual(payload["shown_pixel_size"], [4 * v for v in META["pixel_size"]])


class LatestEachTest(unittest.TestCase):
    def test_the_latest_frame_of_each_part_is_delivered_once_and_at_most_once_per_interval(self):
        limit = LatestEach(0.2)
        # Given a first trace frame: delivered at once
        limit.put("trace", 1)
        self.assertEqual(limit.take(10.0), [("trace", 1)])
        self.assertEqual(limit.take(10.05), [], "nothing twice")
        # When two more arrive within the interval, Then the newer one is delivered once the interval is over
        limit.put("trace", 2)
        limit.put("trace", 3)
        limit.put("retrace", 1)
        self.assertEqual(limit.take(10.1), [("retrace", 1)], "each part has its own interval")
        self.assertEqual(limit.take(10.21), [("trace", 3)])
        self.assertEqual(limit.take(11.0), [])
        with self.assertRaisesRegex(ValueError, "interval"):
            LatestEach(float("nan"))


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "live_view_image_core", "__main__")   # every class of this file
