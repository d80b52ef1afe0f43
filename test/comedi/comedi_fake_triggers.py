#!/usr/bin/python3
"""rostest (comedi_fake_triggers.test): a RASTER through the comedi backend, hardware-timed, against the fake
NI-6221; the fake records every edge of its DIO output lines with the scan (the loop's sample index) in which the
loop wrote it. The rising edges of LINE_START must fall exactly on the result's line_first_index samples, and every
line start the loop ran must have one (a line start skipped in a scan backlog carries no event; the published sample
blocks say which indices ran); FRAME_START on the
first, and GOAL_ACTIVE must rise at the move's first sample and fall after its last (the start-up homing's pulse on
GOAL_ACTIVE comes before and is left out). The auxiliary input on AI2 (scale 2, offset 0.5, mW): the volts the test
applies there through the fake reach the published SampleBlocks and StageState as 2 V + 0.5."""
import mmap
import os
import struct
import time
import unittest

import rospy
import rostest

from xystage_msgs.msg import SampleBlock, StageState

from xystage_bringup import goals
from xystage_bringup.action_client import TrajectoryClient

NS = "/xystage"
EDGE_COUNT, EDGES, EDGE_SIZE, MAX_EDGES = 336, 344, 32, 1024  # fake_comedi_shared.h
AI_VOLTS = 208                                                 # double ai_volts[16]: V applied to AI2..AI15
AUX_VOLTS = 1.25                                               # V the test applies to AI2
# The auxiliary inputs use the range's nominal conversion (no soft calibration), and the fake board's converters
# carry an uncalibrated offset and gain error (5 mV at 1.25 V here): 20 mV of input bounds it.
AUX_TOLERANCE_VOLTS = 0.02
GOAL_ACTIVE, LINE_START, FRAME_START = 0, 2, 3                 # DIO lines of the .test file


def wait_for(predicate, timeout, why):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout:.0f} s waiting for {why}")


def edges(path):
    """(line, level, scan) of every recorded edge, from the fake's shared block."""
    with open(path, "rb") as f:
        block = f.read(EDGES + EDGE_SIZE * MAX_EDGES)
    count = min(struct.unpack_from("<Q", block, EDGE_COUNT)[0], MAX_EDGES)
    out = []
    for k in range(count):
        line, level, _cycle, scan, _step = struct.unpack_from("<IIQqQ", block, EDGES + k * EDGE_SIZE)
        out.append((line, level, scan))
    return out


class FakeTriggers(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("comedi_fake_triggers", anonymous=True)
        cls.shm = rospy.get_param("~shm")
        wait_for(lambda: os.path.exists(cls.shm), 60.0, f"the fake's block {cls.shm}")
        client = TrajectoryClient(NS + "/trajectory")
        client.wait_for_server(90.0)
        # The start-up homing is a move too (GOAL_ACTIVE high while it plays): let it end, so that the raster's
        # edges are its own.
        wait_for(lambda: any(l == GOAL_ACTIVE and level == 0 for (l, level, _) in edges(cls.shm)), 60.0,
                 "the start-up homing's GOAL_ACTIVE to fall")
        before = len(edges(cls.shm))
        # The indices the loop ran (a block ends where the index jumps over scans skipped in a backlog).
        cls.ran = []
        subscriber = rospy.Subscriber(NS + "/samples", SampleBlock,
                                      lambda b: cls.ran.append((b.first_index, b.first_index + b.count)))
        raster = goals.raster("x", 10.0, 6, [14e-6, 15e-6], [8e-6, 6e-6], mode="ff+fb")
        cls.status, cls.result = client.run(raster, 120.0)
        time.sleep(0.5)  # the loop writes the lines' fall in the sample after the move
        subscriber.unregister()
        cls.edges = edges(cls.shm)[before:]
        with open(cls.shm, "r+b") as f:
            struct.pack_into("<d", mmap.mmap(f.fileno(), 4096), AI_VOLTS + 8 * 2, AUX_VOLTS)
        cls.block = rospy.wait_for_message(NS + "/samples", SampleBlock, 20.0)
        cls.block = rospy.wait_for_message(NS + "/samples", SampleBlock, 20.0)  # one sampled after the change
        cls.state = rospy.wait_for_message(NS + "/state", StageState, 20.0)

    @classmethod
    def tearDownClass(cls):
        for param in ("~shm", "~heartbeat"):
            try:
                os.unlink(rospy.get_param(param))
            except (KeyError, OSError):
                pass

    def test_the_auxiliary_input_reaches_the_samples_and_the_state_in_its_unit(self):
        self.assertEqual((list(self.block.aux_names), list(self.block.aux_units)), (["photodiode"], ["mW"]))
        self.assertEqual(len(self.block.aux), self.block.count)
        expected = 2.0 * AUX_VOLTS + 0.5
        for value in self.block.aux:
            self.assertAlmostEqual(value, expected, delta=2.0 * AUX_TOLERANCE_VOLTS)
        self.assertEqual(list(self.state.aux_names), ["photodiode"])
        self.assertAlmostEqual(self.state.aux[0], expected, delta=2.0 * AUX_TOLERANCE_VOLTS)
        spread = max(self.block.aux) - min(self.block.aux)
        self.assertLess(spread, 2.0 * 4 * 20.0 / 65535, "a steady input reads within a few codes")

    def rising(self, line):
        return [scan for (l, level, scan) in self.edges if l == line and level == 1]

    def test_the_raster_ran(self):
        self.assertEqual(self.result.error_code, 0, self.result.error_string)
        self.assertEqual(len(self.result.line_first_index), 6)

    def test_line_start_edges_are_the_results_line_first_index_samples(self):
        starts = [int(i) for i in self.result.line_first_index]
        rising = self.rising(LINE_START)
        self.assertTrue(all(scan >= 0 for scan in rising), f"hardware timing records the scan: {rising}")
        self.assertEqual(sorted(set(rising) - set(starts)), [], f"edges off the line starts {starts}")
        # A line start without an edge must be a sample the loop did not run (skipped in a scan backlog: it carries
        # no event); every one it ran has its edge.
        without = sorted(set(starts) - set(rising))
        ran = [s for s in without if any(first <= s < end for first, end in self.ran)]
        self.assertEqual(ran, [], f"line starts the loop ran without an edge (edges {rising}, starts {starts})")
        self.assertGreater(len(rising), 0, "no line start ran")
        falls = [scan for (l, level, scan) in self.edges if l == LINE_START and level == 0]
        self.assertEqual(len(falls), len(rising), "every line-start pulse ends")

    def test_frame_start_and_goal_active_bound_the_move(self):
        frame = self.rising(FRAME_START)
        self.assertIn(frame, ([int(self.result.line_first_index[0])], []))
        active = self.rising(GOAL_ACTIVE)
        self.assertEqual(len(active), 1, self.edges)
        self.assertEqual(active[0], int(self.result.trajectory_first_index))
        falls = [scan for (l, level, scan) in self.edges if l == GOAL_ACTIVE and level == 0]
        self.assertEqual(len(falls), 1, self.edges)
        self.assertGreater(falls[0], int(self.result.window_last_index))


if __name__ == "__main__":
    rostest.rosrun("xystage_bringup", "comedi_fake_triggers", FakeTriggers)
