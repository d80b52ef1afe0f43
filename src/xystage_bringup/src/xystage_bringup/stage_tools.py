"""What stage_client does besides sending goals: the stage's status (state, faults, active goal, reachable
range), cancelling the active goal, resetting a fault, and the controller's gains (get / set / save) through
dynamic_reconfigure's client API. Every wait is bounded in wall-clock s (lockstep ROS time may stall).
Each function prints its result and returns an exit code of action_client (EXIT_*)."""
import math
import threading
import time

import rospy
import yaml
from actionlib_msgs.msg import GoalID, GoalStatus, GoalStatusArray
from xystage_msgs.msg import ControllerMode, FaultFlags, StageState

from xystage_bringup import exposure
from xystage_bringup.action_client import (EXIT_OK, EXIT_REFUSED, EXIT_UNREACHABLE, STATE_NAMES, TERMINAL,
                                           wait_wall)

MODE_NAMES = {ControllerMode.FEEDBACK: "FEEDBACK", ControllerMode.FEEDFORWARD_FEEDBACK: "FEEDFORWARD_FEEDBACK",
              ControllerMode.FEEDFORWARD: "FEEDFORWARD"}
FAULT_NAMES = [(getattr(FaultFlags, n), n) for n in ("SAFE_STATE", "SENSOR_NAN", "SENSOR_RANGE", "SENSOR_STUCK",
                                                    "CONTROLLER_STALLED", "COMMAND_NAN", "DEVICE_ERROR",
                                                    "ESTOP")]


# s: once the stack answered (the --timeout budget is for that), later waits on it get at least this long
AFTER_CONTACT = 10.0
# s: the driver's network_exposure topic is latched, so it arrives at once or not at all (a driver without it)
EXPOSURE_WAIT = 2.0


class Unreachable(RuntimeError):
    """A topic, service or parameter of the stack was not there within the timeout; says which."""


def fault_names(flags: int):
    return [name for bit, name in FAULT_NAMES if flags & bit]


def _param(name: str):
    if not rospy.has_param(name):
        raise Unreachable(f"parameter {name} is not on the parameter server (is the stack up? --ns?)")
    return rospy.get_param(name)


def reachable_range(ns: str):
    """Per axis (lo, hi, dc_gain) in m, m, m/V: the positions the amplifier's voltage range can hold in steady
    state, DC gain of <ns>/nominal_plant/<axis> x <ns>/stage/voltage_min..max, within the travel."""
    vmin, vmax = _param(ns + "/stage/voltage_min"), _param(ns + "/stage/voltage_max")
    tmin, tmax = _param(ns + "/stage/travel_min"), _param(ns + "/stage/travel_max")
    ranges = []
    for axis, name in enumerate("xy"):
        num = _param(f"{ns}/nominal_plant/{name}/numerator")
        den = _param(f"{ns}/nominal_plant/{name}/denominator")
        gain = num[-1] / den[-1]
        ends = sorted((gain * vmin[axis], gain * vmax[axis]))
        ranges.append((max(ends[0], tmin[axis]), min(ends[1], tmax[axis]), gain))
    return ranges


def wait_for_state(ns: str, timeout: float) -> StageState:
    """The next <ns>/state message, within `timeout` wall s."""
    got, event = [], threading.Event()

    def keep(msg):
        got.append(msg)
        event.set()
    sub = rospy.Subscriber(ns + "/state", StageState, keep, queue_size=1)
    try:
        if not event.wait(timeout):
            raise Unreachable(f"no {ns}/state message in time (is the stack up? --ns?)")
    finally:
        sub.unregister()
    return got[0]


def status(ns: str, timeout: float) -> int:
    state = wait_for_state(ns, timeout)
    ranges = reachable_range(ns)
    travel = _param(ns + "/stage/travel_max")
    vmin, vmax = _param(ns + "/stage/voltage_min"), _param(ns + "/stage/voltage_max")
    print(f"stage {ns}: sample {state.sample_index} (t {state.header.stamp.to_sec():.3f} s)")
    for axis, name in enumerate("XY"):
        lo, hi, gain = ranges[axis]
        print(f"{name}: position {state.position[axis]*1e6:8.4f} um  reference {state.reference[axis]*1e6:8.4f} um  "
              f"error {state.error[axis]*1e9:8.2f} nm  command {state.command[axis]:6.3f} V"
              f"{' SATURATED' if state.saturated[axis] else ''}  mode {MODE_NAMES.get(state.mode[axis], state.mode[axis])}")
        print(f"   reachable {lo*1e6:.2f} .. {hi*1e6:.2f} um (DC gain {gain*1e6:.3f} um/V x {vmin[axis]:g}..{vmax[axis]:g} V; "
              f"travel 0 .. {travel[axis]*1e6:g} um)")
    faults = fault_names(state.fault_flags)
    print("faults: " + (", ".join(faults) + "  (clear the cause, then: stage_client reset-fault)" if faults else "none"))
    print(f"active goal: {state.active_goal or 'none'}")
    print(f"missed deadlines {state.missed_deadlines}, lost samples {state.lost_samples}")
    print(exposure.driver_line(ns, min(timeout, EXPOSURE_WAIT)))  # the driver: who can reach the stack
    return EXIT_OK


def _active_goals(ns: str, timeout: float):
    """Goal ids the trajectory server lists as PENDING or ACTIVE (from its next status message)."""
    got, event = [], threading.Event()

    def keep(msg):
        got.append(msg)
        event.set()
    sub = rospy.Subscriber(ns + "/trajectory/status", GoalStatusArray, keep, queue_size=1)
    try:
        if not event.wait(timeout):
            raise Unreachable(f"no {ns}/trajectory/status in time (is the action server up? --ns?)")
    finally:
        sub.unregister()
    return [s.goal_id.id for s in got[0].status_list if s.status in (GoalStatus.PENDING, GoalStatus.ACTIVE)]


def _goal_status(ns: str, goal_id: str, timeout: float):
    """Status of `goal_id` once it is terminal (within `timeout` wall s), else None."""
    latest = {}
    sub = rospy.Subscriber(ns + "/trajectory/status", GoalStatusArray,
                           lambda m: latest.update({s.goal_id.id: s.status for s in m.status_list}), queue_size=5)
    try:
        if wait_wall(lambda: latest.get(goal_id) in TERMINAL, timeout):
            return latest[goal_id]
        return None
    finally:
        sub.unregister()


def cancel(ns: str, timeout: float) -> int:
    active = _active_goals(ns, timeout)
    if not active:
        print("no active goal; nothing cancelled")
        return EXIT_OK
    pub = rospy.Publisher(ns + "/trajectory/cancel", GoalID, queue_size=len(active))
    if not wait_wall(lambda: pub.get_num_connections() > 0, max(timeout, AFTER_CONTACT)):
        raise Unreachable(f"the action server did not subscribe to {ns}/trajectory/cancel in time")
    for goal_id in active:
        pub.publish(GoalID(id=goal_id))
    code = EXIT_OK
    for goal_id in active:
        final = _goal_status(ns, goal_id, max(timeout, AFTER_CONTACT))
        if final is None:
            print(f"goal {goal_id}: cancel sent, still not finished after {max(timeout, AFTER_CONTACT):g} s")
            code = EXIT_UNREACHABLE
        else:
            print(f"cancelled goal {goal_id}: {STATE_NAMES.get(final, final)}")
    return code


def reset_fault(ns: str, timeout: float) -> int:
    from xystage_msgs.srv import ResetFault
    name = ns + "/driver/reset_fault"
    try:
        rospy.wait_for_service(name, timeout)
    except rospy.ROSException:
        raise Unreachable(f"service {name} did not appear in time (is the driver up? --ns?)")
    response = rospy.ServiceProxy(name, ResetFault)()
    if not response.success:
        print(f"REFUSED: {response.message}")
        return EXIT_REFUSED
    print(f"reset: {response.message}")
    return EXIT_OK


# ---- gains through dynamic_reconfigure ----

AXIS_KEYS = ["kp", "ki", "kd", "derivative_filter_time", "anti_windup", "tracking_time"]
NOTCH_KEYS = ["frequency", "width", "depth"]
ANTI_WINDUP = {0: "back_calculation", 1: "conditional_integration"}


def _gains_client(ns: str, timeout: float):
    name = ns + "/controller"
    try:   # before importing dynamic_reconfigure.client, which takes seconds on a loaded machine (rosdep2)
        rospy.wait_for_service(name + "/set_parameters", timeout)
    except rospy.ROSException:
        raise Unreachable(f"dynamic_reconfigure server {name} did not appear in time (--ns?)")
    import contextlib
    import io
    with contextlib.redirect_stderr(io.StringIO()):   # Debian's rospkg: "the rosdep view is empty", unrelated
        import dynamic_reconfigure.client
    return dynamic_reconfigure.client.Client(name, timeout=max(timeout, AFTER_CONTACT))


def _descriptions(client, timeout):
    descriptions = client.get_parameter_descriptions(max(timeout, AFTER_CONTACT))
    if descriptions is None:
        raise Unreachable(f"no parameter descriptions from {client.name} in time")
    return {d["name"]: d for d in descriptions}


def _configuration(client, timeout):
    config = client.get_configuration(max(timeout, AFTER_CONTACT))
    if config is None:
        raise Unreachable(f"no configuration from {client.name} in time")
    return config


def gains_get(ns: str, timeout: float) -> int:
    client = _gains_client(ns, timeout)
    descriptions, config = _descriptions(client, timeout), _configuration(client, timeout)
    # The ranges the controller enforces (its gain table, published as ~gain_ranges); the .cfg's own are +-1e300.
    ranges = rospy.get_param(client.name + "/gain_ranges", {})
    for name, d in descriptions.items():
        value = config[name]
        shown = f"{value} ({ANTI_WINDUP.get(value, '?')})" if name.endswith("anti_windup") else f"{value:.6g}"
        r = ranges.get(name)
        allowed = ""
        if r and "min" in r:
            unit = f" {r['unit']}" if r.get("unit") else ""
            allowed = f"  [{r['min']:g} .. {r['max']:g}{unit}]"
        if name.endswith("anti_windup"):
            allowed = "  [" + " | ".join(f"{k} {v}" for k, v in sorted(ANTI_WINDUP.items())) + "]"
        print(f"{name:28s} {shown:>26s}   {d['description']}{allowed}")
    return EXIT_OK


def parse_assignments(assignments):
    """['x_kp=1e7', 'y_ki=2e8'] -> {'x_kp': 1e7, ...}; ValueError naming the bad item."""
    changes = {}
    for item in assignments:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise ValueError(f"'{item}' is not NAME=VALUE (e.g. x_kp=1.2e7)")
        if name.endswith("anti_windup") and text in ANTI_WINDUP.values():
            text = str({v: k for k, v in ANTI_WINDUP.items()}[text])
        try:
            changes[name] = float(text)
        except ValueError:
            raise ValueError(f"{name}: '{text}' is not a number") from None
    return changes


def gains_set(ns: str, timeout: float, assignments) -> int:
    """Refuse (before sending) unknown names and non-finite values; report every value the controller did not take
    (the controller checks the ranges of its gain table and the loop margins, and keeps the gains in force when it
    refuses a set; Gains.cfg declares +-1e300 so that dynamic_reconfigure does not clamp silently)."""
    try:
        changes = parse_assignments(assignments)
    except ValueError as error:
        print(f"REFUSED: {error}")
        return EXIT_REFUSED
    client = _gains_client(ns, timeout)
    descriptions = _descriptions(client, timeout)
    problems = []
    for name, value in changes.items():
        d = descriptions.get(name)
        if d is None:
            problems.append(f"{name} is not a gain of {client.name} (stage_client gains get lists them)")
        elif not math.isfinite(value) or not d["min"] <= value <= d["max"]:
            problems.append(f"{name} {value:g} is not a finite value in [{d['min']:g}, {d['max']:g}]")
        elif d["type"] == "int":
            if value != int(value):
                problems.append(f"{name} must be an integer, got {value:g}")
            changes[name] = int(value)
    if problems:
        print("REFUSED: " + "; ".join(problems) + "; nothing was changed")
        return EXIT_REFUSED
    applied = client.update_configuration(changes)
    kept = [f"{n} is {applied[n]:g}, not {v:g}" for n, v in changes.items()
            if not math.isclose(applied[n], v, rel_tol=1e-12, abs_tol=0.0)]
    if kept:
        print("REFUSED: the controller kept its gains: " + "; ".join(kept))
        return EXIT_REFUSED
    for name in changes:
        print(f"{name} = {applied[name]:.6g}   {descriptions[name]['description']}")
    return EXIT_OK


def controller_yaml(ns: str, config) -> dict:
    """A controller YAML (schema of config/controller.yaml) with the gains of `config` (a dynamic_reconfigure
    configuration) and the controller's other settings as they are on the parameter server."""
    private = _param(ns + "/controller")
    doc = {}
    if "gain_design" in private:
        doc["gain_design"] = private["gain_design"]
    for axis in ("x", "y"):
        section = {key: config[f"{axis}_{key}"] for key in AXIS_KEYS}
        section["anti_windup"] = ANTI_WINDUP[int(section["anti_windup"])]
        for n in ("1", "2"):
            section["notch" + n] = {key: config[f"{axis}_notch{n}_{key}"] for key in NOTCH_KEYS}
        doc[axis] = section
    for key in ("trajectory", "home", "feedback_period", "loop_timeout", "learning"):
        if key in private:
            doc[key] = private[key]
    if "feedforward" in private:   # feedforward/hysteresis_file
        doc["feedforward"] = private["feedforward"]
    return doc


def gains_save(ns: str, timeout: float, path: str) -> int:
    client = _gains_client(ns, timeout)
    config = _configuration(client, timeout)
    doc = controller_yaml(ns, config)
    header = (f"# Controller configuration saved by stage_client gains save from {ns}/controller: the gains in\n"
              f"# force (kp, ki given explicitly: they replace the derived ones). Schema of config/controller.yaml.\n"
              f"# To start with these gains: put it as controller.yaml into a copy of config/ and pass that folder\n"
              f"# as stage.launch config_dir:=..., or replace config/controller.yaml with it.\n")
    with open(path, "w") as out:
        out.write(header)
        yaml.safe_dump(doc, out, default_flow_style=False, sort_keys=False)
    print(f"saved {ns}/controller gains to {path}: x kp {config['x_kp']:.6g} V/m ki {config['x_ki']:.6g} V/(m s), "
          f"y kp {config['y_kp']:.6g} V/m ki {config['y_ki']:.6g} V/(m s)")
    return EXIT_OK
