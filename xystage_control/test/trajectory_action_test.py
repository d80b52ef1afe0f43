#!/usr/bin/python3
"""rostest client for /xystage/trajectory, run as a separate process from the driver + controller nodelets.

Sends every goal type and checks the result's metrics against the samples recorded from /xystage/samples
(recomputed here from the raw SampleBlock arrays, over the window the result states), plus the rejections,
preemption, and that /xystage/state names the executing goal (StageState.active_goal). SI units throughout; nm/um only in messages.
"""
import math
import sys
import threading
import time
import unittest

import actionlib
import numpy as np
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from std_msgs.msg import Float64
from xystage_msgs.msg import SampleBlock, StageState, TrajectoryAction, TrajectoryGoal, TrajectoryResult, ControllerMode

PKG = "xystage_control"
SERVER_TIMEOUT = 60.0   # s (wall) for the driver and controller to come up
MOVE_TIMEOUT = 120.0    # s (wall) for one move in lockstep
REL_TOL = 1e-9          # metrics are recomputed from the very same doubles


class IndexedRecorder:
    """Base of the recorders below: the highest loop index received so far, under a lock."""

    def __init__(self):
        self.lock = threading.Lock()
        self.max_index = -1

    def wait_for(self, index, timeout=30.0):
        deadline = time.time() + timeout
        while time.time() < deadline and not rospy.is_shutdown():
            with self.lock:
                if self.max_index >= index:
                    return True
            time.sleep(0.02)
        return False


class SampleRecorder(IndexedRecorder):
    """Every sample of /xystage/samples, indexed by the loop's sample index."""

    def __init__(self):
        super().__init__()
        self.blocks = {}
        self.gaps = 0
        self.sub = rospy.Subscriber("/xystage/samples", SampleBlock, self.callback, queue_size=100000, tcp_nodelay=True)

    def callback(self, msg):
        with self.lock:
            if msg.lost_before:
                self.gaps += 1
            self.blocks[msg.first_index] = msg
            self.max_index = max(self.max_index, msg.first_index + msg.count - 1)

    def arrays(self, first, last):
        """reference, position (n x 2 each) and flags for loop indices first..last inclusive; None if incomplete."""
        n = last - first + 1
        ref = np.full((n, 2), np.nan)
        pos = np.full((n, 2), np.nan)
        with self.lock:
            for start, b in self.blocks.items():
                end = start + b.count - 1
                if end < first or start > last:
                    continue
                lo, hi = max(first, start), min(last, end)
                src = slice(lo - start, hi - start + 1)
                dst = slice(lo - first, hi - first + 1)
                ref[dst, 0] = np.asarray(b.reference_x)[src]
                ref[dst, 1] = np.asarray(b.reference_y)[src]
                pos[dst, 0] = np.asarray(b.position_x)[src]
                pos[dst, 1] = np.asarray(b.position_y)[src]
        if np.isnan(ref).any():
            return None, None
        return ref, pos


class StateRecorder(IndexedRecorder):
    """(sample_index, active_goal) of every /xystage/state message."""

    def __init__(self):
        super().__init__()
        self.goals = {}
        self.sub = rospy.Subscriber("/xystage/state", StageState, self.callback, queue_size=100000, tcp_nodelay=True)

    def callback(self, msg):
        with self.lock:
            self.goals[msg.sample_index] = msg.active_goal
            self.max_index = max(self.max_index, msg.sample_index)

    def between(self, first, last):
        """{sample_index: active_goal} of the states with first <= sample_index <= last."""
        with self.lock:
            return {i: g for i, g in self.goals.items() if first <= i <= last}


class TrajectoryActionTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("trajectory_action_test", anonymous=True)
        cls.recorder = SampleRecorder()
        cls.states = StateRecorder()
        cls.client = actionlib.SimpleActionClient("/xystage/trajectory", TrajectoryAction)
        if not cls.client.wait_for_server(rospy.Duration(SERVER_TIMEOUT)):
            raise AssertionError("no action server /xystage/trajectory after %.0f s: is the controller nodelet loaded "
                                 "into /xystage/manager and attached to the driver's loop?" % SERVER_TIMEOUT)
        # A lockstep driver that pauses while idle runs loop time only when asked (the stand-in manager runs on), and
        # publishes no block while paused: ask for some if none comes.
        cls.advance = rospy.Publisher("/xystage/driver/advance", Float64, queue_size=10)
        deadline = time.time() + 5.0
        while cls.advance.get_num_connections() == 0 and time.time() < deadline:
            time.sleep(0.05)
        if not cls.recorder.wait_for(0, 2.0):
            cls.advance.publish(Float64(0.05))
        if not cls.recorder.wait_for(0, SERVER_TIMEOUT):
            raise AssertionError("no SampleBlock on /xystage/samples after %.0f s" % SERVER_TIMEOUT)

    def ask_for_loop_time(self, seconds):
        """The idle stage runs `seconds` of loop time (the tests below look at what follows a result)."""
        self.advance.publish(Float64(seconds))

    # ---- helpers ----
    def send(self, goal, timeout=MOVE_TIMEOUT, feedback=None):
        self.client.send_goal(goal, feedback_cb=(feedback.append if feedback is not None else None))
        if not self.client.wait_for_result(rospy.Duration(timeout)):
            self.client.cancel_goal()
            self.fail("no result within %.0f s (state %d)" % (timeout, self.client.get_state()))
        return self.client.get_state(), self.client.get_result()

    def window(self, result):
        self.assertGreater(result.sample_count, 0, "empty metrics window")
        self.assertEqual(result.window_last_index - result.window_first_index + 1, result.sample_count)
        self.assertTrue(self.recorder.wait_for(result.window_last_index),
                        "the samples up to index %d never arrived on /xystage/samples" % result.window_last_index)
        ref, pos = self.recorder.arrays(result.window_first_index, result.window_last_index)
        self.assertIsNotNone(ref, "samples missing from the record in the result's window")
        return ref, pos

    def check_tracking(self, result, axes):
        ref, pos = self.window(result)
        err = ref - pos
        for a in axes:
            mte = np.max(np.abs(err[:, a]))
            rms = math.sqrt(np.mean(err[:, a] ** 2))
            self.assertAlmostEqual(result.max_tracking_error[a] / mte, 1.0, delta=REL_TOL,
                                   msg="axis %d MTE %.6g m vs recomputed %.6g m" % (a, result.max_tracking_error[a], mte))
            self.assertAlmostEqual(result.rms_tracking_error[a] / rms, 1.0, delta=1e-6,
                                   msg="axis %d RMSTE %.6g m vs recomputed %.6g m" % (a, result.rms_tracking_error[a], rms))
        return ref, pos

    @staticmethod
    def goal(**fields):
        g = TrajectoryGoal()
        g.axes = TrajectoryGoal.AXIS_X
        g.mode = ControllerMode.FEEDBACK
        for k, v in fields.items():
            setattr(g, k, v)
        return g

    # ---- tests (named after behaviours; run in alphabetical order) ----
    def test_a_step_result_matches_recorded_samples(self):
        state, r = self.send(self.goal(type=TrajectoryGoal.STEP, target=[10e-6, 0.0], duration=0.2))
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string)
        state, r = self.send(self.goal(type=TrajectoryGoal.STEP, target=[15e-6, 0.0], duration=0.2))
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string)
        self.assertEqual(r.error_code, TrajectoryResult.SUCCESS)
        ref, pos = self.check_tracking(r, [0])
        # Time constant recomputed from the recorded positions: first sample at 63.2 % of the 5 um step.
        initial_ref, _ = self.recorder.arrays(r.window_first_index - 1, r.window_first_index - 1)
        initial = initial_ref[0, 0]
        fraction = (pos[:, 0] - initial) / (15e-6 - initial)
        k63 = int(np.argmax(fraction >= 1 - math.exp(-1)))
        self.assertAlmostEqual(r.time_constant[0], k63 * 5e-5, delta=1e-9)
        self.assertLess(r.time_constant[0], 15e-3, "Fig. 21: time constant under 15 ms")
        self.assertLess(r.overshoot[0], 0.05)

    def test_b_staircase_result_matches_recorded_samples(self):
        state, r = self.send(self.goal(type=TrajectoryGoal.STAIRCASE, target=[15e-6, 0.0], step_height=3e-9,
                                       step_count=5, step_dwell=0.05))
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string)
        ref, pos = self.check_tracking(r, [0])
        self.assertAlmostEqual(ref[-1, 0] - ref[0, 0], 15e-9, delta=1e-15)
        # Each 3 nm level is resolved: means of the last half of each 50 ms level rise by 3 nm +- 1 nm.
        means = [np.mean(pos[k * 1000 + 500:(k + 1) * 1000, 0]) for k in range(6)]
        for k in range(1, 6):
            self.assertAlmostEqual(means[k] - means[k - 1], 3e-9, delta=1e-9, msg="level %d" % k)

    def test_c_sine_feedforward_feedback_result_matches_recorded_samples(self):
        feedback = []
        state, r = self.send(self.goal(type=TrajectoryGoal.SINE, mode=ControllerMode.FEEDFORWARD_FEEDBACK,
                                       offset=[20e-6, 20e-6], amplitude=2.5e-6, frequency=10.0), feedback=feedback)
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string)
        # Feedback: progress grows towards 1, elapsed loop time grows, running errors are finite.
        self.assertGreaterEqual(len(feedback), 2, "fewer than two feedback messages during a 1.6 s move")
        progress = [f.progress for f in feedback]
        self.assertEqual(progress, sorted(progress))
        self.assertTrue(0.0 < progress[-1] <= 1.0)
        self.assertTrue(all(math.isfinite(f.error[0]) for f in feedback))
        self.assertGreater(feedback[-1].elapsed, feedback[0].elapsed)
        self.check_tracking(r, [0])
        self.assertAlmostEqual(r.window_start, 1.0, delta=1e-9)  # 10 settling cycles at 10 Hz
        self.assertLess(r.max_tracking_error[0], 0.096e-6, "Table VI, FF+FB at 10 Hz")

    def test_d_triangle_result_matches_recorded_samples(self):
        state, r = self.send(self.goal(type=TrajectoryGoal.TRIANGLE, axes=TrajectoryGoal.AXIS_XY,
                                       mode=ControllerMode.FEEDFORWARD_FEEDBACK, offset=[20e-6, 18e-6],
                                       amplitude=2e-6, frequency=2.0, harmonics=5, cycles=4, settling_cycles=2))
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string)
        self.check_tracking(r, [0, 1])

    def test_e_circle_contour_error_matches_recorded_samples(self):
        state, r = self.send(self.goal(type=TrajectoryGoal.CIRCLE, axes=TrajectoryGoal.AXIS_XY,
                                       mode=ControllerMode.FEEDFORWARD_FEEDBACK, offset=[18.6e-6, 18.3e-6],
                                       amplitude=10e-6, speed=62.8e-6, cycles=4))
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string)
        ref, pos = self.check_tracking(r, [0, 1])
        contour = np.hypot(pos[:, 0] - 18.6e-6, pos[:, 1] - 18.3e-6) - 10e-6
        self.assertAlmostEqual(r.max_contour_error / np.max(np.abs(contour)), 1.0, delta=1e-6)
        self.assertAlmostEqual(r.rms_contour_error / math.sqrt(np.mean(contour ** 2)), 1.0, delta=1e-6)

    def test_f_goal_outside_travel_is_rejected(self):
        state, r = self.send(self.goal(type=TrajectoryGoal.STEP, target=[45e-6, 0.0]), timeout=10.0)
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertEqual(r.error_code, TrajectoryResult.INVALID_GOAL)
        self.assertIn("travel", r.error_string)

    def test_g_nan_and_unknown_shape_are_rejected(self):
        state, r = self.send(self.goal(type=TrajectoryGoal.SINE, amplitude=float("nan"), frequency=1.0), timeout=10.0)
        self.assertEqual(r.error_code, TrajectoryResult.INVALID_GOAL)
        self.assertIn("amplitude is not a finite number", r.error_string)
        state, r = self.send(self.goal(type=9), timeout=10.0)
        self.assertEqual(r.error_code, TrajectoryResult.INVALID_GOAL)
        self.assertIn("not a supported shape", r.error_string)

    def test_h_cancel_brings_the_stage_to_a_controlled_hold(self):
        self.client.send_goal(self.goal(type=TrajectoryGoal.SINE, mode=ControllerMode.FEEDFORWARD_FEEDBACK,
                                        offset=[20e-6, 20e-6], amplitude=2.5e-6, frequency=1.0, cycles=40))
        deadline = time.time() + 30.0
        while self.client.get_state() != GoalStatus.ACTIVE and time.time() < deadline:
            time.sleep(0.01)
        time.sleep(0.5)
        self.client.cancel_goal()
        self.assertTrue(self.client.wait_for_result(rospy.Duration(30.0)), "no result after cancel")
        r = self.client.get_result()
        self.assertEqual(self.client.get_state(), GoalStatus.PREEMPTED)
        self.assertEqual(r.error_code, TrajectoryResult.PREEMPTED)
        # The samples up to the preemption are in the record, and afterwards the reference holds still. The
        # recorder may lag the loop when the result arrives, so look well past both it and the last sample the
        # server counted, and find where the reference stopped moving.
        first = max(r.trajectory_first_index, r.window_last_index)  # the window may not have opened yet
        self.assertGreater(r.trajectory_first_index, 0, "the cancelled move has no first sample")
        last = max(first, self.recorder.max_index) + 20000
        self.ask_for_loop_time(1.5)
        self.assertTrue(self.recorder.wait_for(last), "samples missing after the cancel")
        ref, pos = self.recorder.arrays(first, last)
        self.assertIsNotNone(ref)
        moving = np.nonzero(np.abs(ref[:, 0] - ref[-1, 0]) > 1e-15)[0]
        hold_from = moving[-1] + 1 if moving.size else 0
        self.assertGreaterEqual(len(ref) - hold_from, 4000,
                                "reference still moving %d samples after the last one the server counted" % hold_from)
        self.assertGreater(hold_from, 0, "the reference never moved: the sine did not run before the cancel")
        held = slice(hold_from, None)
        self.assertLess(np.max(np.abs(ref[held, 0] - pos[held, 0])), 50e-9, "stage not held at the reference")

    def test_i_gains_change_live_through_dynamic_reconfigure(self):
        from dynamic_reconfigure.client import Client
        client = Client("/xystage/controller", timeout=30)
        before = client.get_configuration(timeout=10)
        self.assertGreater(before["x_kp"], 1e6, "the derived X gain (1.24e7 V/m) was not seeded into dynamic_reconfigure")
        after = client.update_configuration({"x_kp": 0.5 * before["x_kp"], "x_ki": 0.5 * before["x_ki"]})
        self.assertAlmostEqual(after["x_kp"], 0.5 * before["x_kp"], delta=1e-6 * before["x_kp"])
        # The softer loop still does its job (time constant still under 15 ms: the amplifier limit dominates).
        state, r = self.send(self.goal(type=TrajectoryGoal.STEP, target=[12e-6, 0.0], duration=0.2))
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string)
        self.check_tracking(r, [0])
        client.update_configuration({"x_kp": before["x_kp"], "x_ki": before["x_ki"]})

    def test_j_sensor_fault_aborts_the_move_and_reset_restores_the_hold(self):
        if not rospy.get_param("~driver_services", False):
            self.skipTest("the stand-in manager offers no inject_fault / reset_fault services")
        from xystage_msgs.srv import InjectFault, InjectFaultRequest, ResetFault
        rospy.wait_for_service("/xystage/driver/inject_fault", timeout=30)
        inject = rospy.ServiceProxy("/xystage/driver/inject_fault", InjectFault)
        reset = rospy.ServiceProxy("/xystage/driver/reset_fault", ResetFault)
        self.client.send_goal(self.goal(type=TrajectoryGoal.SINE, mode=ControllerMode.FEEDFORWARD_FEEDBACK,
                                        offset=[20e-6, 20e-6], amplitude=2.5e-6, frequency=1.0, cycles=40))
        deadline = time.time() + 30.0
        while self.client.get_state() != GoalStatus.ACTIVE and time.time() < deadline:
            time.sleep(0.01)
        time.sleep(0.3)
        reply = inject(fault=InjectFaultRequest.SENSOR_NAN, axis=0, value=0.0, duration=0.05)
        self.assertTrue(reply.success, reply.message)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(60.0)), "no result after the sensor fault")
        r = self.client.get_result()
        self.assertEqual(self.client.get_state(), GoalStatus.ABORTED)
        self.assertEqual(r.error_code, TrajectoryResult.FAULT, r.error_string)
        # While the loop is held safe, a new goal is refused as NOT_READY, saying why.
        state, r = self.send(self.goal(type=TrajectoryGoal.STEP, target=[12e-6, 0.0]), timeout=20.0)
        self.assertEqual(r.error_code, TrajectoryResult.NOT_READY, r.error_string)
        time.sleep(0.2)  # the injected fault lasts 50 ms of loop time
        reply = reset()
        self.assertTrue(reply.success, reply.message)
        state, r = self.send(self.goal(type=TrajectoryGoal.STEP, target=[12e-6, 0.0], duration=0.2))
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string)
        self.check_tracking(r, [0])

    # ---- StageState.active_goal ----
    STATE_DECIMATION = 100   # samples per StageState (200 Hz at 20 kHz, the driver's default)
    CLEAR_MARGIN = 20000     # samples (1 s of loop time) after the result by which the goal must be cleared

    def goal_id(self):
        gh = self.client.gh  # the SimpleActionClient's handle of the goal it sent last
        return gh.comm_state_machine.action_goal.goal_id.id

    def assert_goal_cleared_after_result(self, goal_id):
        seen = self.states.max_index
        first, last = seen + self.CLEAR_MARGIN, seen + self.CLEAR_MARGIN + 4000
        self.ask_for_loop_time(1.5)
        self.assertTrue(self.states.wait_for(last), "no /xystage/state up to sample %d" % last)
        after = self.states.between(first, last)
        self.assertGreaterEqual(len(after), 30, "states missing after the result")
        named = {i: g for i, g in after.items() if g != ""}
        self.assertEqual(named, {}, "active_goal still set 1 s of loop time after the result of goal %s" % goal_id)

    def test_k_state_names_the_executing_goal_and_clears_it_afterwards(self):
        state, r = self.send(self.goal(type=TrajectoryGoal.STEP, target=[14e-6, 0.0], duration=0.2))
        self.assertEqual(state, GoalStatus.SUCCEEDED, r.error_string)
        step_id = self.goal_id()
        self.assertTrue(step_id, "the client's goal has no id")
        # Every state taken from a sample of the move carries the goal's id (the driver tags by sample index).
        self.assertTrue(self.states.wait_for(r.window_last_index))
        during = self.states.between(r.trajectory_first_index, r.window_last_index)
        expected = (r.window_last_index - r.trajectory_first_index) // self.STATE_DECIMATION
        self.assertGreaterEqual(len(during), expected, "states missing during the move")
        wrong = {i: g for i, g in during.items() if g != step_id}
        self.assertEqual(wrong, {}, "states during the move of goal %s name another goal" % step_id)
        self.assert_goal_cleared_after_result(step_id)

        # A cancelled goal: named while it runs, cleared after the preemption; a new goal gets a new id.
        self.client.send_goal(self.goal(type=TrajectoryGoal.SINE, mode=ControllerMode.FEEDFORWARD_FEEDBACK,
                                        offset=[20e-6, 20e-6], amplitude=2.5e-6, frequency=1.0, cycles=40))
        deadline = time.time() + 30.0
        while self.client.get_state() != GoalStatus.ACTIVE and time.time() < deadline:
            time.sleep(0.01)
        sine_id = self.goal_id()
        self.assertNotEqual(sine_id, step_id)
        time.sleep(0.5)
        running = self.states.max_index
        self.assertGreater(running, r.window_last_index)
        self.assertEqual(self.states.between(running, running)[running], sine_id,
                         "the latest state while the sine runs does not name its goal")
        self.client.cancel_goal()
        self.assertTrue(self.client.wait_for_result(rospy.Duration(30.0)), "no result after cancel")
        self.assertEqual(self.client.get_state(), GoalStatus.PREEMPTED)
        self.assert_goal_cleared_after_result(sine_id)


if __name__ == "__main__":
    rostest.rosrun(PKG, "trajectory_action", TrajectoryActionTest, sys.argv)
