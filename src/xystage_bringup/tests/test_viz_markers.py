#!/usr/bin/python3
"""rostest (tests/viz_markers.test): stage_viz turns <ns>/state into magnified path markers. Fed by
fake_stage_state.py (a 10 um circle whose measurement lags); checks where the points are drawn."""
import math
import sys
import unittest

import rospy
from visualization_msgs.msg import Marker, MarkerArray

CENTRE = 20.5e-6
MAGNIFICATION = 1000.0      # as set in viz_markers.test
ERROR_MAGNIFICATION = 100.0


class VizMarkersTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("viz_markers_test")
        cls.markers = rospy.wait_for_message("/xystage/markers", MarkerArray, timeout=30.0)
        for _ in range(20):   # wait until the paths have points
            if all(len(m.points) > 50 for m in cls.markers.markers if m.type == Marker.LINE_STRIP):
                break
            cls.markers = rospy.wait_for_message("/xystage/markers", MarkerArray, timeout=10.0)

    def by_id(self, marker_id):
        return [m for m in self.markers.markers if m.id == marker_id][0]

    def test_reference_path_is_the_circle_magnified_about_the_centre(self):
        reference = self.by_id(0)
        self.assertEqual(reference.type, Marker.LINE_STRIP)
        self.assertEqual(reference.header.frame_id, "xystage_base")
        for p in reference.points:
            radius = math.hypot(p.x - CENTRE, p.y - CENTRE)
            self.assertAlmostEqual(radius, MAGNIFICATION * 10e-6, delta=1e-9)   # 10 um drawn as 10 mm

    def test_actual_path_shows_the_error_magnified_once_more(self):
        actual = self.by_id(1)
        # fake: |p| = 0.998 r about the centre, lagging 1e-4 s at 4 Hz -> error ~ r sqrt(0.002^2 + (2 pi 4e-4)^2)
        radii = [math.hypot(p.x - CENTRE, p.y - CENTRE) for p in actual.points]
        error = 10e-6 * math.hypot(0.002, 2 * math.pi * 4 * 1e-4)
        drawn = MAGNIFICATION * ERROR_MAGNIFICATION * error
        self.assertGreater(len(radii), 50)
        for radius in radii:
            # the drawn point is reference + 100 x error: off the reference circle by up to `drawn`
            self.assertLess(abs(radius - MAGNIFICATION * 10e-6), drawn * 1.01)
        self.assertGreater(max(abs(r - MAGNIFICATION * 10e-6) for r in radii), 0.1 * drawn)

    def test_text_states_errors_in_nm_and_the_factors(self):
        text = self.by_id(2)
        self.assertEqual(text.type, Marker.TEXT_VIEW_FACING)
        self.assertIn("nm", text.text)
        self.assertIn("x1000", text.text)
        self.assertIn("x100", text.text)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "viz_markers", VizMarkersTest, sys.argv)
