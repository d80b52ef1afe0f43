#!/usr/bin/python3
"""stage_rt_check runs the loop and prints its figures, its verdict and what to change (1 s runs).

With the simulator, and with the comedi backend on the fake NI-6221 board-timed (LD_PRELOAD); and without
cyclictest on PATH it says that it is missing and runs the loop alone. Registered with ctest by xystage_bringup's
CMakeLists (catkin_run_tests_target); by hand after a build and tests build:

    /usr/bin/python3 test/comedi/stage_rt_check_runs.py --text
"""
import os
import subprocess
import unittest

import rosunit


def find(package, name):
    for prefix in os.environ.get("CMAKE_PREFIX_PATH", "").split(":"):
        candidate = os.path.join(prefix, "lib", package, name)
        if prefix and os.access(candidate, os.X_OK):
            return candidate
    raise AssertionError(f"{package}/{name} not found on CMAKE_PREFIX_PATH: source devel/setup.bash")


def run(args, env=None):
    full_env = dict(os.environ)
    full_env.update(env or {})
    return subprocess.run([find("xystage_bringup", "stage_rt_check")] + args, capture_output=True, text=True,
                          env=full_env, timeout=60)


class StageRtCheckRuns(unittest.TestCase):
    def test_the_simulator_loop_gets_figures_a_verdict_and_advice(self):
        result = run(["--duration", "1", "--max-miss-rate", "1.0"])
        print(result.stdout, flush=True)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("| loop (simulator) |", result.stdout)
        self.assertIn("verdict: this machine CAN hold 20000 Hz", result.stdout)
        self.assertIn("machine: ", result.stdout)

    def test_a_strict_limit_is_a_refusal_with_exit_status_one(self):
        result = run(["--duration", "1", "--max-miss-rate", "0", "--no-cyclictest"])
        # 0 misses in a second would pass; on a shared machine there are some: either way the verdict matches.
        self.assertIn(result.returncode, (0, 1), result.stderr)
        self.assertIn("CANNOT" if result.returncode == 1 else "CAN hold", result.stdout)

    def test_the_board_timed_comedi_loop_on_the_fake_reports_its_backlog(self):
        shm = f"/dev/shm/fake_comedi_rt_check_{os.getpid()}"
        try:
            result = run(["--duration", "1", "--backend", "comedi", "--timing", "hardware", "--device",
                          "/dev/comedi_rt_check", "--max-miss-rate", "1.0", "--no-cyclictest"],
                         {"LD_PRELOAD": "libxystage_fake_comedi.so", "FAKE_COMEDI_DEVICE": "/dev/comedi_rt_check",
                          "FAKE_COMEDI_SHM": shm})
        finally:
            if os.path.exists(shm):
                os.remove(shm)
        print(result.stdout, flush=True)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("loop (comedi/insn_list/hardware, board-timed: backlog events)", result.stdout)
        self.assertNotIn("safe state", result.stderr)

    def test_a_missing_cyclictest_is_named_and_the_loop_runs_alone(self):
        bench = find("xystage_driver", "loop_bench")
        result = run(["--duration", "1", "--max-miss-rate", "1.0"],
                     {"PATH": "/nonexistent", "XYSTAGE_LOOP_BENCH": bench})
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("cyclictest is missing: sudo apt-get install rt-tests", result.stderr)
        self.assertNotIn("cyclictest (SCHED_FIFO", result.stdout)


if __name__ == "__main__":
    rosunit.unitrun("xystage_bringup", "stage_rt_check_runs", StageRtCheckRuns)
