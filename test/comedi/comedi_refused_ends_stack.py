#!/usr/bin/python3
"""A driver that cannot open its device ends the whole stack at once, with one message naming the device.

Not a rostest (rostest owns its master and its launch ends with the stack): this script runs `stage.launch
backend:=comedi` through roslaunch on a master port of its own, twice: with no board at all (comedilib finds no
/dev/comedi0) and with the fake NI-6221 (LD_PRELOAD) whose range table is wrong. Each time roslaunch must end by
itself within END_BOUND s (the driver's loader is required), the driver's FATAL must name the device once, and the
controller must not be left waiting for a sample loop that never comes. Registered with ctest by xystage_bringup's
CMakeLists (catkin_run_tests_target).

    /usr/bin/python3 test/comedi/comedi_refused_ends_stack.py --text   # by hand, after a build and tests build
"""
import os
import re
import signal
import socket
import subprocess
import tempfile
import time
import unittest

import rosunit

END_BOUND = 60.0   # wall s from roslaunch's start to its end (start-up of a few nodes on a loaded 2-core machine)
NO_BOARD = "comedi device /dev/comedi0: cannot open (No such file or directory)"
WRONG_RANGES = "comedi device /dev/comedi0: analog-input subdevice 0 channel 0 has no voltage range covering [0, 10] V"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_stack(extra_env):
    """roslaunch stage.launch backend:=comedi on a master of its own; (ended, seconds, output)."""
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://localhost:{port}/", **extra_env)
    with tempfile.TemporaryFile("w+") as log:
        started = time.monotonic()
        launch = subprocess.Popen(["roslaunch", "-p", str(port), "xystage_bringup", "stage.launch", "backend:=comedi",
                                   "pacing:=realtime", "model:=false", "viz:=false"],
                                  stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        try:
            launch.wait(END_BOUND)
            ended = True
        except subprocess.TimeoutExpired:
            ended = False
            os.killpg(launch.pid, signal.SIGINT)
            try:
                launch.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(launch.pid, signal.SIGKILL)
                launch.wait()
        seconds = time.monotonic() - started
        log.seek(0)
        return ended, seconds, log.read()


class RefusedDeviceEndsTheStack(unittest.TestCase):
    def check(self, extra_env, reason):
        ended, seconds, output = run_stack(extra_env)
        print(f"[comedi] {reason[:40]}...: roslaunch ended {ended} after {seconds:.1f} s", flush=True)
        self.assertTrue(ended, f"roslaunch still running after {END_BOUND} s:\n{output[-3000:]}")
        fatal = [line for line in output.splitlines() if "FATAL" in line and "/xystage/driver: refusing to start" in line]
        self.assertEqual(len(fatal), 1, output[-3000:])
        self.assertIn(reason, fatal[0])
        self.assertEqual(fatal[0].count("comedi device "), 1, fatal[0])
        self.assertRegex(output, re.escape("REQUIRED process [xystage/driver-"))
        self.assertNotIn("no sample loop", output)   # the controller was not left waiting for one

    def test_without_a_board_the_stack_ends_naming_the_device(self):
        self.check({"LD_PRELOAD": ""}, NO_BOARD)

    def test_with_a_wrong_range_table_the_stack_ends_naming_the_channel(self):
        shm = f"/dev/shm/fake_comedi_refused_{os.getpid()}"
        try:
            self.check({"LD_PRELOAD": "libxystage_fake_comedi.so", "FAKE_COMEDI_FAULT": "wrong_ranges",
                        "FAKE_COMEDI_SHM": shm}, WRONG_RANGES)
        finally:
            if os.path.exists(shm):
                os.remove(shm)


if __name__ == "__main__":
    rosunit.unitrun("xystage_bringup", "comedi_refused_ends_stack", RefusedDeviceEndsTheStack)
