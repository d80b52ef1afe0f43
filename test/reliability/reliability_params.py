#!/usr/bin/python3
"""rostest: every node started with a malformed parameter file -- a missing key, a wrong type, an
out-of-range value -- refuses to start with one clear message that names the key, and does not crash.

Each case loads the real config/*.yaml into a fresh namespace, breaks one key, starts the node there and
reads what it prints."""
import copy
import os
import subprocess
import sys
import threading
import time
import unittest

import rospkg
import rospy
import rostest
import yaml

import stage_testing as st

CONFIG = os.path.join(rospkg.RosPack().get_path("xystage_bringup"), "config")
MISSING = object()


def load(name):
    with open(os.path.join(CONFIG, name)) as stream:
        return yaml.safe_load(stream)


def mutate(tree, path, value):
    tree = copy.deepcopy(tree)
    node = tree
    keys = path.split("/")
    for key in keys[:-1]:
        node = node[key]
    if value is MISSING:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return tree


# (file, key path, bad value, what is wrong): the driver's own file and the simulator's (under ~simulator).
DRIVER_CASES = [
    ("driver.yaml", "backend", MISSING, "missing"),
    ("driver.yaml", "backend", "banana", "unknown backend"),
    ("driver.yaml", "pacing", "warp", "unknown pacing"),
    ("driver.yaml", "sample_period", MISSING, "missing"),
    ("driver.yaml", "sample_period", "fast", "wrong type"),
    ("driver.yaml", "sample_period", -5e-5, "negative"),
    ("driver.yaml", "sample_period", 0.0, "zero"),
    ("driver.yaml", "lockstep_max_speed", -1.0, "negative"),
    ("driver.yaml", "ring_capacity", 0, "zero"),
    ("driver.yaml", "initial_voltage", [20.0, 0.0], "outside 0..10 V"),
    ("driver.yaml", "initial_voltage", [1.0], "one element"),
    ("driver.yaml", "realtime/priority", 500, "out of 1..99"),
    ("driver.yaml", "safety/slew_rate", -1.0, "negative"),
    ("driver.yaml", "safety/stuck_samples", "many", "wrong type"),
    ("driver.yaml", "calibration/x/sensor_gain", MISSING, "missing"),
    ("driver.yaml", "calibration/y/sensor_gain", 0.0, "zero gain"),
    ("driver.yaml", "publish/state_rate", -200.0, "negative"),
    ("driver.yaml", "publish/samples_per_block", 0, "zero"),
    ("simulator.yaml", "seed", "one", "wrong type"),
    ("simulator.yaml", "hysteresis/loop_width", -0.1, "negative"),
    ("simulator.yaml", "hysteresis/operators", 0, "zero"),
    ("simulator.yaml", "noise/position_rms", MISSING, "missing"),
    ("simulator.yaml", "quantisation/dac_bits", 64, "too many bits"),
    ("simulator.yaml", "creep/tau_min", 0.0, "zero"),
    ("simulator.yaml", "mismatch/enabled", "yes please", "wrong type"),
]


def run_driver_case(index, file, path, value, timeout=30.0):
    """Start driver_node in /param_case_<index> with one key broken; return (refused, message, crashed)."""
    ns = f"/param_case_{index}"
    driver, simulator = load("driver.yaml"), load("simulator.yaml")
    if file == "driver.yaml":
        driver = mutate(driver, path, value)
    else:
        simulator = mutate(simulator, path, value)
    driver["simulator"] = simulator
    rospy.set_param(ns, dict(load("plant.yaml"), **load("stage.yaml")))
    rospy.set_param(ns + "/driver", driver)
    process = subprocess.Popen(["rosrun", "xystage_driver", "driver_node", f"__ns:={ns}"],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(iter(process.stdout.readline, "")), daemon=True)
    reader.start()
    message = ""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and process.poll() is None and not message:
        message = next((line for line in list(lines) if "refusing to start" in line or "FATAL" in line), "")
        time.sleep(0.05)
    crashed = process.poll() is not None and process.returncode < 0  # killed by a signal = crash
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
    rospy.delete_param(ns)
    return bool(message), message, crashed


class Params(unittest.TestCase):
    def test_malformed_parameter_files_are_refused_naming_the_key(self):
        tally = st.Tally("parameter files")
        crashed = 0
        for index, (file, path, value, what) in enumerate(DRIVER_CASES):
            refused, message, crash = run_driver_case(index, file, path, value)
            crashed += crash
            key = path.split("/")[-1]
            tally.case(f"driver {file}:{path} {what}", refused and key in message and not crash,
                       f"-> {message.strip()[-160:]!r}")
        tally.summary(crashed)
        self.assertEqual(crashed, 0)
        self.assertEqual(tally.failures, [], "\n".join(tally.failures))


if __name__ == "__main__":
    rospy.init_node("reliability_params", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_params", Params, sys.argv)
