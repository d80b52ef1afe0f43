#!/usr/bin/python3
"""System test of the auxiliary inputs (test/system/aux_detector.test): the simulator's detector over a 1 um line
grating, a RASTER that crosses its lines, the bag read back with rosbag directly (not the report's reader).

The expected value of every sample is recomputed here: the grating (config/simulator.yaml's detector section,
re-implemented) at the RECORDED position, through the first-order filter y[k] = a y[k-1] + (1 - a) u[k],
a = exp(-2 pi f Ts). The detector sees the true position, the recording holds the measured one (sensor noise and
quantisation, ~1 nm): a sample whose recorded position lies within EDGE_BAND of a line edge may read either level,
and the filter carries that doubt on as (1 - a) a^n of the step. So each sample must lie within
NOISE_SIGMAS x noise_rms + that carried doubt; the samples without doubt must show the configured noise (mean 0,
std noise_rms). stage_report --csv's per-goal file and StageState hold the same values."""
import csv
import glob
import math
import os
import subprocess
import tempfile
import unittest

import numpy as np
import rosbag
import rospy
from actionlib_msgs.msg import GoalStatus

from xystage_bringup import goals
from xystage_bringup.action_client import TrajectoryClient
from xystage_bringup.recording import close_recording, wait_for_recorder

NS = "/xystage"
GOAL_TIMEOUT = 120.0   # wall s
EDGE_BAND = 6e-9       # m: 6 x the sensor noise (1 nm rms) + the ADC step (0.76 nm)
NOISE_SIGMAS = 6.0     # a bound no sample of ~20000 exceeds by chance (p ~ 2e-9 each)
CLEAN = 0.01           # samples whose carried doubt is below 1 % of the noise count as certain
RASTER = dict(fast_axis="x", line_rate=5.0, lines=3, origin=[16e-6, 16e-6], size=[4e-6, 2e-6])


def detector_config():
    """What the driver was given: its detector section and its one aux input, from the parameter server."""
    return rospy.get_param(NS + "/driver/simulator/detector"), rospy.get_param(NS + "/driver/aux_inputs")[0]


def grating(x, y, specimen):
    """The line grating by its definition: bright (1 + c)/2 for the first `duty` of each period along the grating
    vector, dark (1 - c)/2 elsewhere; also the distance (m) to the nearest edge."""
    g = specimen["grating"]
    c = specimen["contrast"]
    u = ((x - specimen["origin"][0]) * math.cos(g["angle"]) + (y - specimen["origin"][1]) * math.sin(g["angle"]))
    phase = u / g["pitch"] - np.floor(u / g["pitch"])
    field = np.where(phase < g["duty"], 0.5 * (1 + c), 0.5 * (1 - c))
    to_edge = g["pitch"] * np.minimum.reduce([phase, np.abs(phase - g["duty"]), 1 - phase])
    return field, to_edge


def read_bag(path):
    """SampleBlocks and StageStates straight from the bag."""
    blocks, states = [], []
    with rosbag.Bag(path) as bag:
        for topic, msg, _ in bag.read_messages(topics=[NS + "/samples", NS + "/state"]):
            (blocks if topic.endswith("samples") else states).append(msg)
    return blocks, states


class AuxDetectorTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("aux_detector_test", anonymous=True)
        cls.client = TrajectoryClient(NS + "/trajectory")
        cls.client.wait_for_server(90.0)
        cls.bag = rospy.get_param(NS + "/recorder/bag")
        wait_for_recorder(NS + "/recorder", NS + "/samples", 60.0)
        cls.state, cls.result = cls.client.run(goals.raster(**RASTER, mode="ff+fb"), GOAL_TIMEOUT)
        end = cls.result.window_last_index + 1000 if cls.result else 1
        close_recording(NS + "/recorder", cls.bag, end, 180.0)
        cls.blocks, cls.states = read_bag(cls.bag)
        cls.detector, cls.input = detector_config()

    @classmethod
    def tearDownClass(cls):
        if os.path.exists(cls.bag):
            os.remove(cls.bag)

    def samples(self):
        """index, x, y, aux (n x inputs), triggers of every recorded sample, checked contiguous."""
        index = np.concatenate([np.arange(b.first_index, b.first_index + b.count) for b in self.blocks])
        self.assertTrue(np.all(np.diff(index) == 1), "no gaps in the recording")
        x = np.concatenate([b.position_x for b in self.blocks])
        y = np.concatenate([b.position_y for b in self.blocks])
        aux = np.concatenate([np.reshape(b.aux, (b.count, len(b.aux_names))) for b in self.blocks])
        triggers = np.concatenate([np.asarray(b.triggers, dtype=np.int64) for b in self.blocks])
        return index, x, y, aux, triggers

    def test_raster_succeeds(self):
        self.assertEqual(self.state, GoalStatus.SUCCEEDED, self.result.error_string if self.result else "")

    def test_every_block_names_the_detector_input_with_its_unit(self):
        for b in self.blocks:
            self.assertEqual(list(b.aux_names), [self.input["name"]])
            self.assertEqual(list(b.aux_units), [self.input["unit"]])
            self.assertEqual(len(b.aux), b.count)
            self.assertEqual(len(b.triggers), b.count)

    def test_aux_is_the_grating_under_the_recorded_position_through_the_detector(self):
        index, x, y, aux, _ = self.samples()
        d = self.detector
        period = self.blocks[0].sample_period
        a = math.exp(-2 * math.pi * d["bandwidth"] * period)
        field, to_edge = grating(x, y, d["specimen"])
        level = self.input["scale"] * (d["gain"] * field + d["offset"]) + self.input["offset"]
        step = abs(self.input["scale"] * d["gain"] * d["specimen"]["contrast"])   # bright - dark, in the unit
        noise = abs(self.input["scale"]) * d["noise_rms"]
        expected = np.empty_like(level)
        doubt = np.empty_like(level)
        e, u = level[0], 0.0
        for k in range(level.size):   # the detector's filter and the doubt it carries on
            e = a * e + (1 - a) * level[k]
            u = a * u + ((1 - a) * step if to_edge[k] < EDGE_BAND else 0.0)
            expected[k], doubt[k] = e, u
        residual = aux[:, 0] - expected
        bound = NOISE_SIGMAS * noise + doubt
        worst = int(np.argmax(np.abs(residual) - bound))
        self.assertTrue(np.all(np.abs(residual) <= bound),
                        f"sample {index[worst]}: aux {aux[worst, 0]:.6g}, expected {expected[worst]:.6g} "
                        f"+- {bound[worst]:.3g} (x {x[worst] * 1e6:.4f} um)")
        clean = doubt < CLEAN * noise
        n = int(np.count_nonzero(clean))
        self.assertGreater(n, 0.8 * level.size, "most samples are away from an edge")
        self.assertAlmostEqual(float(np.mean(residual[clean])), 0.0, delta=4 * noise / math.sqrt(n))
        self.assertAlmostEqual(float(np.std(residual[clean])), noise, delta=0.05 * noise)
        # The raster crossed lines: both levels while it played.
        played = (index >= self.result.trajectory_first_index) & (index <= self.result.window_last_index)
        bright = field > 0.5
        self.assertGreater(np.count_nonzero(bright & played), 0.3 * np.count_nonzero(played))
        self.assertGreater(np.count_nonzero(~bright & played), 0.3 * np.count_nonzero(played))
        crossings = np.count_nonzero(np.diff(field[clean]) != 0)
        self.assertGreater(crossings, 2 * 3 * 4, "3 lines x 2 traces x 4 um at 1 um pitch cross > 24 edges")
        # How many samples the unfiltered grating would put outside the same bound (informative: at these line
        # speeds most of the lag falls within the edge doubt; test_detector checks the bandwidth exactly).
        unfiltered = int(np.count_nonzero(np.abs(aux[:, 0] - level) > bound))
        print(f"aux_detector: {level.size} samples, {n} certain: residual mean {np.mean(residual[clean]):.3g}, "
              f"std {np.std(residual[clean]):.4g} (noise_rms {noise:.3g}); {crossings} edges crossed; "
              f"{unfiltered} samples outside the bound without the {d['bandwidth']:g} Hz filter, 0 with it")

    def test_state_carries_the_latest_aux_value_of_its_sample(self):
        index, _, _, aux, triggers = self.samples()
        at = {int(i): k for k, i in enumerate(index)}
        checked = 0
        for s in self.states:
            k = at.get(int(s.sample_index))
            if k is None:
                continue
            self.assertEqual(list(s.aux_names), [self.input["name"]])
            self.assertEqual(list(s.aux), [aux[k, 0]])
            self.assertEqual(s.triggers, triggers[k])
            checked += 1
        self.assertGreater(checked, 100)

    def test_report_csv_has_a_column_per_aux_input_named_with_its_unit(self):
        index, _, _, aux, triggers = self.samples()
        with tempfile.TemporaryDirectory() as directory:
            subprocess.run(["rosrun", "xystage_bringup", "stage_report", self.bag, "--csv", directory],
                           check=True, stdout=subprocess.DEVNULL)
            files = [f for f in glob.glob(os.path.join(directory, "*.csv")) if not f.endswith("summary.csv")]
            self.assertEqual(len(files), 1, files)
            with open(files[0], newline="") as f:
                rows = list(csv.reader(f))
        header = rows[0]
        column = f"{self.input['name']} [{self.input['unit']}]"
        self.assertIn(column, header)
        self.assertEqual(header[-1], "triggers")
        at = {int(i): k for k, i in enumerate(index)}
        j = header.index(column)
        for row in rows[1:]:
            k = at[int(row[0])]
            self.assertEqual(float(row[j]), aux[k, 0])   # repr() of the float: exact
            self.assertEqual(int(row[-1]), triggers[k])
        first, last = int(rows[1][0]), int(rows[-1][0])
        self.assertEqual(first, self.result.trajectory_first_index)
        self.assertEqual(last, self.result.window_last_index)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "aux_detector", AuxDetectorTest)
