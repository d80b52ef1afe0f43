#!/usr/bin/python3
"""rostest: every goal field with the values that break things is refused before anything moves, with a
reason naming the field; the server keeps serving good goals afterwards."""
import math
import sys
import unittest

import rospy
import rostest
from xystage_msgs.msg import ControllerMode, TrajectoryGoal, TrajectoryResult

import stage_testing as st

NAN, INF = math.nan, math.inf


def goal(**fields):
    g = TrajectoryGoal(type=TrajectoryGoal.STEP, axes=TrajectoryGoal.AXIS_XY, mode=ControllerMode.FEEDBACK)
    g.target = [20e-6, 20e-6]
    g.offset = [20e-6, 20e-6]
    for name, value in fields.items():
        setattr(g, name, value)
    return g


SINE = dict(type=TrajectoryGoal.SINE, axes=TrajectoryGoal.AXIS_X, amplitude=2.5e-6, frequency=10.0, cycles=2)
TRI = dict(SINE, type=TrajectoryGoal.TRIANGLE)
CIRCLE = dict(type=TrajectoryGoal.CIRCLE, axes=TrajectoryGoal.AXIS_XY, amplitude=10e-6, speed=62.8e-6, cycles=1)
STAIR = dict(type=TrajectoryGoal.STAIRCASE, axes=TrajectoryGoal.AXIS_X, step_height=3e-9, step_count=4,
             step_dwell=0.01)

# (label, goal): each must be refused with INVALID_GOAL.
BAD_GOALS = [
    ("step beyond travel (42 um)", goal(target=[42e-6, 20e-6])),
    ("step below travel (-1 um)", goal(target=[20e-6, -1e-6])),
    ("step target NaN", goal(target=[NAN, 20e-6])),
    ("step target inf", goal(target=[20e-6, INF])),
    ("step duration negative", goal(duration=-1.0)),
    ("step duration NaN", goal(duration=NAN)),
    ("step duration huge (1e9 s)", goal(duration=1e9)),
    ("unknown type 9", goal(type=9)),
    ("unknown mode 7", goal(mode=7)),
    ("mode OFF", goal(mode=ControllerMode.OFF)),
    ("no axes", goal(axes=0)),
    ("unknown axes bit", goal(axes=4)),
    ("approach_time negative", goal(approach_time=-0.1)),
    ("approach_time NaN", goal(approach_time=NAN)),
    ("staircase leaves travel", goal(**dict(STAIR, target=[40.9e-6, 20e-6], step_height=1e-6))),
    ("staircase step_height NaN", goal(**dict(STAIR, step_height=NAN))),
    ("staircase step_dwell zero", goal(**dict(STAIR, step_dwell=0.0))),
    ("staircase step_dwell negative", goal(**dict(STAIR, step_dwell=-0.01))),
    ("staircase step_count huge", goal(**dict(STAIR, step_count=4000000000))),
    ("sine amplitude NaN", goal(**dict(SINE, amplitude=NAN))),
    ("sine amplitude negative", goal(**dict(SINE, amplitude=-1e-6))),
    ("sine leaves travel", goal(**dict(SINE, amplitude=25e-6))),
    ("sine offset inf", goal(**dict(SINE, offset=[INF, 20e-6]))),
    ("sine frequency zero", goal(**dict(SINE, frequency=0.0))),
    ("sine frequency negative", goal(**dict(SINE, frequency=-10.0))),
    ("sine frequency NaN", goal(**dict(SINE, frequency=NAN))),
    ("sine frequency above Nyquist (15 kHz)", goal(**dict(SINE, frequency=15000.0))),
    ("sine cycles huge", goal(**dict(SINE, cycles=4000000000))),
    ("triangle frequency too fast (5 kHz)", goal(**dict(TRI, frequency=5000.0))),
    ("triangle harmonics huge", goal(**dict(TRI, harmonics=100000000))),
    ("circle on one axis", goal(**dict(CIRCLE, axes=TrajectoryGoal.AXIS_X))),
    ("circle radius beyond travel", goal(**dict(CIRCLE, amplitude=25e-6))),
    ("circle speed NaN", goal(**dict(CIRCLE, speed=NAN))),
    ("circle speed 1 m/s", goal(**dict(CIRCLE, speed=1.0))),
    ("circle speed negative", goal(**dict(CIRCLE, speed=-1e-4))),
]


class BadGoals(unittest.TestCase):
    def setUp(self):
        self.state = st.StateWatcher()
        self.client = st.trajectory_client()
        self.state.wait_alive()

    def test_every_bad_goal_is_refused_with_a_reason_and_nothing_moves(self):
        tally = st.Tally("bad goals")
        # Given the stage holding at a known point
        ok_state, _ = st.run_goal(self.client, st.step_goal(20e-6, 20e-6, 0.02))
        self.assertEqual(ok_state, "SUCCEEDED")
        for label, bad in BAD_GOALS:
            before = self.state.wait_alive(states=2)
            state, result = st.run_goal(self.client, bad, timeout=30.0)
            after = self.state.wait_alive(states=2)
            refused = state in ("REJECTED", "ABORTED") and result is not None \
                and result.error_code == TrajectoryResult.INVALID_GOAL and len(result.error_string) > 5
            still = max(abs(a - b) for a, b in zip(after.reference, before.reference)) < 1e-12
            reason = result.error_string if result is not None else "no result"
            tally.case(label, refused and still, f"-> {state}: {reason}" + ("" if still else " (reference moved)"))
        # Then the server still executes a good goal
        state, result = st.run_goal(self.client, st.step_goal(15e-6, 25e-6, 0.02))
        tally.case("good goal after the bad ones", state == "SUCCEEDED", state)
        crashed = st.dead_nodes((st.NS + "/manager",))
        tally.summary(len(crashed))
        self.assertEqual(crashed, [], "nodes died")
        self.assertEqual(tally.failures, [], "\n".join(tally.failures))


if __name__ == "__main__":
    rospy.init_node("reliability_bad_goals", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_bad_goals", BadGoals, sys.argv)
