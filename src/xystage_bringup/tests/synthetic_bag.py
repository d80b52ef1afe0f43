"""Writes bags of synthetic tracking runs whose metrics are known in closed form (report tests)."""
import math

import numpy as np
import rosbag
import rospy
from actionlib_msgs.msg import GoalStatus
from xystage_msgs.msg import SampleBlock, TrajectoryActionGoal, TrajectoryActionResult, TrajectoryResult

TS = 5e-5
BLOCK = 200


class SyntheticRun:
    """Accumulates samples (reference, position per axis) and goals; write() makes the bag."""

    def __init__(self):
        self.reference = [[], []]
        self.position = [[], []]
        self.command = [[], []]  # V; zeros where add() was given none
        self.goals = []          # (goal, result, status, first index of the goal)
        self.drop_blocks = set() # block numbers left out of the bag (gap tests)

    @property
    def next_index(self) -> int:
        return sum(len(chunk) for chunk in self.reference[0])

    def add(self, reference_xy, position_xy, command_xy=None) -> int:
        """Append samples (m; command in V, zeros when None); returns the loop index of the first one."""
        first = self.next_index
        for axis in (0, 1):
            self.reference[axis].append(np.asarray(reference_xy[axis], dtype=float))
            self.position[axis].append(np.asarray(position_xy[axis], dtype=float))
            n = self.reference[axis][-1].size
            self.command[axis].append(np.zeros(n) if command_xy is None else np.asarray(command_xy[axis], dtype=float))
        return first

    def add_goal(self, goal, first, window_first, window_last, status=GoalStatus.SUCCEEDED, **result_fields):
        result = TrajectoryResult()
        result.trajectory_first_index = first
        result.window_first_index = window_first
        result.window_last_index = window_last
        result.sample_count = window_last - window_first + 1
        for name, value in result_fields.items():
            setattr(result, name, value)
        self.goals.append((goal, result, status, first))
        return result

    def write(self, path: str) -> None:
        reference = [np.concatenate(r) for r in self.reference]
        position = [np.concatenate(p) for p in self.position]
        command = [np.concatenate(c) for c in self.command]
        total = reference[0].size
        with rosbag.Bag(path, "w") as bag:
            goals = sorted(self.goals, key=lambda g: g[3])
            pending_results = []
            for number, start in enumerate(range(0, total, BLOCK)):
                stop = min(total, start + BLOCK)
                stamp = rospy.Time.from_sec(1.0 + start * TS)
                while goals and goals[0][3] <= start:
                    goal, result, status, first = goals.pop(0)
                    bag.write("/xystage/trajectory/goal", self._action_goal(goal, first, stamp), stamp)
                    pending_results.append((result, status, first))
                if number not in self.drop_blocks:
                    bag.write("/xystage/samples", self._block(reference, position, command, start, stop, stamp), stamp)
                for item in list(pending_results):
                    result, status, first = item
                    if result.window_last_index < stop:
                        bag.write("/xystage/trajectory/result", self._action_result(result, status, first, stamp),
                                  stamp)
                        pending_results.remove(item)

    @staticmethod
    def _block(reference, position, command, start, stop, stamp):
        block = SampleBlock()
        block.header.stamp = stamp
        block.first_index = start
        block.sample_period = TS
        block.count = stop - start
        block.reference_x = reference[0][start:stop].tolist()
        block.reference_y = reference[1][start:stop].tolist()
        block.position_x = position[0][start:stop].tolist()
        block.position_y = position[1][start:stop].tolist()
        block.command_x = command[0][start:stop].tolist()
        block.command_y = command[1][start:stop].tolist()
        zeros = [0.0] * block.count
        block.feedforward_x = block.feedforward_y = zeros
        block.mode_x = block.mode_y = bytes([1] * block.count)
        block.flags = [0] * block.count
        return block

    @staticmethod
    def _action_goal(goal, first, stamp):
        message = TrajectoryActionGoal()
        message.header.stamp = stamp
        message.goal_id.id = f"synthetic-{first}"
        message.goal_id.stamp = stamp
        message.goal = goal
        return message

    @staticmethod
    def _action_result(result, status, first, stamp):
        message = TrajectoryActionResult()
        message.header.stamp = stamp
        message.status.goal_id.id = f"synthetic-{first}"
        message.status.status = status
        message.result = result
        return message


def sine_with_error(offset, amplitude, frequency, error_amplitude, periods):
    """Reference offset + A sin(wt) and position = reference - e sin(wt): MTE = e, RMSTE = e / sqrt(2)."""
    t = np.arange(int(round(periods / frequency / TS))) * TS
    phase = np.sin(2 * math.pi * frequency * t)
    reference = offset + amplitude * phase
    return reference, reference - error_amplitude * phase


def first_order_step(initial, height, tau, duration):
    """Position initial + h (1 - exp(-t/tau)): time constant tau, rise time tau ln 9, 2 % settling tau ln 50."""
    t = np.arange(int(round(duration / TS))) * TS
    return np.full(t.size, initial + height), initial + height * (1.0 - np.exp(-t / tau))


def rail_limited_step(initial, height, speed, duration, rail=10.0):
    """A step that ramps at `speed` (m/s) with the command on `rail` (V) until it reaches the target, then
    holds at rail / 2: what an amplifier at the end of its range does. (reference, position, command)"""
    t = np.arange(int(round(duration / TS))) * TS
    position = initial + np.sign(height) * np.minimum(speed * t, abs(height))
    command = np.where(np.abs(position - initial) < abs(height), rail, rail / 2.0)
    return np.full(t.size, initial + height), position, command


def second_order_step(initial, height, zeta, natural_frequency, duration):
    """Underdamped unit-step response: overshoot exp(-zeta pi / sqrt(1 - zeta^2))."""
    t = np.arange(int(round(duration / TS))) * TS
    wd = natural_frequency * math.sqrt(1 - zeta * zeta)
    response = 1 - np.exp(-zeta * natural_frequency * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta * zeta)
                                                             * np.sin(wd * t))
    return np.full(t.size, initial + height), initial + height * response
