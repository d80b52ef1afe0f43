#!/usr/bin/python3
"""rostest: every message, service and action of xystage_msgs imports and has its SI-documented fields."""
import unittest

import rostest


class InterfaceTest(unittest.TestCase):
    def test_state_and_samples_have_the_documented_fields(self):
        from xystage_msgs.msg import SampleBlock, StageState
        state = StageState()
        self.assertEqual(len(state.position), 2)
        self.assertEqual(len(state.command), 2)
        block = SampleBlock()
        for field in ("first_index", "sample_period", "position_x", "command_y", "flags"):
            self.assertIn(field, block.__slots__)

    def test_action_and_services_import(self):
        from xystage_msgs.msg import TrajectoryAction, TrajectoryGoal, TrajectoryResult
        from xystage_msgs.srv import GetCompliance, GetModes, ComputeStatics, EvaluateDesign, OptimizeDesign
        goal = TrajectoryGoal()
        self.assertEqual(goal.CIRCLE, 4)
        self.assertEqual(TrajectoryResult().INVALID_GOAL, 1)
        self.assertTrue(TrajectoryAction and GetCompliance and GetModes and ComputeStatics)
        self.assertTrue(EvaluateDesign and OptimizeDesign)


if __name__ == "__main__":
    rostest.rosrun("xystage_msgs", "check_interface", InterfaceTest)
