#!/usr/bin/python3
"""The live view's ROS-free core (xystage_bringup.live_view): buckets keep their full-rate min/max (a one-sample
spike survives decimation), blocks that split a bucket give the same buckets as one block, a gap drops the
unfinished bucket; a gain edit from the page is checked like dynamic_reconfigure's ranges, refused with reasons.
Runs under rostest (tests/live_view_core.test)."""
import unittest

import numpy as np

from xystage_bringup.live_view import EnvelopeDecimator, check_gain_changes, not_taken

PERIOD = 5e-5          # s, the paper's 20 kHz loop
BUCKET = 200           # samples: 10 ms of loop time
TOL = 1e-15            # m, float round-off of a mean of 200 values near 2e-5 m
SPIKE = 7e-9           # m


def circle_block(first, n, seed=1):
    """(reference, position) of samples first .. first + n - 1: a 2 Hz circle of 10 um and 1 nm rms noise."""
    t = (first + np.arange(n)) * PERIOD
    reference = np.vstack([20.5e-6 + 10e-6 * np.cos(4 * np.pi * t), 20.5e-6 + 10e-6 * np.sin(4 * np.pi * t)])
    noise = np.random.default_rng(seed + first).normal(0.0, 1e-9, (2, n))
    return reference, reference - noise


class EnvelopeDecimatorTest(unittest.TestCase):
    def test_aux_inputs_get_their_own_mean_and_envelope_per_bucket_across_split_blocks(self):
        # Given two auxiliary inputs over three buckets, delivered in blocks that split the buckets
        n = 3 * BUCKET
        aux = np.vstack([np.sin(np.arange(n) * 0.01), np.arange(n) * 1e-3])
        reference, position = circle_block(0, n)
        decimator = EnvelopeDecimator(BUCKET)
        parts = [decimator.add(a, PERIOD, reference[:, a:b], position[:, a:b], aux[:, a:b])
                 for a, b in ((0, 150), (150, 470), (470, n))]
        # Then each bucket's columns are the mean, min and max of its own samples, for each input
        for j in (0, 1):
            means = sum((p[f"aux_{j}"] for p in parts), [])
            lows = sum((p[f"aux_min_{j}"] for p in parts), [])
            highs = sum((p[f"aux_max_{j}"] for p in parts), [])
            self.assertEqual(len(means), 3)
            for k in range(3):
                values = aux[j, k * BUCKET:(k + 1) * BUCKET]
                self.assertAlmostEqual(means[k], float(np.mean(values)), delta=1e-12)
                self.assertEqual(lows[k], float(np.min(values)))
                self.assertEqual(highs[k], float(np.max(values)))
        # and without inputs there are no aux columns
        self.assertFalse([c for c in EnvelopeDecimator(BUCKET).add(0, PERIOD, reference, position) if "aux" in c])

    def test_one_sample_spike_sets_the_bucket_envelope_not_its_mean(self):
        # Given a constant reference and a position that is exact but for one sample SPIKE below it
        reference = np.full((2, 2 * BUCKET), 20e-6)
        position = reference.copy()
        position[0, 250] -= SPIKE
        # When decimated into 10 ms buckets
        out = EnvelopeDecimator(BUCKET).add(1000, PERIOD, reference, position)
        # Then the second bucket's X error envelope reaches the spike while its mean is 1/200 of it
        self.assertEqual(len(out["t"]), 2)
        self.assertAlmostEqual(out["err_max_x"][1], SPIKE, delta=TOL)
        self.assertAlmostEqual(out["err_x"][1], SPIKE / BUCKET, delta=TOL)
        self.assertAlmostEqual(out["pos_min_x"][1], 20e-6 - SPIKE, delta=TOL)
        self.assertAlmostEqual(out["err_max_x"][0], 0.0, delta=TOL)
        self.assertAlmostEqual(out["err_max_y"][1], 0.0, delta=TOL)
        self.assertAlmostEqual(out["t"][1], (1000 + BUCKET) * PERIOD, delta=1e-12)

    def test_blocks_that_split_buckets_give_the_buckets_of_one_block(self):
        reference, position = circle_block(0, 7 * BUCKET)
        whole = EnvelopeDecimator(BUCKET).add(0, PERIOD, reference, position)
        split = EnvelopeDecimator(BUCKET)
        parts = {key: [] for key in whole}
        for start, stop in ((0, 130), (130, 333), (333, 1000), (1000, 7 * BUCKET)):
            out = split.add(start, PERIOD, reference[:, start:stop], position[:, start:stop])
            for key in parts:
                parts[key] += out[key]
        for key in whole:
            np.testing.assert_allclose(parts[key], whole[key], rtol=0, atol=TOL, err_msg=key)
        self.assertEqual(len(whole["t"]), 7)

    def test_a_gap_drops_the_unfinished_bucket_and_restarts(self):
        decimator = EnvelopeDecimator(BUCKET)
        reference, position = circle_block(0, 300)
        self.assertEqual(len(decimator.add(0, PERIOD, reference, position)["t"]), 1)   # 100 samples pending
        reference, position = circle_block(400, 200)                                   # 300 .. 399 lost
        out = decimator.add(400, PERIOD, reference, position)
        self.assertEqual(decimator.gaps, 1)
        self.assertEqual(len(out["t"]), 1)
        self.assertAlmostEqual(out["t"][0], 400 * PERIOD, delta=1e-12)

    def test_nan_sample_is_sent_as_null(self):
        reference = np.full((2, BUCKET), 20e-6)
        position = reference.copy()
        position[1, 3] = np.nan
        out = EnvelopeDecimator(BUCKET).add(0, PERIOD, reference, position)
        self.assertIsNone(out["pos_y"][0])
        self.assertAlmostEqual(out["pos_x"][0], 20e-6, delta=TOL)


DESCRIPTIONS = {"x_kp": {"name": "x_kp", "type": "double", "min": -1e300, "max": 1e300},
                "x_anti_windup": {"name": "x_anti_windup", "type": "int", "min": -1000000, "max": 1000000}}


class GainCheckTest(unittest.TestCase):
    def test_numbers_in_range_are_converted_to_their_types(self):
        changes, problems = check_gain_changes({"x_kp": " 1.5e7 ", "x_anti_windup": "0"}, DESCRIPTIONS)
        self.assertEqual(problems, [])
        self.assertAlmostEqual(changes["x_kp"], 1.5e7, delta=1e-6)
        self.assertIsInstance(changes["x_anti_windup"], int)

    def test_bad_edits_are_refused_naming_each(self):
        changes, problems = check_gain_changes({"x_kp": "inf", "x_anti_windup": "0.5", "z_kp": "1", "x_ki": "1"},
                                               DESCRIPTIONS)
        self.assertEqual(changes, {})
        text = "; ".join(problems)
        for expected in ("x_kp inf is not a finite value", "x_anti_windup must be an integer",
                         "z_kp is not a gain", "x_ki is not a gain"):
            self.assertIn(expected, text)
        self.assertEqual(check_gain_changes({"x_kp": "abc"}, DESCRIPTIONS)[1], ["x_kp: 'abc' is not a number"])

    def test_values_the_server_did_not_echo_are_named(self):
        self.assertEqual(not_taken({"x_kp": 2e7}, {"x_kp": 2e7}), [])
        self.assertEqual(not_taken({"x_kp": 2e7}, {"x_kp": 1e7}), ["x_kp is 10000000.0, not 2e+07"])


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "live_view_core", "__main__")   # both classes of this file
