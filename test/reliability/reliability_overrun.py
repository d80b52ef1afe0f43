#!/usr/bin/python3
"""rostest (real-time pacing): a loop-overrun storm -- every cycle made longer than the 50 us period with
InjectFault LOOP_OVERRUN -- and a CPU hog beside the loop. Deadline misses must be counted (state, samples,
the goal's result) and reported on /diagnostics; the loop and the stage keep running, no sample is lost
silently, and a goal succeeds afterwards. Overruns are not a fault: the stage is not put in its safe state."""
import multiprocessing
import sys
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from xystage_msgs.msg import FaultFlags, SampleBlock
from xystage_msgs.srv import InjectFault, InjectFaultRequest

import stage_testing as st

PERIOD = 5e-5       # s
OVERRUN = 6e-5      # s of extra computation in every cycle: longer than the period
STORM = 0.5         # s


def burn(seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        pass


class Overrun(unittest.TestCase):
    def setUp(self):
        self.state = st.StateWatcher()
        self.client = st.trajectory_client()
        self.diagnostics = []
        self.flagged = [0]
        self.blocks_lost = [0]
        self.blocks_skipped = [0]
        self.unexplained_jumps = [0]   # index jumps between blocks not covered by lost_before + skipped_before
        self.next_index = [None]
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.diagnostics.append, queue_size=100)
        rospy.Subscriber(st.NS + "/samples", SampleBlock, self.on_block, queue_size=1000)
        rospy.wait_for_service(st.NS + "/driver/inject_fault", timeout=60)
        self.inject = rospy.ServiceProxy(st.NS + "/driver/inject_fault", InjectFault)
        self.state.wait_alive()

    def on_block(self, block):
        self.flagged[0] += sum(1 for f in block.flags if f & FaultFlags.DEADLINE_MISSED)
        self.blocks_lost[0] += block.lost_before
        self.blocks_skipped[0] += block.skipped_before
        expected = self.next_index[0]
        if expected is not None and block.first_index != expected + block.lost_before + block.skipped_before:
            self.unexplained_jumps[0] += 1
        if block.skipped_before and block.count and not block.flags[0] & FaultFlags.SAMPLES_SKIPPED:
            self.unexplained_jumps[0] += 1
        self.next_index[0] = block.first_index + block.count

    def reported_misses(self, start):
        """Largest 'missed deadlines' value the driver's diagnostics reported after index `start`, and whether
        a status of level WARN or worse said so."""
        value, warned = 0, False
        for array in self.diagnostics[start:]:
            for status in array.status:
                keys = {kv.key: kv.value for kv in status.values}
                if "missed deadlines" in keys:
                    value = max(value, int(keys["missed deadlines"]))
                    warned |= status.level >= DiagnosticStatus.WARN and "deadlines missed" in status.message
        return value, warned

    def test_overrun_storm_and_cpu_hog_are_counted_reported_and_survived(self):
        tally = st.Tally("loop overrun")
        st.run_goal(self.client, st.step_goal(20e-6, 20e-6, 0.02))
        # Given a goal running on the real-time loop
        progress = [0.0]
        self.client.send_goal(st.sine_goal(amplitude=2e-6, frequency=1.0, cycles=4),
                              feedback_cb=lambda f: progress.__setitem__(0, f.progress))
        st.wait_for(lambda: progress[0] > 0.1, 60.0, "the goal to start moving")
        before = self.state.wait_alive(states=5)
        first_diag, flagged_before = len(self.diagnostics), self.flagged[0]
        # When every cycle overruns its period for STORM seconds
        answer = self.inject(fault=InjectFaultRequest.LOOP_OVERRUN, axis=0, value=OVERRUN, duration=STORM)
        tally.case("overrun storm injected", answer.success, answer.message)
        time.sleep(STORM + 2.5)  # the storm, then at least two 1 Hz diagnostics updates
        after = self.state.wait_alive(states=20)
        missed = after.missed_deadlines - before.missed_deadlines
        # Then: each overrun cycle misses its deadline (wholly missed periods are skipped and counted too)
        tally.case("deadline misses counted in the state (>= half the storm's periods)",
                   missed >= 0.5 * STORM / PERIOD, f"{missed} missed during {STORM / PERIOD:.0f} periods")
        tally.case("missed samples flagged DEADLINE_MISSED in the sample stream",
                   self.flagged[0] - flagged_before > 0, f"{self.flagged[0] - flagged_before} samples flagged")
        reported, warned = self.reported_misses(first_diag)
        tally.case("diagnostics report the misses (WARN, 'missed deadlines' key)",
                   warned and reported >= after.missed_deadlines - missed // 2,
                   f"diagnostics: {reported} missed, state: {after.missed_deadlines}")
        tally.case("the loop keeps running, not in its safe state",
                   after.sample_index > before.sample_index and not after.fault_flags & FaultFlags.SAFE_STATE,
                   f"sample {before.sample_index} -> {after.sample_index}, flags 0x{after.fault_flags:x}")
        st.wait_for(lambda: self.client.get_state() in st.TERMINAL_STATES and self.client.get_result() is not None,
                    120.0, "the goal to end and its result to arrive")  # status and result: two topics
        result = self.client.get_result()
        tally.case("the goal during the storm ends and its result counts the misses",
                   st.TERMINAL_STATES[self.client.get_state()] == "SUCCEEDED" and result.missed_deadlines >= missed // 2,
                   f"{st.TERMINAL_STATES[self.client.get_state()]}, result.missed_deadlines {result.missed_deadlines}")
        # The state and the sample blocks travel on different connections, and a loss is counted in the state
        # at once but reported by the next block drained: wait (bounded) for the two counts to agree.
        def lost_in_state():
            return self.state.latest.lost_samples - before.lost_samples
        try:
            st.wait_for(lambda: lost_in_state() == self.blocks_lost[0], 10.0, "the lost-sample counts to agree")
            agree = True
        except st.WaitTimeout:
            agree = False
        tally.case("no sample lost silently (state lost_samples == SampleBlock lost_before)",
                   agree, f"state {lost_in_state()}, blocks {self.blocks_lost[0]}")
        # With realtime/on_missed_deadline: skip (driver.yaml) each overrun skips >= 1 index to stay on the
        # wall-clock grid: counted in the state, told by the blocks (skipped_before, SAMPLES_SKIPPED), never a gap.
        def skipped_in_state():
            return self.state.latest.skipped_samples - before.skipped_samples
        try:
            st.wait_for(lambda: skipped_in_state() <= self.blocks_skipped[0], 10.0, "the skip counts to agree")
        except st.WaitTimeout:
            pass
        tally.case("skipped indices counted and told by the blocks (state skipped_samples, SampleBlock "
                   "skipped_before), every index jump explained",
                   skipped_in_state() > 0 and self.blocks_skipped[0] >= skipped_in_state()
                   and self.unexplained_jumps[0] == 0,
                   f"state {skipped_in_state()}, blocks {self.blocks_skipped[0]}, "
                   f"unexplained jumps {self.unexplained_jumps[0]}")

        # Given a CPU hog on every core beside the loop, for 3 s
        quiet = self.state.wait_alive(states=5)
        hogs = [multiprocessing.Process(target=burn, args=(3.0,)) for _ in range(multiprocessing.cpu_count())]
        for hog in hogs:
            hog.start()
        for hog in hogs:
            hog.join()
        loaded = self.state.wait_alive(states=20)
        hog_missed = loaded.missed_deadlines - quiet.missed_deadlines
        # Then the loop keeps running (how many deadlines it misses is this machine's business: reported)
        tally.case("the loop keeps running beside a CPU hog, not in its safe state",
                   loaded.sample_index > quiet.sample_index + 0.5 * 3.0 / PERIOD
                   and not loaded.fault_flags & FaultFlags.SAFE_STATE,
                   f"{loaded.sample_index - quiet.sample_index} samples, {hog_missed} deadlines missed in 3 s "
                   f"with {len(hogs)} hog processes")
        end, _ = st.run_goal(self.client, st.step_goal(15e-6, 25e-6, 0.02))
        tally.case("a goal succeeds after the storm and the hog", end == "SUCCEEDED", end)
        crashed = st.dead_nodes((st.NS + "/manager",))
        tally.summary(len(crashed), f", {missed} deadlines missed in the storm, {hog_missed} beside the CPU hog")
        self.assertEqual(crashed, [])
        self.assertEqual(tally.failures, [], "\n".join(tally.failures))


if __name__ == "__main__":
    rospy.init_node("reliability_overrun", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_overrun", Overrun, sys.argv)
