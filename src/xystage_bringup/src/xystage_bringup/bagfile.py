"""Read a recorded tracking run: the full-rate samples and, per trajectory goal, the goal and its result."""
from dataclasses import dataclass
from typing import List, Optional

import rosbag

from xystage_bringup.samples import SampleSeries

# actionlib_msgs/GoalStatus values
STATUS_NAMES = {0: "PENDING", 1: "ACTIVE", 2: "PREEMPTED", 3: "SUCCEEDED", 4: "ABORTED", 5: "REJECTED",
                6: "PREEMPTING", 7: "RECALLING", 8: "RECALLED", 9: "LOST"}


@dataclass
class GoalRecord:
    """One trajectory goal as seen on the action topics: what was asked and what the server answered."""
    goal_id: str
    goal: object                 # xystage_msgs/TrajectoryGoal
    stamp: float                 # s, when the goal was sent (header stamp of the action goal)
    result: Optional[object] = None   # xystage_msgs/TrajectoryResult, None when no result was recorded
    status: Optional[int] = None      # actionlib_msgs/GoalStatus of the result

    @property
    def status_name(self) -> str:
        return STATUS_NAMES.get(self.status, "NO RESULT") if self.status is not None else "NO RESULT"

    @property
    def succeeded(self) -> bool:
        return self.status == 3 and self.result is not None and self.result.error_code == 0


@dataclass
class Recording:
    samples: SampleSeries
    goals: List[GoalRecord]
    path: str


def topic_names(namespace: str) -> dict:
    ns = "/" + namespace.strip("/")
    return {"samples": ns + "/samples", "goal": ns + "/trajectory/goal", "result": ns + "/trajectory/result"}


def read_recording(path: str, namespace: str = "xystage") -> Recording:
    topics = topic_names(namespace)
    blocks = []
    goals = {}
    order = []
    with rosbag.Bag(path, "r") as bag:
        present = set(bag.get_type_and_topic_info().topics)
        if topics["samples"] not in present:
            raise ValueError(f"{path}: no {topics['samples']} topic (topics: {sorted(present)})")
        for topic, message, _ in bag.read_messages(topics=list(topics.values())):
            if topic == topics["samples"]:
                blocks.append(message)
            elif topic == topics["goal"]:
                goal_id = message.goal_id.id
                if goal_id not in goals:
                    order.append(goal_id)
                goals[goal_id] = GoalRecord(goal_id, message.goal, message.header.stamp.to_sec())
            elif topic == topics["result"]:
                goal_id = message.status.goal_id.id
                record = goals.get(goal_id)
                if record is None:   # result of a goal sent before the recording started
                    record = GoalRecord(goal_id, None, message.header.stamp.to_sec())
                    goals[goal_id] = record
                    order.append(goal_id)
                record.result = message.result
                record.status = message.status.status
    blocks.sort(key=lambda block: block.first_index)
    return Recording(SampleSeries.from_blocks(blocks), [goals[g] for g in order], path)
