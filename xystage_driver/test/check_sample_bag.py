#!/usr/bin/python3
"""rostest: waits for the bag written by `rosbag record` of /xystage/samples, then checks with the rosbag
API that it holds at least `min_duration` s of samples with no gap in the loop indices (indices the real-time
loop skipped on purpose, announced by skipped_before and SAMPLES_SKIPPED, are not gaps)."""
import os
import sys
import time
import unittest

import rosbag
import rospy
import rostest
from xystage_msgs.msg import FaultFlags

PKG = 'xystage_driver'


class SampleBagTest(unittest.TestCase):
    def setUp(self):
        rospy.init_node('check_sample_bag', anonymous=True)
        self.bag_path = rospy.get_param('~bag')
        self.min_duration = float(rospy.get_param('~min_duration', 10.0))
        self.wait = float(rospy.get_param('~wait', 120.0))
        self.first_index = rospy.get_param('~first_index', -1)  # -1: any (contiguity from the first block)

    def wait_for_closed_bag(self):
        deadline = time.monotonic() + self.wait
        active = self.bag_path + '.active'
        while time.monotonic() < deadline:
            if os.path.exists(self.bag_path) and not os.path.exists(active):
                return
            time.sleep(0.5)
        self.fail('no closed bag at %s after %.0f s (recording still active: %s)'
                  % (self.bag_path, self.wait, os.path.exists(active)))

    def test_every_sample_index_is_present(self):
        self.wait_for_closed_bag()
        blocks = 0
        samples = 0
        first_index = None
        skipped_total = 0
        expected = None
        period = None
        with rosbag.Bag(self.bag_path) as bag:
            for _, msg, _ in bag.read_messages(topics=['/xystage/samples']):
                if first_index is None:
                    first_index = msg.first_index
                    expected = msg.first_index
                    period = msg.sample_period
                # Indices the real-time loop skipped on purpose (wall-clock grid) are announced by the block
                # after them (skipped_before, SAMPLES_SKIPPED on its first sample) and are not missing.
                skipped = getattr(msg, 'skipped_before', 0)
                if skipped:
                    self.assertTrue(msg.flags[0] & FaultFlags.SAMPLES_SKIPPED,
                                    'block %d: skipped_before %d without SAMPLES_SKIPPED' % (blocks, skipped))
                self.assertEqual(msg.first_index, expected + skipped,
                                 'gap before block %d: expected index %d (+ %d skipped), got %d (%d samples missing)'
                                 % (blocks, expected, skipped, msg.first_index, msg.first_index - expected - skipped))
                self.assertEqual(msg.lost_before, 0, 'block %d reports %d lost samples' % (blocks, msg.lost_before))
                for name in ('reference_x', 'reference_y', 'position_x', 'position_y', 'command_x', 'command_y',
                             'feedforward_x', 'feedforward_y', 'mode_x', 'mode_y', 'flags'):
                    self.assertEqual(len(getattr(msg, name)), msg.count, '%s has %d != count %d entries'
                                     % (name, len(getattr(msg, name)), msg.count))
                # Stamps are loop time (sim time): first sample of the block at first_index * Ts.
                self.assertAlmostEqual(msg.header.stamp.to_sec(), msg.first_index * msg.sample_period, delta=1e-6)
                expected = msg.first_index + msg.count
                samples += msg.count
                skipped_total += skipped
                blocks += 1
        self.assertIsNotNone(first_index, 'the bag holds no /xystage/samples message')
        if self.first_index >= 0:
            self.assertEqual(first_index, self.first_index, 'the bag should start at sample %d' % self.first_index)
        duration = (samples + skipped_total) * period
        rospy.loginfo('bag: %d blocks, %d contiguous samples (%d indices skipped on purpose) from index %d '
                      '(%.3f s of loop time)', blocks, samples, skipped_total, first_index, duration)
        self.assertGreaterEqual(duration, self.min_duration,
                                'only %.3f s of samples recorded, wanted %.1f s' % (duration, self.min_duration))
        os.remove(self.bag_path)


if __name__ == '__main__':
    rostest.rosrun(PKG, 'driver_record_has_every_sample', SampleBagTest, sys.argv)
