#!/usr/bin/python3
"""Issue 11 item 5, lost master: a restarted ROS master knows none of the stack's nodes (roscpp never
re-registers), so without the fix the stack stays half-alive: nothing can find it, command it or stop it.

Not a rostest: rostest owns its master and ends the test when the master dies. This script starts its own
rosmaster on a free port, brings the stack up with `stage.launch` (real-time pacing, no model node or viz)
through roslaunch, runs a long sine, kills the master (SIGKILL) and starts a new one on the same port. It then
requires, from the StageState subscription made before the kill (peer-to-peer connections outlive the master):
MASTER_LOST and SAFE_STATE within HOLD_BOUND s of the kill, the output and the reference constant from then on
(held), the running goal ABORTED naming MASTER_LOST; and that the manager exits with status 3 about
master_loss/shutdown_after s after the kill and roslaunch (required="true") takes the rest of the stack down,
with the ERROR naming the master's URI. Registered with ctest by xystage_bringup's CMakeLists (catkin_run_tests_target).

    /work/.../isolated.sh /usr/bin/python3 test/reliability/reliability_master.py --text   # by hand, after a build
"""
import os
import re
import signal
import socket
import subprocess
import tempfile
import time
import unittest

SHUTDOWN_AFTER = 5.0     # s, master_loss_shutdown_after: long enough for the new master to be up (slow when loaded)
HOLD_BOUND = 1.0         # s from the kill to the first state showing MASTER_LOST (check_period 0.2 s + delivery)
SHUTDOWN_MARGIN = 8.0    # s beyond SHUTDOWN_AFTER for the manager to end (stop ramp 0.5 s, roscpp shutdown)
RESTART_DELAY = 0.5      # s between killing the master and starting the new one
HOLD_TOLERANCE = 1e-9    # V: a held output does not move at all (the position, and the reference that the loop
                         # reports as the position while safe, still settle under the held voltage)
EXIT_STATUS = 3          # the manager's exit status after a lost master (driver_nodelet.cpp)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


PORT = free_port()
MASTER_URI = f"http://localhost:{PORT}/"
os.environ["ROS_MASTER_URI"] = MASTER_URI  # before rospy is imported: this process talks to our master only

import rospy  # noqa: E402
import rosunit  # noqa: E402
from xystage_msgs.msg import FaultFlags, StageState, TrajectoryResult  # noqa: E402

import stage_testing as st  # noqa: E402


def start_master():
    master = subprocess.Popen(["rosmaster", "--core", "-p", str(PORT)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
    import xmlrpc.client
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline:
        try:
            xmlrpc.client.ServerProxy(MASTER_URI).getPid("/reliability_master")
            return master
        except OSError:
            time.sleep(0.05)
    raise st.WaitTimeout(f"rosmaster on port {PORT} did not answer within 20 s")


def stop(process, sig=signal.SIGINT, timeout=15.0):
    if process is None or process.poll() is not None:
        return
    os.killpg(process.pid, sig)
    try:
        process.wait(timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()


class MasterLoss(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.master = start_master()
        cls.log = tempfile.NamedTemporaryFile("w+", prefix="reliability_master_", suffix=".log", delete=False)
        cls.launch = subprocess.Popen(
            ["roslaunch", "xystage_bringup", "stage.launch", "pacing:=realtime", "model:=false", "viz:=false",
             f"master_loss_shutdown_after:={SHUTDOWN_AFTER}"],
            stdout=cls.log, stderr=subprocess.STDOUT, start_new_session=True)
        rospy.init_node("reliability_master", anonymous=True, disable_signals=True)
        cls.tally = st.Tally("master loss")

    @classmethod
    def tearDownClass(cls):
        stop(cls.launch)
        stop(cls.master)
        cls.log.close()

    def test_restarted_master_holds_the_stage_and_ends_the_stack_with_status_3(self):
        tally = self.tally
        held_states = []   # every state showing MASTER_LOST, in arrival order
        first_lost = []    # arrival time (monotonic) of the first one

        def on_state(msg):
            if msg.fault_flags & FaultFlags.MASTER_LOST:
                if not first_lost:
                    first_lost.append(time.monotonic())
                held_states.append(msg)
        # subscribed while the master answers: the connection to the driver then outlives the master
        sub = rospy.Subscriber(st.NS + "/state", StageState, on_state, queue_size=50)
        state = st.StateWatcher()
        client = st.trajectory_client(timeout=60.0)
        manager_pid = st.node_pid(st.NS + "/manager")
        self.assertIsNotNone(manager_pid)
        # Given a 1 Hz sine that runs for 20 s
        client.send_goal(st.sine_goal(amplitude=5e-6, frequency=1.0, cycles=20))
        st.wait_for(lambda: state.latest is not None and state.latest.active_goal != "", 20.0, "the sine to start")
        time.sleep(0.5)
        moving = state.wait_alive()
        self.assertEqual(held_states, [], "MASTER_LOST before the master was killed")

        # When the master is killed and a new one starts on the same port
        killed_at = time.monotonic()
        os.killpg(self.master.pid, signal.SIGKILL)
        self.master.wait()
        time.sleep(RESTART_DELAY)
        type(self).master = start_master()
        restarted_after = time.monotonic() - killed_at

        # Then the loop holds within HOLD_BOUND s
        st.wait_for(lambda: first_lost, HOLD_BOUND + 5.0, "a state showing MASTER_LOST")
        hold_latency = first_lost[0] - killed_at
        tally.case("MASTER_LOST within the bound", hold_latency <= HOLD_BOUND,
                   f"{hold_latency:.2f} s after the kill (bound {HOLD_BOUND} s)")
        first = held_states[0]
        tally.case("safe state with MASTER_LOST", bool(first.fault_flags & FaultFlags.SAFE_STATE),
                   f"fault_flags 0x{first.fault_flags:x}")
        st.wait_for(lambda: len(held_states) >= 40, 10.0, "40 held states")
        held = held_states[:40]  # well before shutdown_after, when the stop ramp moves the output to rest
        drift = max(max(abs(a - b) for a, b in zip(s.command, first.command)) for s in held)
        tally.case("output held", drift <= HOLD_TOLERANCE,
                   f"command moved {drift:.3g} V over {len(held)} states; "
                   f"command {list(first.command)} V (moving before: {list(moving.command)})")
        st.wait_for(lambda: client.get_state() in st.TERMINAL_STATES, 10.0, "the sine's result")
        result = client.get_result()
        aborted = (st.TERMINAL_STATES[client.get_state()] == "ABORTED" and result is not None and
                   result.error_code == TrajectoryResult.FAULT and "MASTER_LOST" in result.error_string)
        tally.case("running goal aborted naming MASTER_LOST", aborted,
                   f"{st.TERMINAL_STATES[client.get_state()]}: {result.error_string if result else None}")
        sub.unregister()

        # And the manager ends with status 3 after shutdown_after, roslaunch takes the rest down
        def manager_gone():
            try:
                with open(f"/proc/{manager_pid}/stat") as f:  # a zombie until roslaunch reaps it
                    return f.read().split()[2] == "Z"
            except FileNotFoundError:
                return True
        st.wait_for(manager_gone, SHUTDOWN_AFTER + SHUTDOWN_MARGIN, "the manager to end")
        ended_after = time.monotonic() - killed_at
        tally.case("manager ended after shutdown_after", SHUTDOWN_AFTER - 0.5 <= ended_after,
                   f"{ended_after:.2f} s after the kill (shutdown_after {SHUTDOWN_AFTER} s)")
        try:
            self.launch.wait(20.0)
            launch_status = self.launch.returncode
        except subprocess.TimeoutExpired:
            launch_status = None
        tally.case("roslaunch ended the stack (required manager)", launch_status is not None,
                   f"roslaunch exit status {launch_status}, {time.monotonic() - killed_at:.2f} s after the kill")
        self.log.flush()
        with open(self.log.name) as f:
            log = f.read()
        died = re.search(r"process has died \[pid %d, exit code (-?\d+)" % manager_pid, log)
        status = int(died.group(1)) if died else None
        tally.case("manager exit status 3", status == EXIT_STATUS, f"exit code {status} (roslaunch's report)")
        names_uri = re.search(r"lost the ROS master %s" % re.escape(MASTER_URI), log) is not None
        says_why = "roscpp does not re-register" in log and "shutting the stack down" in log
        restarted = "no longer lists this node (restarted" in log
        tally.case("ERROR names the master URI and what happened", names_uri and says_why,
                   f"the final message says the master {'was restarted' if restarted else 'does not answer'} "
                   f"(new master up {restarted_after:.1f} s after the kill); log {self.log.name}")
        crashed = 1 if status is not None and status < 0 else 0
        tally.summary(crashed, f", hold {hold_latency:.2f} s after the kill, manager ended {ended_after:.2f} s "
                               f"after it (shutdown_after {SHUTDOWN_AFTER} s), exit status {status}, new master up "
                               f"{restarted_after:.1f} s after the kill")
        self.assertEqual(tally.failures, [], "\n" + log[-3000:])


if __name__ == "__main__":
    rosunit.unitrun("xystage_bringup", "reliability_master", MasterLoss)
