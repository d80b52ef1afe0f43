"""The live view's ROS side: what it watches of the stage (samples decimated, state, goal, result, /rosout refusals,
the scan images) and what the page's buttons do (gains, stop, reset_fault). The page server is live_view_server.py."""
import ast
import collections
import contextlib
import io
import threading
import time

import numpy as np
import rospy
from actionlib_msgs.msg import GoalID, GoalStatusArray
from rosgraph_msgs.msg import Log
from rospy.numpy_msg import numpy_msg
from xystage_msgs.msg import (SampleBlock, ScanImage, StageState, TrajectoryActionFeedback, TrajectoryActionGoal,
                              TrajectoryActionResult)

from xystage_bringup.action_client import RESULT_NAMES, STATE_NAMES
from xystage_bringup.goals import AXES, TYPES
from xystage_bringup.live_view import EnvelopeDecimator, check_gain_changes, finite_or_none, not_taken
from xystage_bringup.live_view_image import BINNINGS, PARTS, LatestEach, frame_payload, image_array
from xystage_bringup.stage_tools import MODE_NAMES, fault_names

TYPE_NAMES = {v: k.upper() for k, v in TYPES.items()}
AXES_NAMES = {v: k.upper() for k, v in AXES.items()}
REFUSAL_MARK = "gains refused, keeping the ones in force: "   # xystage_control's controller nodelet
REFUSAL_WAIT = 3.0   # wall s for the controller's log line to arrive on /rosout


def clean(value):
    """Messages' numbers as JSON allows them (NaN, inf -> null), tuples and numpy arrays as lists."""
    if isinstance(value, dict):
        return {k: clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        return [clean(v) for v in (value.tolist() if hasattr(value, "tolist") else value)]
    if isinstance(value, float):
        return finite_or_none(value)
    return value


class StageWatch:
    """Everything the page shows, gathered on rospy's threads; drain() hands it to the server's loop."""

    def __init__(self, bucket: float, history: float):
        self.bucket, self.history = bucket, history
        self.lock = threading.Lock()
        self.decimator = None
        self.rows = collections.deque()        # recent buckets (for a page that connects later)
        self.new_rows = []
        self.columns = None
        self.topics = {}                       # kind -> latest payload not yet pushed
        self.snapshot = {}                     # kind -> latest payload (for a page that connects later)
        self.refusals = []                     # controller refusal reasons, in arrival order
        rospy.Subscriber("samples", numpy_msg(SampleBlock), self.on_samples, queue_size=200)
        rospy.Subscriber("state", StageState, self.on_state, queue_size=5)
        rospy.Subscriber("trajectory/goal", TrajectoryActionGoal, self.on_goal, queue_size=10)
        rospy.Subscriber("trajectory/status", GoalStatusArray, self.on_status, queue_size=10)
        rospy.Subscriber("trajectory/feedback", TrajectoryActionFeedback, self.on_feedback, queue_size=10)
        rospy.Subscriber("trajectory/result", TrajectoryActionResult, self.on_result, queue_size=10)
        rospy.Subscriber("/rosout", Log, self.on_log, queue_size=50)   # from the nodes, not through rosout_agg
        self.manager = rospy.resolve_name("manager")

    def _put(self, kind, payload):
        payload = clean(payload)
        with self.lock:
            self.topics[kind] = payload
            self.snapshot[kind] = payload

    def on_samples(self, block):
        if block.count == 0:
            return
        if self.decimator is None:
            self.decimator = EnvelopeDecimator(max(1, round(self.bucket / block.sample_period)))
            self.keep = max(1, int(self.history / (self.decimator.bucket_samples * block.sample_period)))
        inputs = len(block.aux_names)
        aux = np.reshape(block.aux, (block.count, inputs)).T if len(block.aux) == block.count * inputs else None
        if aux is not None and self.snapshot.get("aux", {}).get("names") != list(block.aux_names):
            self._put("aux", {"names": list(block.aux_names), "units": list(block.aux_units)})
        out = self.decimator.add(block.first_index, block.sample_period, [block.reference_x, block.reference_y],
                                 [block.position_x, block.position_y], aux)
        columns = list(out)
        rows = list(zip(*(out[c] for c in columns)))
        with self.lock:
            self.columns = columns
            self.new_rows.extend(rows)
            self.rows.extend(rows)
            while len(self.rows) > self.keep:
                self.rows.popleft()

    def on_state(self, s):
        self._put("state", {
            "sample_index": s.sample_index, "t": s.header.stamp.to_sec(), "reference": s.reference,
            "position": s.position, "error": s.error, "command": s.command, "saturated": list(s.saturated),
            "mode": [MODE_NAMES.get(m, str(m)) for m in bytearray(s.mode)], "faults": fault_names(s.fault_flags),
            "fault_flags": s.fault_flags, "missed_deadlines": s.missed_deadlines, "lost_samples": s.lost_samples,
            "active_goal": s.active_goal, "aux_names": list(s.aux_names), "aux": list(s.aux),
            "triggers": s.triggers})

    def on_goal(self, m):
        g = m.goal
        self._put("goal", {
            "id": m.goal_id.id, "type": TYPE_NAMES.get(g.type, str(g.type)), "axes": AXES_NAMES.get(g.axes, g.axes),
            "mode": MODE_NAMES.get(g.mode, str(g.mode)), "target": g.target, "offset": g.offset,
            "amplitude": g.amplitude, "frequency": g.frequency, "speed": g.speed, "cycles": g.cycles,
            "step_height": g.step_height, "step_count": g.step_count, "label": g.label,
            "raster_fast_axis": "XY"[g.raster_fast_axis] if g.raster_fast_axis < 2 else str(g.raster_fast_axis),
            "raster_line_rate": g.raster_line_rate, "raster_lines": g.raster_lines, "raster_origin": g.raster_origin,
            "raster_size": g.raster_size, "path_samples": max(len(g.path_x), len(g.path_y),
                                                              len(g.joint_trajectory.points)),
            "image_input": g.image_input, "image_pixels": list(g.image_pixels)})

    def on_status(self, m):
        self._put("status", [{"id": s.goal_id.id, "state": STATE_NAMES.get(s.status, str(s.status))}
                             for s in m.status_list])

    def on_feedback(self, m):
        f = m.feedback
        self._put("feedback", {"id": m.status.goal_id.id, "progress": f.progress, "elapsed": f.elapsed,
                               "error": f.error, "mte": f.max_tracking_error, "rmste": f.rms_tracking_error})

    def on_result(self, m):
        r = m.result
        self._put("result", {
            "id": m.status.goal_id.id, "state": STATE_NAMES.get(m.status.status, str(m.status.status)),
            "code": RESULT_NAMES.get(r.error_code, str(r.error_code)), "reason": r.error_string,
            "mte": r.max_tracking_error, "rmste": r.rms_tracking_error, "max_contour": r.max_contour_error,
            "rms_contour": r.rms_contour_error, "rise_time": r.rise_time, "overshoot": r.overshoot,
            "settling_time": r.settling_time})

    def on_log(self, m):
        if m.name == self.manager and REFUSAL_MARK in m.msg:
            with self.lock:
                self.refusals.append(m.msg.split(REFUSAL_MARK, 1)[1])

    def drain(self):
        """(new bucket rows or None, {kind: payload} changed since the last drain)."""
        with self.lock:
            rows, self.new_rows = self.new_rows, []
            topics, self.topics = self.topics, {}
            samples = {"columns": self.columns, "rows": rows} if rows else None
        return samples, topics

    def hello(self):
        with self.lock:
            samples = {"columns": self.columns, "rows": list(self.rows)} if self.rows else None
            return samples, dict(self.snapshot)

    def refusal_count(self):
        with self.lock:
            return len(self.refusals)

    def refusal_after(self, count):
        with self.lock:
            return self.refusals[count] if len(self.refusals) > count else None


class ImageWatch:
    """The scan images a RASTER or PATH goal with an image request publishes while it builds (the controller's
    image/trace and image/retrace, xystage_msgs/ScanImage): the latest of each part, quantised and handed to the page
    at most `rate` times per wall second (the last frame of a scan always follows, at most 1 / rate late)."""

    def __init__(self, rate: float, max_side: int):
        self.lock = threading.Lock()
        self.latest = LatestEach(1.0 / rate)
        self.max_side = max_side
        self.snapshot = {}                     # 'image_<part>' -> latest payload (for a page that connects later)
        self.refused = 0                       # messages whose image could not be read
        for part in PARTS.values():
            rospy.Subscriber("controller/image/" + part, ScanImage, self.on_image, callback_args=part, queue_size=2)

    def on_image(self, m, part):
        with self.lock:
            self.latest.put(part, m)

    def drain(self, now: float) -> dict:
        """{'image_<part>': payload} of the frames due at wall time `now` (time.monotonic())."""
        with self.lock:
            due = self.latest.take(now)
        out = {}
        for part, m in due:
            try:
                means = image_array(m.image.encoding, m.image.height, m.image.width, m.image.step,
                                    m.image.is_bigendian, m.image.data)
            except ValueError as error:
                self.refused += 1
                rospy.logwarn_throttle(10.0, "live_view: %s image of goal %s not shown: %s", part, m.goal_id, error)
                continue
            meta = {"part": part, "goal_id": m.goal_id, "input_name": m.input_name, "input_unit": m.input_unit,
                    "binning": BINNINGS.get(m.binning, str(m.binning)), "origin": list(m.origin),
                    "pixel_size": list(m.pixel_size), "complete": bool(m.complete), "stamp": m.header.stamp.to_sec()}
            out["image_" + part] = clean(frame_payload(means, meta, self.max_side))
        with self.lock:
            self.snapshot.update(out)
        return out

    def hello(self) -> dict:
        with self.lock:
            return dict(self.snapshot)


class Commands:
    """What the page's buttons do; every method blocks (called on the server's worker threads)."""

    def __init__(self, watch: StageWatch):
        self.watch = watch
        self.cancel_pub = rospy.Publisher("trajectory/cancel", GoalID, queue_size=2)
        self.reset_name = rospy.resolve_name("driver/reset_fault")
        self.gains_name = rospy.resolve_name("controller")
        self.client, self.descriptions = None, {}
        self.gains_lock = threading.Lock()     # one gain change at a time (the refusal log is matched by order)

    def connect_gains(self, on_config):
        """Blocks until the controller's dynamic_reconfigure server is up; then every change calls on_config."""
        with contextlib.redirect_stderr(io.StringIO()):   # Debian's rospkg: "the rosdep view is empty", unrelated
            import dynamic_reconfigure.client
        client = dynamic_reconfigure.client.Client(self.gains_name)
        self.descriptions = {d["name"]: d for d in client.get_parameter_descriptions()}
        self.client = client
        client.set_config_callback(on_config)
        on_config(client.get_configuration())

    def gains_payload(self, config):
        descriptions = []
        for d in self.descriptions.values():
            choices = ast.literal_eval(d["edit_method"]).get("enum", []) if d.get("edit_method") else []
            descriptions.append(dict({k: d[k] for k in ("name", "type", "min", "max", "description")},
                                     choices=[{"name": c["name"], "value": c["value"]} for c in choices]))
        return {"descriptions": descriptions, "config": {n: config[n] for n in self.descriptions if n in config}}

    def set_gains(self, texts):
        if self.client is None:
            return {"ok": False, "message": f"REFUSED: {self.gains_name} (dynamic_reconfigure) is not up yet"}
        changes, problems = check_gain_changes(texts, self.descriptions)
        if problems:
            return {"ok": False, "message": "REFUSED: " + "; ".join(problems) + "; nothing was changed"}
        with self.gains_lock:
            seen = self.watch.refusal_count()
            applied = self.client.update_configuration(changes)
            kept = not_taken(changes, applied)
            if not kept:
                return {"ok": True, "message": "applied: " + ", ".join(f"{n} = {applied[n]:.6g}" for n in changes)}
            deadline = time.monotonic() + REFUSAL_WAIT   # wall clock: lockstep ROS time may stall
            reason = self.watch.refusal_after(seen)
            while reason is None and time.monotonic() < deadline:
                time.sleep(0.05)
                reason = self.watch.refusal_after(seen)
        why = reason or "(the controller's reason did not arrive on /rosout) " + "; ".join(kept)
        return {"ok": False, "message": "REFUSED by the controller, gains in force kept: " + why}

    def stop(self):
        self.cancel_pub.publish(GoalID())   # empty id, zero stamp: every goal of the server (actionlib)
        return {"ok": True, "message": "cancel sent to every goal: the stage holds where it is"}

    def reset_fault(self):
        from xystage_msgs.srv import ResetFault
        try:
            rospy.wait_for_service(self.reset_name, 2.0)
            response = rospy.ServiceProxy(self.reset_name, ResetFault)()
        except (rospy.ROSException, rospy.ServiceException) as error:
            return {"ok": False, "message": f"{self.reset_name}: {error}"}
        return {"ok": bool(response.success),
                "message": ("reset: " if response.success else "REFUSED: ") + response.message}

