#!/usr/bin/python3
"""rostest (issue 11 item 3): after `manager/unload_nodelet` of the controller, `voltage_command [10, 10]` must
not move the piezo; the driver holds, says so in /diagnostics ("no control law attached since ...") and in
StageState (FaultFlags.CONTROLLER_LOST), counts the refused commands, and ends its manager after
~controller_loss/shutdown_after s so the stack does not stay half-alive."""
import os
import sys
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nodelet.srv import NodeletUnload
from xystage_msgs.msg import FaultFlags, VoltageCommand

import stage_testing as st

HOLD_TOLERANCE = 0.05  # V: a held output moves by the slew of nothing; 10 V commands would move it by volts
AWAY_FROM_REST = 1.0  # V: the 20 um step needs a few volts on each axis
SHUTDOWN_MARGIN = 10.0  # s of wall time beyond shutdown_after for the manager to end


class ControllerLoss(unittest.TestCase):
    def setUp(self):
        self.state = st.StateWatcher()
        self.driver_status = None
        self._diag = rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diag, queue_size=20)
        self.command = rospy.Publisher(st.NS + "/voltage_command", VoltageCommand, queue_size=10)

    def _on_diag(self, msg):
        for s in msg.status:
            if "sample loop" in s.name:
                self.driver_status = s

    def _value(self, key):
        return {kv.key: kv.value for kv in self.driver_status.values}.get(key)

    def test_unloaded_controller_stops_the_output_refuses_open_loop_and_ends_the_stack(self):
        client = st.trajectory_client(timeout=60.0)  # the controller is up and attached
        st.wait_for(lambda: self.driver_status is not None, 30.0, "the driver's diagnostics")
        manager_pid = st.node_pid(st.NS + "/manager")
        self.assertIsNotNone(manager_pid)
        # away from rest first, so that holding and ramping to rest differ by volts
        st.run_goal(client, st.step_goal(x=20e-6, y=20e-6, duration=0.05))
        before = self.state.wait_alive()
        self.assertGreater(min(before.command), AWAY_FROM_REST, f"command {before.command} at the step")

        rospy.wait_for_service(st.NS + "/manager/unload_nodelet", 10.0)
        unload = rospy.ServiceProxy(st.NS + "/manager/unload_nodelet", NodeletUnload)
        self.assertTrue(unload(name=st.NS + "/controller").success)
        unloaded_at = time.monotonic()

        # the attack of the issue: both axes to 10 V
        for _ in range(20):
            self.command.publish(VoltageCommand(voltage=[10.0, 10.0]))
            time.sleep(0.05)
        after = self.state.wait_alive()
        ramp = rospy.get_param("~action", "hold") == "ramp"
        target = [0.0, 0.0] if ramp else before.command  # stop/rest_voltage of config/driver.yaml
        for a in range(2):
            self.assertLess(abs(after.command[a] - target[a]), HOLD_TOLERANCE,
                            f"axis {a}: output {after.command[a]:.3f} V, expected {target[a]:.3f} V "
                            f"({'ramped to rest' if ramp else 'held'}); {before.command[a]:.3f} V before the unload")
        self.assertTrue(after.fault_flags & FaultFlags.CONTROLLER_LOST, f"fault_flags {after.fault_flags}")

        st.wait_for(lambda: self.driver_status is not None and
                    "no control law attached since" in self.driver_status.message, 10.0,
                    "diagnostics to report the lost controller")
        self.assertEqual(self.driver_status.level, DiagnosticStatus.ERROR)
        self.assertGreaterEqual(int(self._value("refused voltage commands")), 1)
        self.assertEqual(self._value("open-loop commands"), "refused")

        # the loader of the unloaded nodelet is still alive (no bond): the driver is what ends the stack
        loader_alive = st.node_pid(st.NS + "/controller") is not None
        rospy.loginfo("controller loader still registered after unload: %s", loader_alive)

        shutdown_after = rospy.get_param("~shutdown_after")

        def manager_gone():
            try:
                os.kill(manager_pid, 0)
                with open(f"/proc/{manager_pid}/stat") as f:  # a zombie until roslaunch reaps it
                    return f.read().split()[2] == "Z"
            except (ProcessLookupError, FileNotFoundError):
                return True
        st.wait_for(manager_gone, shutdown_after + SHUTDOWN_MARGIN, "the manager to end after the controller loss")
        elapsed = time.monotonic() - unloaded_at
        rospy.loginfo("manager ended %.1f s after the unload (shutdown_after %.1f s)", elapsed, shutdown_after)
        self.assertGreaterEqual(elapsed, shutdown_after - 0.5)


if __name__ == "__main__":
    rospy.init_node("reliability_controller_loss", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_controller_loss", ControllerLoss, sys.argv)
