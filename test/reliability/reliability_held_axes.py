#!/usr/bin/python3
"""rostest: the axis a goal does not move (not in `axes`) is held in closed loop whatever the
goal's mode, and its error is measured and reported: the result's max/rms_tracking_error of the held axis are
its reference - position over the result's window (recomputed here from the recorded SampleBlocks), the
feedback carries its running figures, its step figures stay zero. SATURATED_X is raised in the samples where
the controller's own output sits at its 0 / 10 V limit (the edge of a 20 um step drives the PI there).

Cases, on a stack brought up by stage.launch (lockstep, simulator with its cross coupling, hysteresis, creep and
sensor noise): a 20 um X step from (10, 20) um in FEEDBACK (the Y cross-coupling error), then a FEEDFORWARD 10 Hz
X sine (Y must stay within HELD_BOUND of its reference; it drifted 460 nm open loop before the fix). And a held axis
whose command sits on a rail (Y at 0 um: 0 V) is not regulated: the result and the feedback say so instead of giving
a cross-coupling figure. First of all: after bring-up the controller has taken the stage to its home, off the rails."""
import collections
import math
import sys
import threading
import unittest

import rospy
import rostest
from xystage_msgs.msg import ControllerMode, FaultFlags, SampleBlock, StageState, TrajectoryGoal

import stage_testing as st

# m: |reference - position| of the held Y axis during the whole FEEDFORWARD X sine (approach included): sensor
# noise (1 nm rms, so ~5 nm peaks over 60 000 samples), the X -> Y coupling the Y loop leaves and the ADC's 0.6 nm
# step. Measured: see docs/reliability.md; before the fix Y ran open loop on its static inverse and drifted 460 nm.
HELD_BOUND = 25e-9
# m: the server's MTE/RMSTE against ours from the same samples (the same sums, in float64).
METRIC_TOLERANCE = 1e-13
# m: a held axis's MTE is nonzero (cross-coupling and noise); a result that reports zero for it fails here.
MIN_HELD_ERROR = 1e-9
STEP_FROM, STEP_TO = (10e-6, 20e-6), 30e-6   # m: a 20 um X step, Y held at 20 um
HOME_TOLERANCE = 50e-9     # m: held at home in FEEDBACK, within the sensor noise's peaks


class Recorder:
    """The SampleBlocks of the last ~30 s of loop time, and the samples of an index range from them."""

    def __init__(self):
        self.lock = threading.Lock()
        self.blocks = collections.deque(maxlen=3000)
        self.sub = rospy.Subscriber(st.NS + "/samples", SampleBlock, self.on_block, queue_size=3000, tcp_nodelay=True)

    def on_block(self, msg):
        with self.lock:
            self.blocks.append(msg)

    def last_index(self):
        with self.lock:
            return self.blocks[-1].first_index + self.blocks[-1].count - 1 if self.blocks else 0

    def samples(self, first, last):
        """{index: (reference (x, y), position (x, y), command_x, mode_y, flags)} for first..last; missing indices
        are absent (the caller checks)."""
        out = {}
        with self.lock:
            blocks = [b for b in self.blocks if b.first_index <= last and b.first_index + b.count > first]
        for b in blocks:
            for k in range(b.count):
                i = b.first_index + k
                if first <= i <= last:
                    out[i] = ((b.reference_x[k], b.reference_y[k]), (b.position_x[k], b.position_y[k]),
                              b.command_x[k], b.mode_y[k], b.flags[k])
        return out


def errors(samples, axis):
    """(max |e|, rms e) of e = reference - position on `axis`, in index order."""
    es = [samples[i][0][axis] - samples[i][1][axis] for i in sorted(samples)]
    return max(abs(e) for e in es), math.sqrt(sum(e * e for e in es) / len(es))


class HeldAxes(unittest.TestCase):
    def setUp(self):
        self.recorder = Recorder()
        self.client = st.trajectory_client()
        # A lockstep loop paused while idle publishes no block: ask it for a little loop time.
        st.advance(0.05)
        st.wait_for(lambda: self.recorder.last_index() > 0, 30.0, "samples on " + st.NS + "/samples")
        self.tally = st.Tally("held axes")

    def run_recorded(self, goal):
        """Run goal with its feedback kept; wait for its result and for its samples (the window and 100 after)."""
        feedback = []
        self.client.send_goal(goal, feedback_cb=feedback.append)
        st.wait_for(lambda: self.client.get_state() in st.TERMINAL_STATES and self.client.get_result() is not None,
                    120.0, "the goal to end and its result to arrive")   # status and result: two topics
        state, r = st.TERMINAL_STATES[self.client.get_state()], self.client.get_result()
        if state == "SUCCEEDED":
            st.advance(0.02)  # the 100 samples after the window: loop time of an idle stage
            st.wait_for(lambda: self.recorder.last_index() > r.window_last_index + 100, 30.0, "the goal's samples")
        return state, r, feedback

    def check_window(self, label, r, window):
        """The result's figures of both axes against ours over its window."""
        expected = r.window_last_index - r.window_first_index + 1
        self.tally.case(f"{label}: every sample of the window recorded", len(window) == expected == r.sample_count,
                        f"{len(window)} of {expected} (result: {r.sample_count})")
        if len(window) != expected:
            return None
        figures = [errors(window, axis) for axis in (0, 1)]
        for axis, name in enumerate("XY"):
            mte, rmste = figures[axis]
            self.tally.case(f"{label}: {name} MTE and RMSTE equal the recomputation",
                            abs(r.max_tracking_error[axis] - mte) <= METRIC_TOLERANCE
                            and abs(r.rms_tracking_error[axis] - rmste) <= METRIC_TOLERANCE,
                            f"server {r.max_tracking_error[axis] * 1e9:.3f} / {r.rms_tracking_error[axis] * 1e9:.3f} nm, "
                            f"recomputed {mte * 1e9:.3f} / {rmste * 1e9:.3f} nm")
        return figures

    def test_0_after_bring_up_the_stage_is_at_home_not_on_a_rail(self):
        # Given the stack just brought up (the loop starts with 0 V on both axes), Then the controller has taken the
        # stage smoothly to home/position of controller.yaml: idle there, in FEEDBACK, neither axis saturated
        home = rospy.get_param(st.NS + "/controller/home/position")
        states = []
        sub = rospy.Subscriber(st.NS + "/state", StageState, states.append, queue_size=50)

        def at_home():
            s = states[-1] if states else None
            return s is not None and not s.active_goal and not any(s.saturated) and all(
                abs(s.position[a] - home[a]) < HOME_TOLERANCE for a in (0, 1))
        try:
            st.wait_for(at_home, 30.0, "the stage at home after bring-up")
            ok = True
        except st.WaitTimeout:
            ok = False
        sub.unregister()
        last = states[-1] if states else None
        self.tally.case("after bring-up: at home, not saturated", ok,
                        f"home {[h * 1e6 for h in home]} um, state position "
                        f"{[round(p * 1e6, 4) for p in last.position] if last else None} um, saturated "
                        f"{list(last.saturated) if last else None}, modes {list(last.mode) if last else None}")
        self.assertEqual(self.tally.failures, [], "\n".join(self.tally.failures))

    def test_a_held_axis_on_its_rail_is_reported_not_regulated(self):
        # Given Y at 0 um, where its command sits on the 0 V rail (the state a stage brought up at (0, 0) is in)
        state, _ = st.run_goal(self.client, st.step_goal(10e-6, 0.0, duration=0.05))
        self.tally.case("move to (10, 0) um", state == "SUCCEEDED", state)
        # When X steps, Y held
        state, r, feedback = self.run_recorded(st.step_goal(15e-6, 0.0, duration=0.5, axes=TrajectoryGoal.AXIS_X))
        self.tally.case("X step with Y on its rail succeeds", state == "SUCCEEDED", f"{state}: {r.error_string}")
        rail = "Y held at the 0 V rail: not regulated"
        if state == "SUCCEEDED":
            # Then the result and the feedback say so, and give Y no cross-coupling figure (NaN)
            self.tally.case("result: Y is not regulated, no figure",
                            r.axis_note[1].startswith(rail) and math.isnan(r.max_tracking_error[1])
                            and math.isnan(r.rms_tracking_error[1]) and r.saturated_fraction[1] > 0.0,
                            f"note {r.axis_note[1]!r}, Y MTE {r.max_tracking_error[1]}, saturated "
                            f"{r.saturated_fraction[1]:.3f} of the window")
            self.tally.case("result: X keeps its figures", r.axis_note[0] == "" and
                            math.isfinite(r.max_tracking_error[0]), f"note {r.axis_note[0]!r}")
            notes = [f.axis_note[1] for f in feedback]
            self.tally.case("feedback: Y is not regulated", bool(notes) and notes[-1].startswith(rail),
                            f"{len(notes)} feedbacks, notes {sorted(set(notes))}")
            from xystage_bringup.action_client import format_result
            text = format_result(self.client.get_state(), r, st.step_goal(15e-6, 0.0, axes=TrajectoryGoal.AXIS_X))
            self.tally.case("stage_client prints it", f"Y: no figure: {rail}" in text and "nan" not in text.lower(),
                            text.replace("\n", " | "))
            print(f"[reliability] held axes: Y on its rail during an X step: {r.axis_note[1]!r}", flush=True)
        self.assertEqual(self.tally.failures, [], "\n".join(self.tally.failures))

    def test_held_axis_is_regulated_and_its_error_reported(self):
        # Given the stage at (10, 20) um
        state, _ = st.run_goal(self.client, st.step_goal(*STEP_FROM, duration=0.05))
        self.tally.case("move to the start point", state == "SUCCEEDED", state)

        # When X steps 20 um in FEEDBACK, Y held
        goal = st.step_goal(STEP_TO, STEP_FROM[1], duration=1.0, axes=TrajectoryGoal.AXIS_X)  # >= 1 feedback
        state, r, feedback = self.run_recorded(goal)
        self.tally.case("20 um X step succeeds", state == "SUCCEEDED", f"{state}: {r.error_string}")
        step_mte = float("nan")
        if state == "SUCCEEDED":
            window = self.recorder.samples(r.window_first_index, r.window_last_index)
            figures = self.check_window("X step", r, window)
            step_mte = r.max_tracking_error[1]
            # Then Y's error is reported (cross-coupling), not zero, and it has no step figures
            self.tally.case("X step: Y MTE and RMSTE > 0 (the cross-coupling is reported)",
                            r.max_tracking_error[1] > MIN_HELD_ERROR and r.rms_tracking_error[1] > 0.0,
                            f"Y MTE {r.max_tracking_error[1] * 1e9:.2f} nm, RMSTE {r.rms_tracking_error[1] * 1e9:.3f} nm")
            print(f"[reliability] held axes: Y cross-coupling during the 20 um X step: MTE "
                  f"{r.max_tracking_error[1] * 1e9:.2f} nm, RMSTE {r.rms_tracking_error[1] * 1e9:.3f} nm", flush=True)
            self.tally.case("X step: Y step figures stay zero",
                            all(getattr(r, f)[1] == 0.0 for f in ("rise_time", "overshoot", "settling_time",
                                                                  "steady_state_error", "time_constant")),
                            f"rise {r.rise_time[1]}, settling {r.settling_time[1]}, ss {r.steady_state_error[1]}")
            running = [f.max_tracking_error[1] for f in feedback]
            self.tally.case("X step: the feedback's running Y MTE is > 0 and never beyond the result's",
                            bool(running) and max(running) > 0.0
                            and max(running) <= r.max_tracking_error[1] + METRIC_TOLERANCE,
                            f"{len(running)} feedbacks, largest {max(running, default=0.0) * 1e9:.2f} nm")
            self.tally.case("X step: Y runs in FEEDBACK", figures is not None and
                            all(s[3] == ControllerMode.FEEDBACK for s in window.values()), "")
            move = self.recorder.samples(r.trajectory_first_index, r.window_last_index)
            saturated = [s for s in move.values() if s[4] & FaultFlags.SATURATED_X]
            # The written command reaches the rail through the driver's slew limit (1 V per sample): a flagged
            # sample is at 0 / 10 V or slew-limited on its way there.
            self.tally.case("X step: SATURATED_X raised while the controller's output sits at 0 / 10 V",
                            len(saturated) > 0 and all(s[2] <= 0.0 or s[2] >= 10.0 or s[4] & FaultFlags.SLEW_LIMITED
                                                       for s in saturated),
                            f"{len(saturated)} samples flagged, commands {sorted({round(s[2], 3) for s in saturated})}")

        # When X runs a FEEDFORWARD 10 Hz sine (open loop on X by request), Y held
        goal = st.sine_goal(amplitude=2.5e-6, frequency=10.0, cycles=14, offset=(20e-6, STEP_FROM[1]),
                            mode=ControllerMode.FEEDFORWARD, axes=TrajectoryGoal.AXIS_X)
        state, r, _ = self.run_recorded(goal)
        self.tally.case("FEEDFORWARD X sine succeeds", state == "SUCCEEDED", f"{state}: {r.error_string}")
        drift = float("nan")
        if state == "SUCCEEDED":
            self.check_window("FEEDFORWARD sine", r, self.recorder.samples(r.window_first_index, r.window_last_index))
            move = self.recorder.samples(r.trajectory_first_index, r.window_last_index)
            complete = len(move) == r.window_last_index - r.trajectory_first_index + 1
            drift = max(abs(s[0][1] - s[1][1]) for s in move.values()) if move else float("nan")
            modes = sorted({s[3] for s in move.values()})
            # Then Y stays at its reference in closed loop
            self.tally.case(f"FEEDFORWARD sine: held Y within {HELD_BOUND * 1e9:.0f} nm of its reference, in closed loop",
                            complete and drift <= HELD_BOUND and modes == [ControllerMode.FEEDFORWARD_FEEDBACK],
                            f"max |Y error| {drift * 1e9:.2f} nm over {len(move)} samples, Y modes {modes}")
            print(f"[reliability] held axes: Y held during the FEEDFORWARD X sine: max |error| {drift * 1e9:.2f} nm, "
                  f"result MTE {r.max_tracking_error[1] * 1e9:.2f} nm", flush=True)
        crashed = st.dead_nodes((st.NS + "/manager",))
        self.tally.summary(len(crashed), f", Y MTE {step_mte * 1e9:.1f} nm during the 20 um X step, Y held within "
                                         f"{drift * 1e9:.1f} nm during the FEEDFORWARD X sine")
        self.assertEqual(crashed, [])
        self.assertEqual(self.tally.failures, [], "\n".join(self.tally.failures))


if __name__ == "__main__":
    rospy.init_node("reliability_held_axes", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_held_axes", HeldAxes, sys.argv)
