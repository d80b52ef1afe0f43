#!/usr/bin/python3
"""rostest (tests/viz_markers.test): stage_viz turns <ns>/state into magnified path markers. Fed by
fake_stage_state.py (a 10 um circle whose measurement lags); checks where the points are drawn, and (in
/xystage_ended, a goal that ends after 3 s, 0.5 s trail) that the finished goal's path stays drawn."""
import math
import sys
import unittest

import rospy
from visualization_msgs.msg import Marker, MarkerArray

CENTRE = 20.5e-6
MAGNIFICATION = 1000.0      # as set in viz_markers.test
ERROR_MAGNIFICATION = 100.0
ENDED_TRAIL_POINTS = 100    # 0.5 s of history at the 200 Hz state rate (viz_markers.test)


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


    def test_finished_goals_path_stays_drawn_until_the_next_goal(self):
        idle = None
        for _ in range(100):   # the fake's goal ends 3 s after it starts
            markers = rospy.wait_for_message("/xystage_ended/markers", MarkerArray, timeout=10.0)
            if "idle" in [m for m in markers.markers if m.id == 2][0].text:
                idle = markers
                break
        self.assertIsNotNone(idle, "stage_viz never said the goal ended")
        rospy.sleep(1.0)       # 2 trail lengths of resting states later
        later = rospy.wait_for_message("/xystage_ended/markers", MarkerArray, timeout=10.0)
        for markers in (idle, later):
            reference = [m for m in markers.markers if m.id == 0][0]
            self.assertEqual(reference.action, Marker.ADD)
            # the circle's last 0.5 s (two turns at 4 Hz), not the resting point repeated
            self.assertGreater(len(reference.points), 0.9 * ENDED_TRAIL_POINTS)
            self.assertLessEqual(len(reference.points), ENDED_TRAIL_POINTS)
            distinct = {(round(p.x, 7), round(p.y, 7)) for p in reference.points}
            self.assertGreater(len(distinct), 0.45 * ENDED_TRAIL_POINTS)
            for p in reference.points:
                self.assertAlmostEqual(math.hypot(p.x - CENTRE, p.y - CENTRE), MAGNIFICATION * 10e-6, delta=1e-9)
        self.assertEqual([(p.x, p.y) for p in [m for m in idle.markers if m.id == 0][0].points],
                         [(p.x, p.y) for p in [m for m in later.markers if m.id == 0][0].points])


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "viz_markers", VizMarkersTest, sys.argv)
