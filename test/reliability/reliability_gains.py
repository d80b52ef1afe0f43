#!/usr/bin/python3
"""rostest (issue 11 items 2a, 2c): gains offered through dynamic_reconfigure are refused when they are not finite,
outside their range (not clamped), or leave too little margin on the nominal plant; after a refusal the server's
config (what `dynparam get` shows) is the set in force. Then a valid change is taken and the stage still moves."""
import math
import sys
import unittest

import rospy
import rostest
from dynamic_reconfigure.client import Client

import stage_testing as st

CONTROLLER = st.NS + "/controller"


class Gains(unittest.TestCase):
    def test_bad_gains_are_refused_and_the_gains_in_force_are_shown(self):
        tally = st.Tally("gain check")
        client = Client(CONTROLLER, timeout=60)
        before = client.get_configuration(timeout=10)
        keys = ("x_kp", "x_ki", "y_kp", "y_ki", "x_notch1_frequency", "x_notch1_width")
        cases = [
            ("x kp 1e9, ki 1e12 (1.7 dB gain margin)", {"x_kp": 1.0e9, "x_ki": 1.0e12}),
            ("y kp 1e9, ki 1e12 (unstable)", {"y_kp": 1.0e9, "y_ki": 1.0e12}),
            ("x kp NaN", {"x_kp": float("nan")}),
            ("x ki +inf", {"x_ki": float("inf")}),
            ("y kp -inf", {"y_kp": float("-inf")}),
            ("x kp -5 (was clamped to 0)", {"x_kp": -5.0}),
            ("x kp 2e9 (was clamped to 1e9)", {"x_kp": 2.0e9}),
            ("x notch1 at 300 Hz, width 0.01 Hz", {"x_notch1_frequency": 300.0, "x_notch1_width": 0.01}),
        ]
        for label, change in cases:
            echoed = client.update_configuration(change)
            shown = client.get_configuration(timeout=10)
            same = all(echoed[k] == before[k] and shown[k] == before[k] for k in keys)
            tally.case(label, same, "" if same else
                       f"echoed {[echoed[k] for k in keys]}, shown {[shown[k] for k in keys]}, "
                       f"in force {[before[k] for k in keys]}")
        # A reasonable change is taken, and a step still runs with it.
        softer = {"x_kp": 0.5 * before["x_kp"], "x_ki": 0.5 * before["x_ki"]}
        echoed = client.update_configuration(softer)
        taken = math.isclose(echoed["x_kp"], softer["x_kp"], rel_tol=1e-9)
        state, r = st.run_goal(st.trajectory_client(), st.step_goal(x=15e-6, y=15e-6, duration=0.1))
        tally.case("x kp, ki halved", taken and state == "SUCCEEDED",
                   f"taken {taken}, step {state} {r.error_string if r else ''!r}")
        client.update_configuration({"x_kp": before["x_kp"], "x_ki": before["x_ki"]})
        tally.summary(len(st.dead_nodes(names=(st.NS + "/manager",))))
        self.assertFalse(tally.failures, tally.failures)


if __name__ == "__main__":
    rospy.init_node("reliability_gains", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_gains", Gains, sys.argv)
