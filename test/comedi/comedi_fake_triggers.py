#!/usr/bin/python3
"""rostest (comedi_fake_triggers.test): a RASTER through the comedi backend, hardware-timed, against the fake
NI-6221; the fake records every edge of its DIO output lines with the scan (the loop's sample index) in which the
loop wrote it. The rising edges of LINE_START must fall exactly on the result's line_first_index samples (except a
line start the loop skipped in a scan backlog, which carries no event: none may be elsewhere), FRAME_START on the
first, and GOAL_ACTIVE must rise at the move's first sample and fall after its last (the start-up homing's pulse on
GOAL_ACTIVE comes before and is left out)."""
import mmap
import os
import struct
import time
import unittest

import rospy
import rostest

from xystage_bringup import goals
from xystage_bringup.action_client import TrajectoryClient

NS = "/xystage"
EDGE_COUNT, EDGES, EDGE_SIZE, MAX_EDGES = 336, 344, 32, 1024  # fake_comedi_shared.h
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
        raster = goals.raster("x", 10.0, 6, [14e-6, 15e-6], [8e-6, 6e-6], mode="ff+fb")
        cls.status, cls.result = client.run(raster, 120.0)
        time.sleep(0.5)  # the loop writes the lines' fall in the sample after the move
        cls.edges = edges(cls.shm)[before:]

    @classmethod
    def tearDownClass(cls):
        for param in ("~shm", "~heartbeat"):
            try:
                os.unlink(rospy.get_param(param))
            except (KeyError, OSError):
                pass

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
        skipped = set(starts) - set(rising)
        self.assertLessEqual(len(skipped), 1, f"line starts without an edge: {sorted(skipped)} (edges {rising})")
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
