#!/usr/bin/python3
"""System test of the trigger lines and the e-stop (test/system/trigger_lines.test), through the simulator in
lockstep: a RASTER goal with a pixel clock, whose recorded LINE_START samples must be the result's line_first_index
sample for sample, with raster_pixels rising PIXEL_CLOCK edges per line; then a SINE goal stopped by an injected
e-stop (InjectFault ESTOP): the output must stop following the goal in the sample where ESTOP first appears, the
result must name the e-stop, and reset_fault must be refused while the input is asserted and accepted once it is
released. The bag is read here with rosbag directly (SampleBlock.triggers and flags), not with the stack's reader."""
import os
import time
import unittest

import rosbag
import rospy
from actionlib_msgs.msg import GoalStatus
from xystage_msgs.msg import FaultFlags, TrajectoryResult, Triggers
from xystage_msgs.srv import InjectFault, InjectFaultRequest, ResetFault

from xystage_bringup import goals
from xystage_bringup.action_client import TrajectoryClient
from xystage_bringup.recording import close_recording, wait_for_recorder

NS = "/xystage"
GOAL_TIMEOUT = 120.0  # wall s
PIXELS = 40           # per line
RASTER = dict(fast_axis="y", line_rate=10.0, lines=4, origin=[16e-6, 8.3e-6], size=[4e-6, 20e-6])


def read_samples(bag_path):
    """{loop index: (flags, triggers, (command x, command y))} from every SampleBlock in the bag."""
    samples = {}
    with rosbag.Bag(bag_path) as bag:
        for _, block, _ in bag.read_messages(topics=[NS + "/samples"]):
            assert len(block.triggers) == block.count, "SampleBlock.triggers has one entry per sample"
            for i in range(block.count):
                samples[block.first_index + i] = (block.flags[i], block.triggers[i],
                                                  (block.command_x[i], block.command_y[i]))
    return samples


def wait_wall(predicate, timeout, why):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.01)
    raise AssertionError(f"timed out after {timeout:.0f} s waiting for {why}")


class TriggerLinesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("trigger_lines_test", anonymous=True)
        cls.client = TrajectoryClient(NS + "/trajectory")
        cls.client.wait_for_server(90.0)
        cls.bag = rospy.get_param(NS + "/recorder/bag")
        wait_for_recorder(NS + "/recorder", NS + "/samples", 60.0)
        rospy.wait_for_service(NS + "/driver/inject_fault", timeout=60)
        inject = rospy.ServiceProxy(NS + "/driver/inject_fault", InjectFault)
        reset = rospy.ServiceProxy(NS + "/driver/reset_fault", ResetFault)

        raster = goals.raster(**RASTER, mode="ff+fb")
        raster.raster_pixels = PIXELS
        cls.raster_state, cls.raster_result = cls.client.run(raster, GOAL_TIMEOUT)

        # A 2 s sine, stopped by the e-stop once it is under way (after its approach).
        sine = goals.periodic("sine", 2e-6, 5.0, axes="x", mode="fb", cycles=10)
        progress = []
        cls.client.client.send_goal(sine, feedback_cb=lambda f: progress.append(f.progress))
        wait_wall(lambda: progress and progress[-1] > 0.3, GOAL_TIMEOUT, "the sine to be under way")
        cls.injected = inject(fault=InjectFaultRequest.ESTOP)
        wait_wall(lambda: cls.client.client.get_state() in (GoalStatus.ABORTED, GoalStatus.SUCCEEDED,
                                                             GoalStatus.PREEMPTED),
                  GOAL_TIMEOUT, "the sine's end")
        wait_wall(lambda: cls.client.client.get_result() is not None, 10.0, "the sine's result")
        cls.sine_state = cls.client.client.get_state()
        cls.sine_result = cls.client.client.get_result()
        cls.refused = reset()
        cls.released = inject(fault=InjectFaultRequest.NONE)
        time.sleep(0.5)  # wall: the loop reads the released input (lockstep runs on while holding)
        cls.accepted = reset()

        end = max(cls.raster_result.retrace_first_index) + 1000
        end = max(end, cls.sine_result.trajectory_first_index + 40000)
        close_recording(NS + "/recorder", cls.bag, end, 180.0)
        cls.samples = read_samples(cls.bag)

    @classmethod
    def tearDownClass(cls):
        if os.path.exists(cls.bag):
            os.remove(cls.bag)

    def indices_with(self, line, first, last):
        return [k for k in range(first, last) if self.samples[k][1] & line]

    def rising_edges(self, line, first, last):
        return sum(1 for k in range(first, last)
                   if self.samples[k][1] & line and not self.samples[k - 1][1] & line)

    def test_rasterLineStartsAreTheResultsLineFirstIndicesSampleForSample(self):
        self.assertEqual(self.raster_state, GoalStatus.SUCCEEDED, self.raster_result.error_string)
        lines = list(self.raster_result.line_first_index)
        self.assertEqual(len(lines), RASTER["lines"])
        first = self.raster_result.trajectory_first_index
        last = max(self.raster_result.retrace_first_index) + 1000
        for k in range(first - 100, last):
            self.assertIn(k, self.samples, f"sample {k} is in the bag")
        self.assertEqual(self.indices_with(Triggers.LINE_START, first - 100, last), lines)
        self.assertEqual(self.indices_with(Triggers.FRAME_START, first - 100, last), lines[:1])

    def test_rasterPixelClockRisesOncePerPixelOfEachLine(self):
        for j, (line, retrace) in enumerate(zip(self.raster_result.line_first_index,
                                                self.raster_result.retrace_first_index)):
            self.assertEqual(self.rising_edges(Triggers.PIXEL_CLOCK, line, retrace), PIXELS, f"line {j}")
            self.assertTrue(self.samples[line][1] & Triggers.PIXEL_CLOCK, f"line {j}: the first pixel starts with it")
        first = self.raster_result.trajectory_first_index
        last = max(self.raster_result.retrace_first_index) + 1000
        self.assertEqual(self.rising_edges(Triggers.PIXEL_CLOCK, first - 100, last), PIXELS * RASTER["lines"])

    def test_estopStopsTheOutputInTheSampleItsFlagFirstAppears(self):
        self.assertTrue(self.injected.success, self.injected.message)
        first = self.sine_result.trajectory_first_index
        flagged = [k for k in sorted(self.samples) if k >= first and self.samples[k][0] & FaultFlags.ESTOP]
        self.assertTrue(flagged, "ESTOP is in the recorded flags")
        e = flagged[0]
        command = lambda k: self.samples[k][2]  # noqa: E731
        self.assertNotEqual(command(e - 1), command(e - 2), "the output followed the sine up to the e-stop")
        self.assertTrue(self.samples[e - 1][1] & Triggers.GOAL_ACTIVE)
        for k in range(e, e + 2000):
            self.assertEqual(command(k), command(e - 1), f"sample {k}: the output holds from the e-stop sample on")
            self.assertTrue(self.samples[k][0] & FaultFlags.SAFE_STATE)
            self.assertEqual(self.samples[k][1], 0, f"sample {k}: every trigger line is low in the safe state")

    def test_estopAbortsTheGoalWithAResultNamingIt(self):
        self.assertEqual(self.sine_state, GoalStatus.ABORTED)
        self.assertEqual(self.sine_result.error_code, TrajectoryResult.FAULT)
        self.assertIn("e-stop", self.sine_result.error_string)
        self.assertIn("ESTOP", self.sine_result.error_string)

    def test_resetIsRefusedWhileTheEStopIsAssertedAndAcceptedAfterItsRelease(self):
        self.assertFalse(self.refused.success)
        self.assertIn("the e-stop input is still asserted", self.refused.message)
        self.assertTrue(self.released.success, self.released.message)
        self.assertTrue(self.accepted.success, self.accepted.message)
        self.assertTrue(self.accepted.cleared_flags & FaultFlags.ESTOP)


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "trigger_lines", TriggerLinesTest)
