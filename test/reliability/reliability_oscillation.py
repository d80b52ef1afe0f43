#!/usr/bin/python3
"""rostest: gains inside dynamic_reconfigure's ranges that make the X loop unstable (kp 1e9 V/m,
ki 1e12 V/(m s)), set while a goal runs, make the command chatter between the rails; the safety layer latches
OSCILLATION, the goal aborts with FAULT naming it, the state and diagnostics show it, and with the nominal gains
back a reset brings the stage back."""
import sys
import time
import unittest

import dynamic_reconfigure.client
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from xystage_msgs.msg import FaultFlags, StageState, TrajectoryResult
from xystage_msgs.srv import ResetFault

import stage_testing as st

UNSTABLE = {"x_kp": 1.0e9, "x_ki": 1.0e12}  # V/m, V/(m s): the top of Gains.cfg's ranges
# s of loop time from the first state after dynamic_reconfigure answered (the gains are in force by then) to the first
# state showing OSCILLATION. Measured from the request instead, the bound would hold the service round trip at
# lockstep speed (5x the wall: 0.375 s of wall on a loaded machine read 1.9 s); the sample-exact detection time
# is xystage_control's test_control_simulator (under 50 ms).
DETECTION_BOUND = 0.5


class Oscillation(unittest.TestCase):
    def setUp(self):
        self.state = st.StateWatcher()
        self.client = st.trajectory_client()
        self.diagnostics = []
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.diagnostics.append, queue_size=100)
        self.first_oscillation = None
        rospy.Subscriber(st.NS + "/state", StageState, self.on_state, queue_size=100)
        rospy.wait_for_service(st.NS + "/driver/reset_fault", timeout=60)
        self.reset = rospy.ServiceProxy(st.NS + "/driver/reset_fault", ResetFault)
        self.gains = dynamic_reconfigure.client.Client(st.NS + "/controller", timeout=60)
        self.state.wait_alive()

    def on_state(self, msg):
        if self.first_oscillation is None and msg.fault_flags & FaultFlags.OSCILLATION:
            self.first_oscillation = msg.header.stamp

    def test_unstable_gains_during_a_goal_latch_oscillation_and_abort_it(self):
        tally = st.Tally("oscillation")
        nominal = {key: self.gains.get_configuration(timeout=30)[key] for key in UNSTABLE}
        # Given a 20 s goal running (1 Hz sine on X)
        progress = [0.0]
        self.client.send_goal(st.sine_goal(amplitude=2e-6, frequency=1.0, cycles=20),
                              feedback_cb=lambda f: progress.__setitem__(0, f.progress))
        st.wait_for(lambda: progress[0] > 0.05, 60.0, "the goal to start moving")
        first_diag = len(self.diagnostics)
        # When the unstable gains are set through dynamic_reconfigure
        before = self.state.latest.header.stamp
        applied = self.gains.update_configuration(UNSTABLE)
        answered = self.state.wait_alive(states=1).header.stamp
        tally.case("unstable gains accepted by dynamic_reconfigure (inside its ranges)",
                   all(applied[k] == v for k, v in UNSTABLE.items()), str({k: applied[k] for k in UNSTABLE}))
        # Then the goal aborts with FAULT naming OSCILLATION, well before its 20 s
        st.wait_for(lambda: self.client.get_state() in st.TERMINAL_STATES and self.client.get_result() is not None,
                    60.0, "the goal to end and its result to arrive")  # status and result: two topics
        result = self.client.get_result()
        end = st.TERMINAL_STATES[self.client.get_state()]
        tally.case("goal aborted with FAULT and a reason naming OSCILLATION",
                   end == "ABORTED" and result is not None and result.error_code == TrajectoryResult.FAULT
                   and "OSCILLATION" in result.error_string,
                   f"{end}: {result.error_string if result is not None else 'no result'}")
        shown = self.wait_oscillation()
        detection = (shown - answered).to_sec() if shown is not None else float("inf")
        since_request = (shown - before).to_sec() if shown is not None else float("inf")
        print(f"[reliability] oscillation: OSCILLATION in the state {detection * 1e3:.1f} ms of loop time after the "
              f"gains were in force ({since_request * 1e3:.1f} ms after they were requested)", flush=True)
        tally.case(f"OSCILLATION in the state within {DETECTION_BOUND} s of loop time of the gains in force",
                   detection < DETECTION_BOUND, f"{detection:.3f} s")
        safe = self.state_shows(lambda f: f & FaultFlags.SAFE_STATE and f & FaultFlags.OSCILLATION)
        held = self.state.wait_alive(states=5).command
        later = self.state.wait_alive(states=20).command
        tally.case("state shows OSCILLATION|SAFE_STATE and the output holds", safe and list(held) == list(later),
                   f"flags 0x{self.state.latest.fault_flags:x}, command {held[0]:.3f} then {later[0]:.3f} V")
        time.sleep(1.5)  # diagnostics are published at ~1 Hz
        named = any(status.level == DiagnosticStatus.ERROR and "OSCILLATION" in status.message
                    for array in self.diagnostics[first_diag:] for status in array.status)
        tally.case("diagnostics ERROR naming OSCILLATION", named, "")
        # And with the nominal gains back, a reset clears it and a new goal succeeds
        self.gains.update_configuration(nominal)
        reset = self.reset()
        cleared = self.state_shows(lambda f: not f & (FaultFlags.SAFE_STATE | FaultFlags.OSCILLATION))
        tally.case("reset (nominal gains back) clears the safe state", reset.success and cleared, reset.message)
        end, _ = st.run_goal(self.client, st.step_goal(20e-6, 20e-6, 0.05))
        tally.case("a new goal succeeds after recovery", end == "SUCCEEDED", end)
        crashed = st.dead_nodes((st.NS + "/manager",))
        tally.summary(len(crashed), f", detection at most {detection * 1e3:.1f} ms of loop time")
        self.assertEqual(crashed, [])
        self.assertEqual(tally.failures, [], "\n".join(tally.failures))

    def wait_oscillation(self):
        try:
            st.wait_for(lambda: self.first_oscillation is not None, 20.0, "a state showing OSCILLATION")
        except st.WaitTimeout:
            return None
        return self.first_oscillation

    def state_shows(self, predicate, timeout=20.0):
        try:
            st.wait_for(lambda: predicate(self.state.latest.fault_flags), timeout, "the state")
            return True
        except st.WaitTimeout:
            return False


if __name__ == "__main__":
    rospy.init_node("reliability_oscillation", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_oscillation", Oscillation, sys.argv)
