#!/usr/bin/python3
"""rostest: every node started with a malformed parameter file -- a missing key, a wrong type, an
out-of-range value, a cross-constraint -- REFUSES TO START: the process exits by itself with a non-zero
status (driver_node, model_node, `nodelet load`), the nodelet is not in its manager's list, nothing
crashes, and the one message it prints names the full key and the file it came from.

Each case loads the real config/*.yaml into a fresh namespace as the launch files do (each file's content
plus a config_file parameter naming it), breaks one key, starts the node there and waits for it to exit."""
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


# Eq. (37)'s denominator with its constant term negated: one real pole at about +12.7 rad/s.
UNSTABLE_DENOMINATOR = [1.0, 3.206e4, 4.279e9, 2.773e13, -3.518e14]

# (file, key path, bad value, what is wrong): the driver's own file, the simulator's (under ~simulator) and
# plant.yaml.
DRIVER_CASES = [
    ("driver.yaml", "backend", MISSING, "missing"),
    ("driver.yaml", "backend", "banana", "unknown backend"),
    ("driver.yaml", "pacing", "warp", "unknown pacing"),
    ("driver.yaml", "sample_period", MISSING, "missing"),
    ("driver.yaml", "sample_period", "fast", "wrong type"),
    ("driver.yaml", "sample_period", -5e-5, "negative"),
    ("driver.yaml", "sample_period", 0.0, "zero"),
    ("driver.yaml", "sample_period", 1.0e-6, "below realtime/spin_margin (the changed key is named)"),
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
    # The plant the simulator is built on: unstable (a negative constant term: one pole in the right
    # half-plane, the simulator would diverge to NaN) or improper (numerator degree 5 > 4).
    ("plant.yaml", "nominal_plant/x/denominator", UNSTABLE_DENOMINATOR, "unstable (a pole with Re > 0)"),
    ("plant.yaml", "nominal_plant/y/numerator", [1.0e-6] * 6, "improper"),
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
    ("stage_geometry.yaml", "stage_geometry/hinges/2/root", [0.0, float("nan"), 0.0], "NaN in a list element"),
    ("model.yaml", "optimization/start_points/3/hinge_thickness", 0.0, "zero in a list element"),
]

# The controller nodelet (config/controller.yaml in its private namespace; plant.yaml and stage.yaml in the
# parent), run standalone: it reads and checks its configuration before it looks for the driver's loop.
CONTROLLER_CASES = [
    ("controller.yaml", "x/kp", "fast", "wrong type"),
    ("controller.yaml", "x/kp", -1.0, "negative"),
    ("controller.yaml", "y/ki", -3.0e8, "negative"),
    ("controller.yaml", "x/kd", float("nan"), "NaN"),
    ("controller.yaml", "x/anti_windup", "sometimes", "unknown strategy"),
    ("controller.yaml", "y/notch1/depth", 1.5, "depth outside 0..1 (notch at 340 Hz)", None,
     {"y/notch1": {"frequency": 340.0, "width": 50.0, "depth": 1.5}}),
    ("controller.yaml", "gain_design/crossover_frequency", 20000.0, "above Nyquist"),
    ("controller.yaml", "gain_design/phase_margin", 120.0, "unreachable"),
    ("controller.yaml", "trajectory/max_frequency", -1.0, "negative"),
    ("controller.yaml", "trajectory/max_harmonic_frequency", 15000.0, "above Nyquist"),
    ("controller.yaml", "trajectory/default_cycles", "five", "wrong type"),  # (5.5: roscpp rounds it to 6)
    ("controller.yaml", "trajectory/max_following_error", -1e-6, "negative"),
    ("controller.yaml", "feedback_period", 0.0, "zero"),
    ("controller.yaml", "loop_timeout", -1.0, "negative"),
    ("controller.yaml", "trajectory/voltage_headroom", 6.0, "wider than half the 0..10 V range"),
    ("controller.yaml", "learning/learning_gain", 1.5, "above 1 (iterative learning)"),
    ("plant.yaml", "nominal_plant/x/denominator", UNSTABLE_DENOMINATOR, "unstable (a pole with Re > 0)"),
    ("plant.yaml", "nominal_plant/y/numerator", [1.0e-6] * 6, "improper"),
    ("plant.yaml", "nominal_plant/x/numerator", MISSING, "missing"),
    ("plant.yaml", "nominal_plant/sample_period", -5e-5, "negative"),
    ("stage.yaml", "stage/travel_max", [41e-6], "one element"),
]


# Start-up gains short of the margins dynamic_reconfigure enforces (30 deg / 6 dB on the nominal plant, issue 11
# item 2a): (changes to controller.yaml, what they are, refused). Refused naming every changed gain key, the margins
# and ~allow_unstable_gains; with that parameter true the controller starts (and warns).
MARGIN_CASES = [
    ({"x/kp": 1.0e9, "x/ki": 1.0e12}, "X kp 1e9 V/m, ki 1e12 V/(m s): unstable on the nominal plant", True),
    ({"y/kp": 1.2e7}, "Y kp 13 x the derived one: about 5 dB of gain margin", True),
    ({"x/kp": 1.0e9, "x/ki": 1.0e12, "allow_unstable_gains": True}, "the unstable X gains with allow_unstable_gains",
     False),
]

REFUSAL = ("refusing to start", "Failed to initialize", "FATAL")


class Process:
    """A child process whose output a thread collects."""

    def __init__(self, command):
        env = dict(os.environ, ROSCONSOLE_STDOUT_LINE_BUFFERED="1")  # output survives terminate()
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        self.lines = []
        self.reader = threading.Thread(target=lambda: self.lines.extend(iter(self.process.stdout.readline, "")),
                                       daemon=True)
        self.reader.start()

    def said(self, words):
        return any(word in line for line in list(self.lines) for word in words)

    def message(self):
        """The line that gives the reason of a refusal, or ''."""
        return next((line for line in list(self.lines) if any(word in line for word in REFUSAL)), "")

    def code(self):
        return self.process.poll()

    def stop(self):
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
        self.reader.join(timeout=2.0)


class Outcome:
    """How a start attempt ended: exit code (None = still running at the end of the wait), message, and for
    nodelets whether the manager lists the nodelet and is still alive."""

    def __init__(self, code, message, listed=None, manager_alive=True):
        self.code, self.message, self.listed, self.manager_alive = code, message.strip(), listed, manager_alive

    @property
    def crashed(self):
        return self.code is not None and self.code < 0  # killed by a signal

    @property
    def refused(self):
        """Exited by itself with a non-zero status, its nodelet (if any) unloaded, its manager alive."""
        return self.code is not None and self.code > 0 and not self.listed and self.manager_alive

    @property
    def running(self):
        return self.code is None and self.listed is not False


def wait(condition, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not condition():
        time.sleep(0.05)


def run_exiting(command, ns, timeout, healthy=None):
    """Start a node in `ns`; wait until it exits (or says `healthy`, or `timeout` passes)."""
    node = Process(command + [f"__ns:={ns}"])
    wait(lambda: node.code() is not None or (healthy is not None and node.said([healthy])), timeout)
    code = node.code()
    node.stop()
    rospy.delete_param(ns)
    return Outcome(code, node.message())


def with_sources(ns, files):
    """rospy.set_param of each (namespace, file name, content) plus its config_file, as the launch files do."""
    for where, name, content in files:
        content = dict(content)
        content["config_file"] = f"config/{name}"
        rospy.set_param(ns + where, content)


def run_driver_case(index, file, path, value):
    """driver_node in /param_case_<index> with one key broken."""
    ns = f"/param_case_{index}"
    driver, simulator = load("driver.yaml"), load("simulator.yaml")
    if file == "driver.yaml":
        driver = mutate(driver, path, value)
    elif file == "simulator.yaml":
        simulator = mutate(simulator, path, value)
    plant, stage = load("plant.yaml"), load("stage.yaml")
    if file == "plant.yaml":
        plant = mutate(plant, path, value)
    with_sources(ns, [("/nominal_plant", "plant.yaml", plant["nominal_plant"]),
                      ("/stage", "stage.yaml", stage["stage"]), ("/driver", "driver.yaml", driver),
                      ("/driver/simulator", "simulator.yaml", simulator)])
    return run_exiting(["rosrun", "xystage_driver", "driver_node"], ns, timeout=30.0)


def run_model_case(index, file, path, value):
    """model_node in /param_case_m<index> with one key broken (or none when file is None)."""
    ns = f"/param_case_m{index}"
    files = {name: load(name) for name in ("model.yaml", "stage_geometry.yaml")}
    if file is not None:
        files[file] = mutate(files[file], path, value)
    with_sources(ns, [("/model", "model.yaml", files["model.yaml"])])  # first: setting a dict replaces the namespace
    if "stage_geometry" in files["stage_geometry.yaml"]:
        with_sources(ns, [("/model/stage_geometry", "stage_geometry.yaml", files["stage_geometry.yaml"]["stage_geometry"])])
    return run_exiting(["rosrun", "xystage_model", "model_node", "__name:=model"], ns, timeout=10.0,
                       healthy="serving in")


def nodelets(manager):
    """The manager's loaded nodelets (its list service), or None when it does not answer."""
    from nodelet.srv import NodeletList
    try:
        rospy.wait_for_service(manager + "/list", timeout=5.0)
        return rospy.ServiceProxy(manager + "/list", NodeletList)().nodelets
    except (rospy.ROSException, rospy.ServiceException):
        return None


def run_controller_case(index, file, path, value, changes=None):
    """The controller nodelet loaded with `nodelet load` into a manager of its own in /param_case_c<index>,
    as launch/controller.launch does, with one key broken (or none), or with `changes` ({path: value}) made to
    controller.yaml."""
    ns = f"/param_case_c{index}"
    files = {name: load(name) for name in ("controller.yaml", "plant.yaml", "stage.yaml")}
    if file is not None:
        files[file] = mutate(files[file], path, value)
    for change_path, change_value in (changes or {}).items():
        files["controller.yaml"] = mutate(files["controller.yaml"], change_path, change_value)
    with_sources(ns, [("/nominal_plant", "plant.yaml", files["plant.yaml"]["nominal_plant"]),
                      ("/stage", "stage.yaml", files["stage.yaml"]["stage"]),
                      ("/controller", "controller.yaml", files["controller.yaml"])])
    manager = Process(["rosrun", "nodelet", "nodelet", "manager", "__name:=manager", f"__ns:={ns}"])
    try:
        if nodelets(ns + "/manager") is None:
            return Outcome(None, "the nodelet manager did not start", listed=None, manager_alive=False)
        loader = Process(["rosrun", "nodelet", "nodelet", "load", "xystage_control/ControllerNodelet", ns + "/manager",
                          "--no-bond", "__name:=controller", f"__ns:={ns}"])
        wait(lambda: loader.code() is not None or manager.said(["looking for the sample loop"]), 30.0)
        code = loader.code()
        listed = ns + "/controller" in (nodelets(ns + "/manager") or [])
        alive = manager.code() is None
        loader.stop()
        return Outcome(code, manager.message() or loader.message(), listed=listed, manager_alive=alive)
    finally:
        manager.stop()
        rospy.delete_param(ns)


def key_of(name, file, path, ns_index):
    """The text the refusal must contain: the full key for the driver and the model, the last part otherwise."""
    if file in ("plant.yaml", "stage.yaml"):  # in the stage's namespace, shared by the driver and the controller
        return f"/param_case_{'c' if name == 'controller' else ''}{ns_index}/{path}"
    if name == "driver":
        where = "/driver/simulator/" if file == "simulator.yaml" else "/driver/"
        return f"/param_case_{ns_index}{where}{path}"
    if name == "controller":
        return f"/param_case_c{ns_index}/controller/{path}"
    if name == "model":  # the full key, list positions written as [i] ("bodies/0/boxes" -> "bodies[0]/boxes")
        key = ""
        for part in path.split("/"):
            key += f"[{part}]" if part.isdigit() else "/" + part
        return f"/param_case_m{ns_index}/model{key}"
    return path.split("/")[-1]


class Params(unittest.TestCase):
    def test_malformed_parameter_files_are_refused_naming_the_key(self):
        tally = st.Tally("parameter files")
        crashed = 0
        for name, runner, cases in (("driver", run_driver_case, DRIVER_CASES), ("model", run_model_case, MODEL_CASES),
                                    ("controller", run_controller_case, CONTROLLER_CASES)):
            # Given the repository's files, the node starts (so a refusal below is caused by the broken key)
            if name != "driver":  # driver_node with good files runs the loop: covered by the stack's tests
                outcome = runner(99, None, None, None)
                crashed += outcome.crashed
                tally.case(f"{name} starts with the repository's files", outcome.running and not outcome.message,
                           f"-> exit {outcome.code}, listed {outcome.listed}: {outcome.message[-160:]!r}")
            for index, (file, path, value, what, *extra) in enumerate(cases):
                word, setting = (extra + [None, None])[:2]  # the text to find (default: the key); what to set
                if setting:  # a whole sub-tree set at once (a notch's three keys), `path` the one that is wrong
                    (set_path, set_value), = setting.items()
                    outcome = runner(index, file, set_path, set_value)
                else:
                    outcome = runner(index, file, path, value)
                crashed += outcome.crashed
                key = word or key_of(name, file, path, index)  # the message must name it ...
                source = file                                  # ... and the file it came from
                tally.case(f"{name} {file}:{path} {what}",
                           outcome.refused and key in outcome.message and source in outcome.message,
                           f"-> exit {outcome.code}, listed {outcome.listed}, manager alive {outcome.manager_alive}: "
                           f"{outcome.message[-220:]!r}")
        for index, (changes, what, refused) in enumerate(MARGIN_CASES, start=len(CONTROLLER_CASES)):
            outcome = run_controller_case(index, None, None, None, changes)
            crashed += outcome.crashed
            keys = [f"/param_case_c{index}/controller/{path}" for path in changes if path != "allow_unstable_gains"]
            if refused:
                ok = outcome.refused and all(key in outcome.message for key in keys) and \
                    "controller.yaml" in outcome.message and "margin" in outcome.message and \
                    f"/param_case_c{index}/controller/allow_unstable_gains" in outcome.message
                label = f"controller start-up gains refused: {what}"
            else:
                ok = outcome.running and outcome.listed is True and not outcome.message
                label = f"controller starts: {what}"
            tally.case(label, ok, f"-> exit {outcome.code}, listed {outcome.listed}, manager alive "
                                  f"{outcome.manager_alive}: {outcome.message[-400:]!r}")
        tally.summary(crashed)
        self.assertEqual(crashed, 0)
        self.assertEqual(tally.failures, [], "\n".join(tally.failures))


if __name__ == "__main__":
    rospy.init_node("reliability_params", anonymous=True)
    rostest.rosrun("xystage_bringup", "reliability_params", Params, sys.argv)
