"""Working with the stack's recorder node (launch/record.launch, lossless_recorder) from a client."""
import os
import threading
import time

import rosgraph
import rosnode
import rospy
from std_msgs.msg import UInt64


def wait_for_recorder(recorder: str, topic: str, timeout: float) -> None:
    """Until `recorder` subscribes `topic`: it records only what arrives after that."""
    master = rosgraph.Master(rospy.get_name())
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        _, subscribers, _ = master.getSystemState()
        if recorder in dict(subscribers).get(topic, []):
            time.sleep(1.0)   # registration precedes the connection by a little
            return
        time.sleep(0.2)
    raise RuntimeError(f"recorder {recorder} did not subscribe {topic} within {timeout:.0f} s "
                       f"(start the stack with record:=true)")


def close_recording(recorder: str, bag: str, samples_end: int, timeout: float) -> None:
    """Wait until the recorder has written every sample before loop index `samples_end` (its ~written_end),
    stop it, and wait until the bag is closed (<bag>.active renamed to <bag>)."""
    written = [0]
    arrived = threading.Event()

    def on_progress(message):
        written[0] = message.data
        if message.data >= samples_end:
            arrived.set()
    subscriber = rospy.Subscriber(recorder + "/written_end", UInt64, on_progress)
    caught_up = arrived.wait(timeout)
    subscriber.unregister()
    if not caught_up:
        raise RuntimeError(f"recorder {recorder} wrote samples only up to index {written[0]} within {timeout:.0f} s, "
                           f"{samples_end} needed")
    rosnode.kill_nodes([recorder])
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if os.path.exists(bag) and not os.path.exists(bag + ".active"):
            return
        time.sleep(0.2)
    raise RuntimeError(f"the recording {bag} was not closed within {timeout:.0f} s")
