"""Working with the stack's recorder node (launch/record.launch, lossless_recorder) from a client."""
import os
import time

import rosgraph
import rosnode
import rospy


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
    """Wait until the recorder has written every sample before loop index `samples_end` (its ~written_end
    parameter),
    stop it, and wait until the bag is closed (<bag>.active renamed to <bag>)."""
    deadline = time.monotonic() + timeout
    written = 0
    while written < samples_end:
        if time.monotonic() > deadline:
            raise RuntimeError(f"recorder {recorder} wrote samples only up to index {written} within "
                               f"{timeout:.0f} s, {samples_end} needed")
        time.sleep(0.2)
        written = int(rospy.get_param(recorder + "/written_end", 0))
    rosnode.kill_nodes([recorder])
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if os.path.exists(bag) and not os.path.exists(bag + ".active"):
            return
        time.sleep(0.2)
    raise RuntimeError(f"the recording {bag} was not closed within {timeout:.0f} s")
