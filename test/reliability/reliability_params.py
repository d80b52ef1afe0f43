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
    index = lambda key: int(key) if key.isdigit() else key  # noqa: E731 -- list positions in the path
    for key in keys[:-1]:
        node = node[index(key)]
    if value is MISSING:
        del node[index(keys[-1])]
    else:
        node[index(keys[-1])] = value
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
    ("driver.yaml", "stop/ramp_time", -0.5, "negative"),
    ("driver.yaml", "stop/ramp_time", 1e-5, "steeper than the slew limit"),
    ("driver.yaml", "stop/rest_voltage", [0.0, 20.0], "outside 0..10 V"),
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


# The model node (config/model.yaml and config/stage_geometry.yaml in its private namespace). The cases of
# xystage_model's own model_bad_params.test (missing youngs_modulus, string hinge_thickness, missing
# stage_geometry, a hinge to an unknown body) are not repeated here.
MODEL_CASES = [
    ("model.yaml", "material/youngs_modulus", -7.17e10, "negative"),
    ("model.yaml", "material/poisson_ratio", 0.7, "above 0.5"),
    ("model.yaml", "material/density", "heavy", "wrong type"),
    ("model.yaml", "material/yield_strength", MISSING, "missing"),
    ("model.yaml", "design/hinge_thickness", -8e-4, "negative"),
    ("model.yaml", "design/hinge_length", MISSING, "missing"),
    ("model.yaml", "shear_terms", "maybe", "wrong type"),
    ("model.yaml", "design_checks/safety_factor", 0.0, "zero"),
    ("model.yaml", "design_checks/min_end_effector_energy_fraction", 1.5, "outside 0..1"),
    ("model.yaml", "design_checks/actuator/stiffness", MISSING, "missing"),
    ("model.yaml", "optimization/start_points", [], "empty list"),
    ("model.yaml", "optimization/max_evaluations", -10.0, "negative"),
    ("stage_geometry.yaml", "stage_geometry/end_effector", MISSING, "missing"),
    ("stage_geometry.yaml", "stage_geometry/bodies/0/boxes", "big", "wrong type"),
]

# The controller nodelet (config/controller.yaml in its private namespace; plant.yaml and stage.yaml in the
# parent), run standalone: it reads and checks its configuration before it looks for the driver's loop.
CONTROLLER_CASES = [
    ("controller.yaml", "x/kp", "fast", "wrong type"),
    ("controller.yaml", "x/kp", -1.0, "negative"),
    ("controller.yaml", "y/ki", -3.0e8, "negative"),
    ("controller.yaml", "x/kd", float("nan"), "NaN"),
    ("controller.yaml", "x/anti_windup", "sometimes", "unknown strategy"),
    ("controller.yaml", "y/notch1", {"frequency": 340.0, "width": 50.0, "depth": 1.5}, "depth outside 0..1", "depth"),
    ("controller.yaml", "gain_design/crossover_frequency", 20000.0, "above Nyquist"),
    ("controller.yaml", "gain_design/phase_margin", 120.0, "unreachable"),
    ("controller.yaml", "trajectory/max_frequency", -1.0, "negative"),
    ("controller.yaml", "trajectory/max_harmonic_frequency", 15000.0, "above Nyquist"),
    ("controller.yaml", "trajectory/default_cycles", "five", "wrong type"),  # (5.5: roscpp rounds it to 6)
    ("controller.yaml", "trajectory/max_following_error", -1e-6, "negative"),
    ("controller.yaml", "feedback_period", 0.0, "zero"),
    ("plant.yaml", "nominal_plant/x/numerator", MISSING, "missing"),
    ("plant.yaml", "nominal_plant/sample_period", -5e-5, "negative"),
    ("stage.yaml", "stage/travel_max", [41e-6], "one element"),
]


def run_node(command, ns, timeout=30.0, refuse=("refusing to start", "FATAL"), healthy=None):
    """Start `command` in namespace `ns`; return (refused, message, crashed, alive).

    Waits until a line containing one of `refuse` appears, the process exits, or `timeout` passes (a line
    containing `healthy` ends the wait early: the node started). crashed: killed by a signal."""
    process = subprocess.Popen(command + [f"__ns:={ns}"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(iter(process.stdout.readline, "")), daemon=True)
    reader.start()
    message, started = "", False
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and process.poll() is None and not message and not started:
        message = next((line for line in list(lines) if any(word in line for word in refuse)), "")
        started = healthy is not None and any(healthy in line for line in list(lines))
        time.sleep(0.05)
    reader.join(timeout=1.0) if process.poll() is not None else None
    if not message:  # the process may have printed its reason just before exiting
        message = next((line for line in list(lines) if any(word in line for word in refuse)), "")
    crashed = process.poll() is not None and process.returncode < 0  # killed by a signal = crash
    alive = process.poll() is None
    if alive:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
    rospy.delete_param(ns)
    return bool(message), message, crashed, alive


def run_driver_case(index, file, path, value):
    """driver_node in /param_case_<index> with one key broken."""
    ns = f"/param_case_{index}"
    driver, simulator = load("driver.yaml"), load("simulator.yaml")
    if file == "driver.yaml":
        driver = mutate(driver, path, value)
    elif file == "simulator.yaml":
        simulator = mutate(simulator, path, value)
    driver["simulator"] = simulator
    rospy.set_param(ns, dict(load("plant.yaml"), **load("stage.yaml")))
    rospy.set_param(ns + "/driver", driver)
    return run_node(["rosrun", "xystage_driver", "driver_node"], ns)


def run_model_case(index, file, path, value):
    """model_node in /param_case_m<index> with one key broken (or none when file is None)."""
    ns = f"/param_case_m{index}"
    files = {name: load(name) for name in ("model.yaml", "stage_geometry.yaml")}
    if file is not None:
        files[file] = mutate(files[file], path, value)
    rospy.set_param(ns + "/model", dict(files["model.yaml"], **files["stage_geometry.yaml"]))
    return run_node(["rosrun", "xystage_model", "model_node", "__name:=model"], ns, timeout=10.0)


def run_controller_case(index, file, path, value):
    """The controller nodelet standalone in /param_case_c<index> with one key broken (or none)."""
    ns = f"/param_case_c{index}"
    files = {name: load(name) for name in ("controller.yaml", "plant.yaml", "stage.yaml")}
    if file is not None:
        files[file] = mutate(files[file], path, value)
    rospy.set_param(ns, dict(files["plant.yaml"], **files["stage.yaml"]))
    rospy.set_param(ns + "/controller", files["controller.yaml"])
    return run_node(["rosrun", "nodelet", "nodelet", "standalone", "xystage_control/ControllerNodelet",
                     "__name:=controller"], ns, refuse=("FATAL", "stays inactive"), healthy="looking for the sample loop")


class Params(unittest.TestCase):
    def test_malformed_parameter_files_are_refused_naming_the_key(self):
        tally = st.Tally("parameter files")
        crashed = 0
        for name, runner, cases in (("driver", run_driver_case, DRIVER_CASES), ("model", run_model_case, MODEL_CASES),
                                    ("controller", run_controller_case, CONTROLLER_CASES)):
            # Given the repository's files, the node starts (so a refusal below is caused by the broken key)
            if name != "driver":  # driver_node with good files runs the loop: covered by the stack's tests
                refused, message, crash, alive = runner(99, None, None, None)
                crashed += crash
                tally.case(f"{name} starts with the repository's files", not refused and alive and not crash,
                           f"-> {message.strip()[-160:]!r}")
            for index, (file, path, value, what, *word) in enumerate(cases):
                refused, message, crash, _ = runner(index, file, path, value)
                crashed += crash
                key = word[0] if word else path.split("/")[-1]  # the key the message must name
                tally.case(f"{name} {file}:{path} {what}", refused and key in message and not crash,
                           f"-> {message.strip()[-200:]!r}")
        tally.summary(crashed)
        self.assertEqual(crashed, 0)
        self.assertEqual(tally.failures, [], "\n".join(tally.failures))


if __name__ == "__main__":
    rospy.init_node("reliability_params", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_params", Params, sys.argv)
