#!/usr/bin/python3
"""rostest: kill -9 of the recorder or of a client in the middle of a run does not stop the stage or corrupt
the driver's state, and a bag cut short is still readable up to the cut (after `rosbag reindex`)."""
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import rospy
import rostest

import stage_testing as st
from xystage_bringup.recording import wait_for_recorder

RECORDER = st.NS + "/recorder"

CLIENT = """
import rospy, stage_testing as st
rospy.init_node('reliability_doomed_client', anonymous=True)
client = st.trajectory_client()
client.send_goal(st.sine_goal(amplitude=2e-6, frequency=1.0, cycles=20))
print('SENT', flush=True)
rospy.spin()
"""


class Kill(unittest.TestCase):
    def setUp(self):
        self.state = st.StateWatcher()
        self.client = st.trajectory_client()
        self.state.wait_alive()

    def test_stage_survives_killed_recorder_and_client_and_the_cut_bag_is_readable(self):
        tally = st.Tally("data integrity")
        with tempfile.TemporaryDirectory() as folder:
            # Given the user's recorder (launch/record.launch: lossless_recorder) running while the stage
            # tracks a long sine
            bag = os.path.join(folder, "cut.bag")
            launch = subprocess.Popen(["roslaunch", "xystage_bringup", "record.launch", f"bag:={bag}"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            self.addCleanup(lambda: launch.poll() is not None or launch.send_signal(signal.SIGINT))
            wait_for_recorder(RECORDER, st.NS + "/samples", 60.0)
            progress = [0.0]
            self.client.send_goal(st.sine_goal(amplitude=2e-6, frequency=1.0, cycles=20),
                                  feedback_cb=lambda feedback: progress.__setitem__(0, feedback.progress))
            st.wait_for(lambda: progress[0] > 0.3, 120.0, "the sine to be 30 % done")
            # When the recorder is killed with SIGKILL mid-run
            before = self.state.wait_alive(states=2)
            written = int(rospy.get_param(RECORDER + "/written_end", 0))
            os.kill(st.node_pid(RECORDER), signal.SIGKILL)
            after = self.state.wait_alive(states=20)
            tally.case("state keeps flowing after recorder SIGKILL", after.sample_index > before.sample_index,
                       f"sample {before.sample_index} -> {after.sample_index}")
            tally.case("no fault after recorder SIGKILL", (after.fault_flags & 0xFF) == 0,
                       f"flags 0x{after.fault_flags:x}")
            tally.case("no lost samples in the loop", after.lost_samples == before.lost_samples,
                       f"{before.lost_samples} -> {after.lost_samples}")
            # The terminal status and the result travel on different topics: wait for both.
            st.wait_for(lambda: self.client.get_state() in st.TERMINAL_STATES and self.client.get_result() is not None,
                        120.0, "the sine to finish and its result to arrive")
            result = self.client.get_result()
            tally.case("the goal running during the kill still succeeds",
                       st.TERMINAL_STATES[self.client.get_state()] == "SUCCEEDED" and result.lost_samples == 0,
                       f"{st.TERMINAL_STATES[self.client.get_state()]}, {result.lost_samples} samples lost")
            launch.send_signal(signal.SIGINT)
            launch.wait(timeout=30)
            # Then the cut bag, once reindexed, is readable up to the cut and has no gap
            active = bag + ".active"
            tally.case("the recorder left its unfinished bag", os.path.exists(active) and not os.path.exists(bag),
                       os.path.basename(active))
            fixed_dir = os.path.join(folder, "reindexed")
            os.mkdir(fixed_dir)
            reindex = subprocess.run(["rosbag", "reindex", "--output-dir", fixed_dir, active], check=False,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            readable, samples, gaps, end = False, 0, ["no bag"], 0
            try:
                samples, gaps, blocks = st.sample_gaps(os.path.join(fixed_dir, os.path.basename(active)))
                end = blocks[-1][0] + blocks[-1][1] if blocks else 0
                readable = True
            except Exception as error:  # noqa: BLE001 -- report whatever rosbag raises
                gaps = [f"{error}; reindex said {reindex.stderr.strip()[-200:]}"]
            tally.case("cut bag readable after rosbag reindex", readable and samples > 0,
                       f"{samples} samples up to index {end}")
            tally.case("cut bag has no gap up to the cut", readable and not gaps, str(gaps[:3]))
            # rosbag writes in chunks (768 kB, ~11 000 samples): only the chunk open at the kill is lost
            tally.case("the cut lost at most the chunk being written (< 20 000 samples)",
                       readable and end >= written - 20000,
                       f"recorder had written up to {written}, the reindexed bag ends at {end}")

            # Given a client process that sent a long goal; when it is killed with SIGKILL
            here = os.path.dirname(os.path.abspath(__file__))
            env = dict(os.environ, PYTHONPATH=here + os.pathsep + os.environ.get("PYTHONPATH", ""))
            doomed = subprocess.Popen([sys.executable, "-c", CLIENT], stdout=subprocess.PIPE, text=True, env=env)
            sent = doomed.stdout.readline().strip()
            time.sleep(1.0)
            doomed.send_signal(signal.SIGKILL)
            doomed.wait()
            alive = self.state.wait_alive(states=20)
            tally.case("state keeps flowing after client SIGKILL", sent == "SENT" and (alive.fault_flags & 0xFF) == 0,
                       f"client said {sent!r}, flags 0x{alive.fault_flags:x}")
            # Then the next client's goal takes over and succeeds
            end_state, _ = st.run_goal(self.client, st.step_goal(18e-6, 22e-6, 0.02))
            tally.case("a new goal succeeds after the client died", end_state == "SUCCEEDED", end_state)
        crashed = st.dead_nodes((st.NS + "/manager",))
        tally.summary(len(crashed), f", {samples} samples read from the cut bag")
        self.assertEqual(crashed, [])
        self.assertEqual(tally.failures, [], "\n".join(tally.failures))


if __name__ == "__main__":
    rospy.init_node("reliability_kill", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_kill", Kill, sys.argv)
