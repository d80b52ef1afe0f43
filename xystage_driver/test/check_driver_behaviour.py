#!/usr/bin/python3
"""rostest checks of the driver nodelet through its ROS interface (argument: the TestCase to run)."""
import math
import sys
import time
import unittest

import rosnode
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from xystage_msgs.msg import FaultFlags, SampleBlock, StageState, VoltageCommand
from xystage_msgs.srv import InjectFault, InjectFaultRequest, ResetFault

PKG = 'xystage_driver'
DC_GAIN = (3.715e-6, 3.664e-6)  # m/V, Eqs. (37)-(38)


def wait_for(predicate, timeout, why):
    """Poll predicate() on the wall clock; fail with `why` and the last value when it stays false."""
    deadline = time.monotonic() + timeout
    value = None
    while time.monotonic() < deadline and not rospy.is_shutdown():
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError('timed out after %.0f s waiting for %s' % (timeout, why))


def collect_driver_errors():
    """A list that fills with the messages of the driver's ERROR statuses on /diagnostics."""
    errors = []

    def on_diagnostics(msg):
        errors.extend(s.message for s in msg.status if 'driver' in s.name and s.level == DiagnosticStatus.ERROR)
    rospy.Subscriber('/diagnostics', DiagnosticArray, on_diagnostics)
    return errors


class BadParameters(unittest.TestCase):
    """driver.launch with a malformed simulator file: the driver nodelet refuses its configuration and
    unloads itself (its `nodelet load` exits non-zero, so required="true" would stop the stack)."""

    def test_malformed_parameter_unloads_the_driver_naming_the_key_and_file(self):
        import subprocess
        from nodelet.srv import NodeletList
        from rosgraph_msgs.msg import Log
        rospy.init_node('check_bad_parameters', anonymous=True)
        samples, log = [], []
        rospy.Subscriber('/xystage/samples', SampleBlock, lambda m: samples.append(m.first_index))
        rospy.Subscriber('/rosout', Log, lambda m: log.append(m.msg))
        rospy.wait_for_service('/xystage/manager/list', 60.0)
        listed = rospy.ServiceProxy('/xystage/manager/list', NodeletList)
        # The launch file's own driver refused too (it is not in the manager); to see its exit code and
        # message without racing its start, load the same parameters once more, under a name of our own.
        wait_for(lambda: rospy.has_param('/xystage/driver/simulator/config_file'), 30.0, 'the driver parameters')
        rospy.set_param('/xystage/driver_again', rospy.get_param('/xystage/driver'))
        time.sleep(1.0)  # the /rosout subscription is connected
        loader = subprocess.run(['rosrun', 'nodelet', 'nodelet', 'load', 'xystage_driver/DriverNodelet',
                                 '/xystage/manager', '--no-bond', '__name:=driver_again', '__ns:=/xystage'],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=60)
        self.assertNotEqual(loader.returncode, 0, 'nodelet load must fail:\n' + loader.stdout)
        key = '/xystage/driver_again/simulator/hysteresis/loop_width'
        message = wait_for(lambda: next((m for m in log if key in m), None), 10.0, 'the refusal on /rosout')
        self.assertIn('refusing to start', message)
        self.assertIn('bad_simulator.yaml', message, 'the message should name the file the key came from')
        self.assertIn('[0, 1/3)', message, 'the message should say what range is allowed')
        nodelets = listed().nodelets
        self.assertNotIn('/xystage/driver_again', nodelets)
        self.assertNotIn('/xystage/driver', nodelets, 'the launch file\'s driver must have unloaded as well')
        self.assertEqual(samples, [], 'a driver with bad parameters must not run its loop')


class MissingDevice(unittest.TestCase):
    """driver.launch with the comedi backend and no board: the driver refuses to start like a bad parameter (it
    unloads, its `nodelet load` exits non-zero, so required="true" stops the stack) with one message naming the
    device file, and the manager survives."""

    def test_missing_comedi_device_unloads_the_driver_naming_the_device_once(self):
        import subprocess
        from nodelet.srv import NodeletList
        from rosgraph_msgs.msg import Log
        rospy.init_node('check_missing_device', anonymous=True)
        log = []
        rospy.Subscriber('/rosout', Log, lambda m: log.append(m.msg))
        rospy.wait_for_service('/xystage/manager/list', 60.0)
        listed = rospy.ServiceProxy('/xystage/manager/list', NodeletList)
        wait_for(lambda: rospy.has_param('/xystage/driver/comedi/device_file'), 30.0, 'the driver parameters')
        rospy.set_param('/xystage/driver_again', rospy.get_param('/xystage/driver'))
        time.sleep(1.0)  # the /rosout subscription is connected
        loader = subprocess.run(['rosrun', 'nodelet', 'nodelet', 'load', 'xystage_driver/DriverNodelet',
                                 '/xystage/manager', '--no-bond', '__name:=driver_again', '__ns:=/xystage'],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=60)
        self.assertNotEqual(loader.returncode, 0, 'nodelet load must fail:\n' + loader.stdout)
        message = wait_for(lambda: next((m for m in log if 'driver_again: refusing to start' in m), None), 10.0,
                           'the refusal on /rosout')
        self.assertIn('cannot open', message)
        self.assertEqual(message.count('/dev/comedi_absent_for_test'), 1, message)
        nodelets = listed().nodelets
        self.assertNotIn('/xystage/driver_again', nodelets)
        self.assertNotIn('/xystage/driver', nodelets, 'the launch file\'s driver must have unloaded as well')
        self.assertIn('/xystage/manager', rosnode.get_node_names())
        self.assertNotIn('/xystage/samples', [topic for topic, _ in rospy.get_published_topics()])


class Behaviour(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('check_driver_behaviour', anonymous=True)
        cls.state = None
        rospy.Subscriber('/xystage/state', StageState, cls.on_state)
        cls.command_pub = rospy.Publisher('/xystage/voltage_command', VoltageCommand, queue_size=1, latch=True)
        rospy.wait_for_service('/xystage/driver/inject_fault', 60.0)
        rospy.wait_for_service('/xystage/driver/reset_fault', 60.0)
        cls.inject = rospy.ServiceProxy('/xystage/driver/inject_fault', InjectFault)
        cls.reset = rospy.ServiceProxy('/xystage/driver/reset_fault', ResetFault)
        wait_for(lambda: cls.state is not None, 60.0, 'a StageState on /xystage/state')

    @classmethod
    def on_state(cls, msg):
        cls.state = msg

    def command(self, x, y):
        msg = VoltageCommand()
        msg.voltage = [x, y]
        self.command_pub.publish(msg)

    def settle_at(self, x, y):
        # Open loop with hysteresis: the position settles within +-10 % of the stroke of G(0) * V.
        self.command(x, y)
        wait_for(lambda: all(abs(self.state.command[a] - v) < 1e-3 for a, v in enumerate((x, y))), 30.0,
                 'the command to reach [%g, %g] V' % (x, y))
        start = self.state.header.stamp.to_sec()
        wait_for(lambda: self.state.header.stamp.to_sec() - start > 1.0, 30.0, '1 s of loop time')

    def test_1_open_loop_command_moves_the_stage_by_the_papers_gain(self):
        self.settle_at(5.0, 2.0)
        for axis, volts in ((0, 5.0), (1, 2.0)):
            expected = DC_GAIN[axis] * volts
            self.assertAlmostEqual(self.state.position[axis], expected, delta=0.15 * DC_GAIN[axis] * 10.0,
                                   msg='axis %d at %.1f V: %.3f um, expected %.3f um +- 10 %% of the stroke'
                                   % (axis, volts, self.state.position[axis] * 1e6, expected * 1e6))
        self.assertEqual(self.state.fault_flags & FaultFlags.SAFE_STATE, 0)

    def test_2_out_of_range_command_is_clamped_and_flagged(self):
        self.command(12.0, 2.0)
        wait_for(lambda: self.state.saturated[0], 30.0, 'X flagged saturated')
        self.assertAlmostEqual(self.state.command[0], 10.0, delta=1e-9)
        self.settle_at(5.0, 2.0)

    def test_3_sensor_fault_enters_the_safe_state_until_reset(self):
        self.settle_at(5.0, 2.0)
        held = list(self.state.command)
        req = InjectFaultRequest(fault=InjectFaultRequest.SENSOR_NAN, axis=1, value=0.0, duration=0.0)
        self.assertTrue(self.inject(req).success)
        wait_for(lambda: self.state.fault_flags & FaultFlags.SAFE_STATE, 30.0, 'SAFE_STATE after SENSOR_NAN')
        self.assertTrue(self.state.fault_flags & FaultFlags.SENSOR_NAN)
        # Held output: a new open-loop command is not followed.
        self.command(1.0, 1.0)
        time.sleep(0.5)
        self.assertAlmostEqual(self.state.command[0], held[0], delta=1e-9)
        refused = self.reset()
        self.assertFalse(refused.success)
        self.assertIn('NaN', refused.message)
        self.assertTrue(self.inject(InjectFaultRequest(fault=InjectFaultRequest.NONE)).success)
        start = self.state.sample_index
        wait_for(lambda: self.state.sample_index > start + 100, 30.0, 'samples after clearing the fault')
        reply = self.reset()
        self.assertTrue(reply.success, reply.message)
        self.assertTrue(reply.cleared_flags & FaultFlags.SENSOR_NAN)
        wait_for(lambda: not self.state.fault_flags & FaultFlags.SAFE_STATE, 30.0, 'leaving SAFE_STATE')
        self.settle_at(5.0, 2.0)

    def test_4_bad_injection_requests_are_refused_with_a_reason(self):
        reply = self.inject(InjectFaultRequest(fault=InjectFaultRequest.SENSOR_JUMP, axis=3, value=1e-6))
        self.assertFalse(reply.success)
        self.assertIn('axis', reply.message)
        reply = self.inject(InjectFaultRequest(fault=InjectFaultRequest.SENSOR_STUCK, axis=0, duration=-1.0))
        self.assertFalse(reply.success)
        self.assertIn('duration', reply.message)
        # A negative saturation voltage (the amplifier output limited to -1 V) is refused naming the field.
        reply = self.inject(InjectFaultRequest(fault=InjectFaultRequest.AMPLIFIER_SATURATION, axis=0, value=-1.0))
        self.assertFalse(reply.success)
        self.assertIn('value (the amplifier saturation voltage) must be >= 0 V', reply.message)

    def test_5_diagnostics_report_loop_health(self):
        statuses = []

        def on_diagnostics(msg):
            statuses.extend(s for s in msg.status if 'driver' in s.name)
        sub = rospy.Subscriber('/diagnostics', DiagnosticArray, on_diagnostics)
        wait_for(lambda: len(statuses) >= 2, 30.0, 'two driver statuses on /diagnostics')
        sub.unregister()
        values = {kv.key: kv.value for kv in statuses[-1].values}
        for key in ('sample rate (Hz, measured, wall clock)', 'missed deadlines', 'lost samples', 'fault flags',
                    'saturated samples x', 'saturated samples y', 'safe-state entries', 'pacing'):
            self.assertIn(key, values)
        self.assertEqual(values['pacing'], 'lockstep')
        self.assertEqual(values['lost samples'], '0', 'lockstep never loses a sample')
        # Lockstep at max 2x real time: the measured rate is at most 40 kHz of wall clock (and not zero).
        rate = float(values['sample rate (Hz, measured, wall clock)'])
        self.assertGreater(rate, 0.0)
        self.assertLess(rate, 2.0 * 20000.0 * 1.05)
        self.assertGreaterEqual(int(values['safe-state entries']), 1, 'test 3 entered the safe state once')


if __name__ == '__main__':
    case = sys.argv[1] if len(sys.argv) > 1 and not sys.argv[1].startswith('__') else 'Behaviour'
    test_case = {'BadParameters': BadParameters, 'Behaviour': Behaviour, 'MissingDevice': MissingDevice}[case]
    rostest.rosrun(PKG, 'driver_' + case, test_case, sys.argv)
