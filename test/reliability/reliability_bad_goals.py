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


# Valid templates: each bad case breaks one field of one of these (the test first shows that every
# template itself succeeds, so a refusal is caused by the broken field and nothing else).
STEP = dict(type=TrajectoryGoal.STEP, axes=TrajectoryGoal.AXIS_XY, target=[20e-6, 20e-6], duration=0.02)
SINE = dict(type=TrajectoryGoal.SINE, axes=TrajectoryGoal.AXIS_X, amplitude=2.5e-6, frequency=10.0, cycles=3,
            settling_cycles=1)
TRI = dict(SINE, type=TrajectoryGoal.TRIANGLE)
CIRCLE = dict(type=TrajectoryGoal.CIRCLE, axes=TrajectoryGoal.AXIS_XY, amplitude=10e-6, speed=62.8e-6, cycles=2,
              settling_cycles=1)
STAIR = dict(type=TrajectoryGoal.STAIRCASE, axes=TrajectoryGoal.AXIS_X, step_height=3e-9, step_count=4,
             step_dwell=0.01)
TEMPLATES = [("step", STEP), ("sine", SINE), ("triangle", TRI), ("circle", CIRCLE), ("staircase", STAIR)]

# (label, goal, a word the reason must contain): each must be refused with INVALID_GOAL before anything moves.
BAD_GOALS = [
    ("empty goal (every field zero)", TrajectoryGoal(), "mode"),
    ("step beyond travel (42 um)", goal(**dict(STEP, target=[42e-6, 20e-6])), "travel"),
    ("step below travel (-1 um)", goal(**dict(STEP, target=[20e-6, -1e-6])), "travel"),
    ("step target huge (1e300 m)", goal(**dict(STEP, target=[1e300, 20e-6])), "travel"),
    ("step target NaN", goal(**dict(STEP, target=[NAN, 20e-6])), "target[0]"),
    ("step target inf", goal(**dict(STEP, target=[20e-6, INF])), "target[1]"),
    ("step target -inf", goal(**dict(STEP, target=[-INF, 20e-6])), "target[0]"),
    ("step duration negative", goal(**dict(STEP, duration=-1.0)), "duration"),
    ("step duration NaN", goal(**dict(STEP, duration=NAN)), "duration"),
    ("step duration huge (1e9 s)", goal(**dict(STEP, duration=1e9)), "max_duration"),
    ("unknown type 9", goal(**dict(STEP, type=9)), "type"),
    ("unknown mode 7", goal(**dict(STEP, mode=7)), "mode"),
    ("mode OFF", goal(**dict(STEP, mode=ControllerMode.OFF)), "mode"),
    ("no axes", goal(**dict(STEP, axes=0)), "axes"),
    ("unknown axes bit", goal(**dict(STEP, axes=4)), "axes"),
    ("approach_time negative", goal(**dict(STEP, approach_time=-0.1)), "approach_time"),
    ("approach_time NaN", goal(**dict(STEP, approach_time=NAN)), "approach_time"),
    ("approach_time huge (1e6 s)", goal(**dict(SINE, approach_time=1e6)), "max_duration"),
    ("staircase leaves travel", goal(**dict(STAIR, target=[40.9e-6, 20e-6], step_height=1e-6)), "travel"),
    ("staircase step_height NaN", goal(**dict(STAIR, step_height=NAN)), "step_height"),
    ("staircase step_count zero", goal(**dict(STAIR, step_count=0)), "step_count"),
    ("staircase step_dwell zero", goal(**dict(STAIR, step_dwell=0.0)), "step_dwell"),
    ("staircase step_dwell below two samples", goal(**dict(STAIR, step_dwell=5e-5)), "step_dwell"),
    ("staircase step_dwell negative", goal(**dict(STAIR, step_dwell=-0.01)), "step_dwell"),
    ("staircase step_count huge", goal(**dict(STAIR, step_count=4000000000)), "max_duration"),
    ("sine amplitude zero", goal(**dict(SINE, amplitude=0.0)), "amplitude"),
    ("sine amplitude NaN", goal(**dict(SINE, amplitude=NAN)), "amplitude"),
    ("sine amplitude negative", goal(**dict(SINE, amplitude=-1e-6)), "amplitude"),
    ("sine leaves travel", goal(**dict(SINE, amplitude=25e-6)), "travel"),
    ("sine offset inf", goal(**dict(SINE, offset=[INF, 20e-6])), "offset[0]"),
    ("sine frequency zero", goal(**dict(SINE, frequency=0.0)), "frequency"),
    ("sine frequency negative", goal(**dict(SINE, frequency=-10.0)), "frequency"),
    ("sine frequency NaN", goal(**dict(SINE, frequency=NAN)), "frequency"),
    ("sine frequency above Nyquist (15 kHz)", goal(**dict(SINE, frequency=15000.0)), "max_frequency"),
    ("sine inside travel but beyond 0-10 V (2-38 um)", goal(**dict(SINE, amplitude=18e-6, frequency=1.0)),
     "amplifier input"),
    ("sine cycles huge", goal(**dict(SINE, cycles=4000000000)), "max_duration"),
    ("sine settling_cycles not below cycles", goal(**dict(SINE, settling_cycles=3)), "settling_cycles"),
    ("triangle frequency too fast (5 kHz)", goal(**dict(TRI, frequency=5000.0)), "max_frequency"),
    ("triangle harmonics huge", goal(**dict(TRI, harmonics=100000000)), "harmonic"),
    ("circle on one axis", goal(**dict(CIRCLE, axes=TrajectoryGoal.AXIS_X)), "axes"),
    ("circle radius beyond travel", goal(**dict(CIRCLE, amplitude=25e-6)), "travel"),
    ("circle speed NaN", goal(**dict(CIRCLE, speed=NAN)), "speed"),
    ("circle speed 1 m/s", goal(**dict(CIRCLE, speed=1.0)), "max_frequency"),
    ("circle speed negative", goal(**dict(CIRCLE, speed=-1e-4)), "speed"),
    ("circle direction 5", goal(**dict(CIRCLE, direction=5)), "direction"),
]


class BadGoals(unittest.TestCase):
    def setUp(self):
        self.state = st.StateWatcher()
        self.client = st.trajectory_client()
        self.state.wait_alive()

    def test_every_bad_goal_is_refused_with_a_reason_and_nothing_moves(self):
        tally = st.Tally("bad goals")
        # Given: every template the bad cases are made from is itself a goal that succeeds
        for label, fields in TEMPLATES:
            state, result = st.run_goal(self.client, goal(**fields))
            tally.case(f"template {label} succeeds", state == "SUCCEEDED",
                       f"-> {state}: {result.error_string if result else 'no result'}")
        # and the stage holding at a known point: from here on, every state's reference is compared with it
        ok_state, _ = st.run_goal(self.client, goal(**STEP))
        self.assertEqual(ok_state, "SUCCEEDED")
        self.state.watch_hold(STEP["target"])
        for label, bad, word in BAD_GOALS:
            self.state.max_hold_deviation = 0.0
            state, result = st.run_goal(self.client, bad, timeout=30.0)
            # states up to 20 ms of loop time past the refusal (the client's clock lags the loop's, never leads); the
            # idle stage runs that long when asked
            st.advance(0.05)
            self.state.wait_past(rospy.Time.now() + rospy.Duration(0.02))
            moved = self.state.max_hold_deviation
            reason = result.error_string if result is not None else "no result"
            refused = state in ("REJECTED", "ABORTED") and result is not None \
                and result.error_code == TrajectoryResult.INVALID_GOAL
            still = moved < 1e-12
            tally.case(label, refused and still and word in reason,
                       f"-> {state}: {reason}" + ("" if still else f" (the reference moved {moved * 1e9:.3f} nm)") +
                       ("" if word in reason else f" (the reason does not say '{word}')"))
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
