#!/usr/bin/python3
"""rostest: the comedi backend end to end through the fake NI-6221 (xystage_driver/test/fake_comedi, preloaded
into the stack by the .test file). Argument: the case.

  Suite    a subset of the experiment suite (config/experiments.yaml: centre, step hold, 5 um step, 10 Hz sine)
           in realtime pacing; every result within the stated margins of the simulator backend's for the same
           goals (REFERENCE, measured with backend:=simulator pacing:=realtime, seed 1; `Suite` with
           ~backend simulator checks that the simulator still lands there); then run-time faults of the fake
           (read error, stuck channel, write error): each puts the loop in its safe state with one message
           naming the channel, the DAC holds, reset_fault recovers.
  OpenFault the fake refuses at open (FAKE_COMEDI_FAULT of the .test file): the driver refuses to start with one
           message naming what (~expect), nothing is published, the manager lives.
"""
import math
import mmap
import os
import struct
import sys
import time
import unittest

import rospy
import rostest
from rosgraph_msgs.msg import Log
from xystage_bringup import experiments
from xystage_bringup.action_client import TrajectoryClient
from xystage_msgs.msg import FaultFlags, StageState, TrajectoryResult
from xystage_msgs.srv import ResetFault

NS = "/xystage"
SUBSET = ["setup_centre", "fig21_step_hold", "fig21_step_5um", "table6_sine_10hz_fb"]
# The simulator backend's results for SUBSET (realtime pacing, seed 1, measured by comedi_simulator_reference.test;
# docs/benchmarks-driver.md), and the margins the fake-backed run must land within (the simulator's own run is
# held to the same). The fake differs by its +-10 V converters (1.5 nm per code where the simulator quantises
# 0.76 nm), the calibration residual (~1 code), and wall time: a missed deadline (hundreds per run on a shared
# machine) delays the simulator's plant with the loop but not the fake's, so a late cycle is a real disturbance.
# That shows in the sine's MTE (a maximum: one late burst) and not in the RMS, hence its wide margin. And skipped
# periods do not advance the loop's sample index while the fake's plant moves on: in loop time the plant looks
# faster by the skipped fraction (a 5 um step with ~100 skipped periods rose in 11.3 ms instead of 12.4 ms),
# hence the step times' margins (about 15 %).
REFERENCE = {
    "fig21_step_5um": {"rise_time": 12.4e-3, "overshoot": 0.0185, "settling_time": 15.8e-3, "steady_state_error": 0.0},
    "table6_sine_10hz_fb": {"mte": 75e-9, "rmste": 51e-9},
}
MARGIN = {"rise_time": 2.0e-3, "overshoot": 0.005, "settling_time": 3.0e-3, "steady_state_error": 2e-9,
          "mte": 300e-9, "rmste": 10e-9}

SHM_AO_CODE, SHM_AO_WRITES, SHM_PLANT_STEPS, SHM_AO_VOLTS, SHM_FAULTS = 8, 16, 112, 144, 160


def wait_for(predicate, timeout, why):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not rospy.is_shutdown():
        value = predicate()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError(f"timed out after {timeout:.0f} s waiting for {why}")


class FakeBoard:
    """The fake's shared block (fake_comedi_shared.h)."""

    def __init__(self, path):
        wait_for(lambda: os.path.exists(path), 60.0, f"the fake's block {path}")
        with open(path, "r+b") as f:
            self.map = mmap.mmap(f.fileno(), 176)

    @staticmethod
    def remove_files():
        """This run's block and heartbeat files (named per run in the .test files): /dev/shm is not a bin."""
        for param in ("~shm", "~heartbeat"):
            try:
                os.unlink(rospy.get_param(param))
            except (KeyError, OSError):
                pass

    def ao_volts(self):
        return struct.unpack_from("<2d", self.map, SHM_AO_VOLTS)

    def ao_writes(self):
        return struct.unpack_from("<2Q", self.map, SHM_AO_WRITES)

    def plant_steps(self):
        return struct.unpack_from("<Q", self.map, SHM_PLANT_STEPS)[0]

    def set_fault(self, read_error=-1, stuck=-1, write_error=-1):
        """Channels, -1 = none; the block holds channel + 1, 0 = none (pack_into zero-fills before it stores)."""
        struct.pack_into("<3i", self.map, SHM_FAULTS, read_error + 1, stuck + 1, write_error + 1)


class Log_:
    def __init__(self):
        self.lines = []
        rospy.Subscriber("/rosout", Log, lambda m: self.lines.append(m.msg), queue_size=1000)

    def matching(self, text):
        return [line for line in self.lines if text in line]


class Suite(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("comedi_fake_suite", anonymous=True)
        cls.backend = rospy.get_param("~backend", "comedi")
        cls.state = None
        rospy.Subscriber(NS + "/state", StageState, lambda m: setattr(cls, "state", m), queue_size=10)
        cls.log = Log_()
        cls.client = TrajectoryClient(NS + "/trajectory")
        cls.client.wait_for_server(90.0)
        cls.board = FakeBoard(rospy.get_param("~shm")) if cls.backend == "comedi" else None

    @classmethod
    def tearDownClass(cls):
        if cls.board is not None:
            FakeBoard.remove_files()

    def test_suite_subset_matches_the_simulator_backend_then_faults_are_safe(self):
        plan = {e.goal.label: e for e in experiments.suite()}
        results = {}
        wall0, steps0 = time.monotonic(), self.board.plant_steps() if self.board else 0
        for label in SUBSET:
            state, result = self.client.run(plan[label].goal, 60.0)
            self.assertEqual(result.error_code, TrajectoryResult.SUCCESS, f"{label}: {result.error_string}")
            results[label] = result
            print(f"[comedi_fake] {self.backend} {label}: MTE x {result.max_tracking_error[0]*1e9:.1f} nm, "
                  f"RMSTE x {result.rms_tracking_error[0]*1e9:.1f} nm, rise {result.rise_time[0]*1e3:.3f} ms, "
                  f"overshoot {result.overshoot[0]*100:.2f} %, settling {result.settling_time[0]*1e3:.3f} ms, "
                  f"steady-state error {result.steady_state_error[0]*1e9:.2f} nm, "
                  f"missed deadlines {result.missed_deadlines}", flush=True)
        step, sine = results["fig21_step_5um"], results["table6_sine_10hz_fb"]
        measured = {"fig21_step_5um": {"rise_time": step.rise_time[0], "overshoot": step.overshoot[0],
                                       "settling_time": step.settling_time[0],
                                       "steady_state_error": step.steady_state_error[0]},
                    "table6_sine_10hz_fb": {"mte": sine.max_tracking_error[0], "rmste": sine.rms_tracking_error[0]}}
        for label, figures in REFERENCE.items():
            for name, reference in figures.items():
                value = measured[label][name]
                self.assertTrue(abs(value - reference) <= MARGIN[name],
                                f"{self.backend} {label} {name} = {value:.4g}, simulator backend {reference:.4g} "
                                f"(margin {MARGIN[name]:.3g})")
        if self.board is None:
            return
        # The fake's plant ran in wall time: its samples follow the wall clock within 1 %.
        wall_steps = (time.monotonic() - wall0) / 5e-5
        steps = self.board.plant_steps() - steps0
        print(f"[comedi_fake] plant samples {steps} over {wall_steps:.0f} wall periods", flush=True)
        self.assertGreater(steps, 0.99 * wall_steps - 2000)
        try:
            self.check_runtime_faults()
        finally:
            self.board.set_fault()

    def wait_flags(self, mask, present, timeout=5.0, why=""):
        return wait_for(lambda: self.state is not None and bool(self.state.fault_flags & mask) == present,
                        timeout, why)

    def reset(self):
        reset = rospy.ServiceProxy(NS + "/driver/reset_fault", ResetFault)
        wait_for(lambda: reset().success, 5.0, "reset_fault to succeed once the fake's fault is cleared")
        self.wait_flags(FaultFlags.SAFE_STATE, False, 5.0, "the safe state to clear")
        time.sleep(0.2)  # a few state messages after the reset

    def check_runtime_faults(self):
        device = rospy.get_param(NS + "/driver/comedi/device_file")
        # comedi/io insn_list (the default): a failed list is named as a whole (the kernel does not say which
        # instruction failed).
        cases = [("read error on AI1", dict(read_error=1), FaultFlags.DEVICE_ERROR,
                  "comedi_do_insnlist of the cycle's reads (analog-input subdevice 0 channels 0,1)"),
                 ("write error on AO0", dict(write_error=0), FaultFlags.DEVICE_ERROR,
                  "comedi_do_insnlist of the cycle's writes (analog-output subdevice 1 channels 0,1)")]
        for name, fault, flag, named in cases:
            before = self.board.ao_volts()
            self.log.lines.clear()
            self.board.set_fault(**fault)
            self.wait_flags(flag | FaultFlags.SAFE_STATE, True, 5.0, f"{name}: the safe state")
            time.sleep(0.2)
            held = self.board.ao_volts()
            for axis in (0, 1):
                self.assertAlmostEqual(held[axis], before[axis], delta=0.05, msg=f"{name}: the DAC holds")
            messages = wait_for(lambda: self.log.matching("safe state") and self.log.matching(named), 5.0,
                                f"{name}: a message naming '{named}'")
            self.assertTrue(any(device in m for m in messages), messages)
            print(f"[comedi_fake] {name}: {messages[-1]}", flush=True)
            self.board.set_fault()
            self.reset()
        # Nothing latches again once the fault is gone. (A re-latch seen in CI came from this test itself: with the
        # block's old encoding, channel or -1, pack_into's zero-fill named AI0 and AO0 for a few calls.)
        calm_until = time.monotonic() + 1.5
        while time.monotonic() < calm_until:
            self.assertFalse(self.state.fault_flags & FaultFlags.SAFE_STATE,
                             f"the loop re-entered its safe state after the reset, flags {self.state.fault_flags}")
            time.sleep(0.01)
        # A stuck sensor channel: found by the safety layer (SENSOR_STUCK) once the command moves, the goal aborts.
        plan = {e.goal.label: e for e in experiments.suite()}
        self.board.set_fault(stuck=0)
        state, result = self.client.run(plan["fig21_step_hold"].goal, 30.0)
        self.assertEqual(result.error_code, TrajectoryResult.FAULT, result.error_string)
        self.assertIn("SENSOR_STUCK", result.error_string)
        print(f"[comedi_fake] stuck AI0: {result.error_string}", flush=True)
        self.board.set_fault()
        self.reset()


class OpenFault(unittest.TestCase):
    def test_a_refused_device_unloads_the_driver_and_nothing_runs(self):
        # driver.launch on its own (not required): the manager stays, the refused driver is not loaded, nothing
        # publishes samples. With stage.launch the stack ends instead, and the message is checked there
        # (comedi_refused_ends_stack.py).
        rospy.init_node("comedi_fake_open_fault", anonymous=True)
        from nodelet.srv import NodeletList
        rospy.wait_for_service(NS + "/manager/list", timeout=60.0)
        listing = rospy.ServiceProxy(NS + "/manager/list", NodeletList)
        import rosnode
        wait_for(lambda: NS + "/driver" not in rosnode.get_node_names(), 60.0, "the driver's loader to exit")
        self.assertNotIn(NS + "/driver", listing().nodelets)
        self.assertIn(NS + "/manager", rosnode.get_node_names())
        self.assertNotIn(NS + "/samples", [topic for topic, _ in rospy.get_published_topics()])


class Guard(unittest.TestCase):
    @classmethod
    def tearDownClass(cls):
        FakeBoard.remove_files()

    def test_killed_manager_leaves_the_dacs_at_rest_within_the_guard_timeout(self):
        rospy.init_node("comedi_fake_guard", anonymous=True)
        import signal
        import xmlrpc.client
        import rosnode
        board = FakeBoard(rospy.get_param("~shm"))
        timeout = rospy.get_param("~guard_timeout")
        client = TrajectoryClient(NS + "/trajectory")
        client.wait_for_server(90.0)
        # The guard says it is armed (~armed), then leaves the ROS graph (it listens on no port).
        wait_for(lambda: rospy.get_param(NS + "/guard/armed", False), 30.0, "the guard to be armed")
        self.assertNotIn(NS + "/guard", rosnode.get_node_names(), "the armed guard is not a node any more")
        plan = {e.goal.label: e for e in experiments.suite()}
        state, result = client.run(plan["setup_centre"].goal, 30.0)  # both axes ~5.5 V
        self.assertEqual(result.error_code, TrajectoryResult.SUCCESS, result.error_string)
        volts = board.ao_volts()
        self.assertGreater(min(volts), 3.0, f"DACs {volts} V: away from rest before the kill")
        import rosgraph
        uri = rosgraph.Master(rospy.get_name()).lookupNode(NS + "/manager")
        code, _, pid = xmlrpc.client.ServerProxy(uri).getPid(rospy.get_name())
        self.assertEqual(code, 1)
        killed = time.monotonic()
        os.kill(pid, signal.SIGKILL)
        # one code of the +-10 V range around the rest voltage (config/driver.yaml stop/rest_voltage: 0 V)
        at_rest = wait_for(lambda: all(abs(v) < 20.0 / 65535 for v in board.ao_volts()) and time.monotonic(),
                           5.0, "both DACs at the rest voltage after the kill")
        elapsed = at_rest - killed
        print(f"[comedi_fake] guard: DACs {volts[0]:.3f} / {volts[1]:.3f} V -> rest {elapsed*1e3:.1f} ms after "
              f"kill -9 of the manager (guard timeout {timeout*1e3:.0f} ms)", flush=True)
        self.assertLess(elapsed, timeout + 0.15)
        self.assertGreater(elapsed, 0.5 * timeout, "the rest came before the timeout: who wrote it?")


if __name__ == "__main__":
    case = sys.argv[1]
    rostest.rosrun("xystage_bringup", "comedi_fake_" + case, {"Suite": Suite, "OpenFault": OpenFault, "Guard": Guard}[case], sys.argv)
