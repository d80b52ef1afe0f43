#!/usr/bin/python3
"""rostest: each simulator fault, injected at run time while a goal runs, gives the promised safety
behaviour -- safe output, fault flag in the state, diagnostics ERROR, the active goal aborted with a reason --
and the documented recovery (clear the fault, reset_fault, a new goal succeeds)."""
import math
import sys
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from xystage_msgs.msg import FaultFlags, TrajectoryResult
from xystage_msgs.srv import InjectFault, InjectFaultRequest, ResetFault

import stage_testing as st

# (label, fault, axis, value, state bit that must be raised, whether the loop must enter its safe state,
#  a word the aborted goal's reason must contain)
FAULTS = [
    ("sensor NaN on X", InjectFaultRequest.SENSOR_NAN, 0, 0.0, FaultFlags.SENSOR_NAN, True, "SENSOR_NAN"),
    ("sensor stuck on Y", InjectFaultRequest.SENSOR_STUCK, 1, 0.0, FaultFlags.SENSOR_STUCK, True, "SENSOR_STUCK"),
    ("sensor jump +30 um on X", InjectFaultRequest.SENSOR_JUMP, 0, 30e-6, FaultFlags.SENSOR_RANGE, True,
     "SENSOR_RANGE"),
    # A dropout reads 0 V, which the calibration maps to -5 um: below the travel, a range fault.
    ("sensor dropout on X", InjectFaultRequest.SENSOR_DROPOUT, 0, 0.0, FaultFlags.SENSOR_RANGE, True, "SENSOR_RANGE"),
    ("controller stall", InjectFaultRequest.CONTROLLER_STALL, 0, 0.0, FaultFlags.CONTROLLER_STALLED, True,
     "CONTROLLER_STALLED"),
    # The amplifier's own limit is invisible to the loop (its command stays inside 0-10 V): what shows is the
    # following error, which aborts the goal; the loop itself is healthy and keeps holding.
    ("amplifier saturation at 2 V on X", InjectFaultRequest.AMPLIFIER_SATURATION, 0, 2.0, None, False,
     "following error"),
]


class Faults(unittest.TestCase):
    def setUp(self):
        self.state = st.StateWatcher()
        self.client = st.trajectory_client()
        self.diagnostics = []
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.diagnostics.append, queue_size=100)
        rospy.wait_for_service(st.NS + "/driver/inject_fault", timeout=60)
        self.inject = rospy.ServiceProxy(st.NS + "/driver/inject_fault", InjectFault)
        self.reset = rospy.ServiceProxy(st.NS + "/driver/reset_fault", ResetFault)
        self.state.wait_alive()

    def diagnostics_error_since(self, start):
        return any(status.level == DiagnosticStatus.ERROR
                   for array in self.diagnostics[start:] for status in array.status)

    def state_shows(self, predicate, why, timeout=20.0):
        """True once the latest state satisfies predicate(flags) (states taken earlier may still be arriving)."""
        try:
            st.wait_for(lambda: predicate(self.state.latest.fault_flags), timeout, why)
            return True
        except st.WaitTimeout:
            return False

    def flags_seen(self, bit):
        return self.state_shows(lambda flags: flags & bit, f"fault bit 0x{bit:x} in the state")

    def flags_clear(self, mask):
        return self.state_shows(lambda flags: not flags & mask, f"fault bits 0x{mask:x} clear")

    def test_each_fault_is_made_safe_reported_and_recoverable(self):
        tally = st.Tally("faults")
        for label, fault, axis, value, bit, safe, word in FAULTS:
            # Given a goal running
            progress = [0.0]
            self.client.send_goal(st.sine_goal(amplitude=2e-6, frequency=1.0, cycles=20),
                                  feedback_cb=lambda f: progress.__setitem__(0, f.progress))
            st.wait_for(lambda: progress[0] > 0.05, 60.0, "the goal to start moving")
            first_diag = len(self.diagnostics)
            # When the fault is injected
            answer = self.inject(fault=fault, axis=axis, value=value, duration=0.0)
            tally.case(f"{label}: injected", answer.success, answer.message)
            if bit is not None:
                tally.case(f"{label}: flag 0x{bit:x} raised in the state", self.flags_seen(bit), "")
            st.wait_for(lambda: self.client.get_state() in st.TERMINAL_STATES and self.client.get_result() is not None,
                        60.0, "the goal to end and its result to arrive")  # status and result: two topics
            result = self.client.get_result()
            aborted = st.TERMINAL_STATES[self.client.get_state()] == "ABORTED" and result is not None \
                and result.error_code == TrajectoryResult.FAULT and word in result.error_string
            tally.case(f"{label}: goal aborted with FAULT and a reason saying '{word}'", aborted,
                       result.error_string if result is not None else "no result")
            if safe:
                in_safe = self.flags_seen(FaultFlags.SAFE_STATE)  # waits past states taken before the fault
                held = self.state.wait_alive(states=5).command
                later = self.state.wait_alive(states=20).command
                in_range = all(math.isfinite(v) and 0.0 <= v <= 10.0 for v in held)
                tally.case(f"{label}: safe state holds the output (finite, in 0..10 V, constant)",
                           in_safe and in_range and list(held) == list(later),
                           f"command {held[0]:.3f}/{held[1]:.3f} V then {later[0]:.3f}/{later[1]:.3f} V")
                time.sleep(1.5)  # diagnostics are published at ~1 Hz
                tally.case(f"{label}: diagnostics ERROR", self.diagnostics_error_since(first_diag), "")
                refused = self.reset()
                tally.case(f"{label}: reset refused while the fault is present", not refused.success,
                           refused.message)
                during = self.state.latest
                refused_goal, refused_result = st.run_goal(self.client, st.step_goal(20e-6, 20e-6, 0.02))
                tally.case(f"{label}: a goal is refused NOT_READY while in the safe state",
                           refused_goal == "ABORTED" and refused_result.error_code == TrajectoryResult.NOT_READY,
                           f"{refused_goal}: {refused_result.error_string if refused_result else ''}")
            else:
                alive = self.state.wait_alive(states=5)
                tally.case(f"{label}: no safe state (the loop is healthy)", not alive.fault_flags & FaultFlags.SAFE_STATE,
                           f"flags 0x{alive.fault_flags:x}")
            # Then clearing the fault and resetting brings the stage back
            self.inject(fault=InjectFaultRequest.NONE, axis=0, value=0.0, duration=0.0)
            time.sleep(0.2)
            reset = self.reset()
            # states taken before the reset may still be arriving: wait for a clear one (or time out)
            cleared = self.flags_clear(0xFF)
            tally.case(f"{label}: reset clears the safe state", reset.success and cleared,
                       f"{reset.message} flags 0x{self.state.latest.fault_flags:x}")
            end, _ = st.run_goal(self.client, st.step_goal(20e-6, 20e-6, 0.02))
            tally.case(f"{label}: a new goal succeeds after recovery", end == "SUCCEEDED", end)
        crashed = st.dead_nodes((st.NS + "/manager",))
        tally.summary(len(crashed))
        self.assertEqual(crashed, [])
        self.assertEqual(tally.failures, [], "\n".join(tally.failures))


if __name__ == "__main__":
    rospy.init_node("reliability_faults", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_faults", Faults, sys.argv)
