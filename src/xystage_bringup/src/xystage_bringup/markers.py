"""rviz markers for the stage: reference and actual path magnified about the stage centre, and the current
errors as text. Pure functions of the state history (no rospy), so that they are testable."""
from collections import deque

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray


class PathHistory:
    """The last `length` reference and measured positions (m): the trail rviz draws.

    add_state() follows the goals: a new goal starts a new trail, and when a goal ends its trail is kept
    (`frozen`) until the next goal starts, so that a finished circle stays drawn instead of shrinking to
    the resting point. Before the first goal the trail follows the stage."""

    def __init__(self, length: int):
        self.reference = deque(maxlen=length)
        self.position = deque(maxlen=length)
        self.goal = None       # id of the last goal seen active
        self.frozen = False    # the last goal ended: its trail is kept as it was

    def add(self, reference, position) -> None:
        self.reference.append((reference[0], reference[1]))
        self.position.append((position[0], position[1]))

    def add_state(self, active_goal: str, reference, position) -> None:
        if active_goal:
            if active_goal != self.goal:
                self.clear()
                self.goal = active_goal
            self.frozen = False
        elif self.goal is not None:
            self.frozen = True
        if not self.frozen:
            self.add(reference, position)

    def clear(self) -> None:
        self.reference.clear()
        self.position.clear()


class MarkerBuilder:
    """Points p are drawn at centre + magnification * (p - centre), at height z above the base frame.

    Tracking errors are nanometres: even magnified 1000x they would vanish under the line width, so the
    actual path is drawn at reference + error_magnification * (actual - reference) (1 = true scale); the
    text says both factors."""

    def __init__(self, frame_id: str, centre, magnification: float, z: float, error_magnification: float = 1.0,
                 namespace: str = "xystage"):
        self.frame_id = frame_id
        self.centre = centre
        self.magnification = magnification
        self.error_magnification = error_magnification
        self.z = z
        self.namespace = namespace

    def magnify(self, x: float, y: float, z_offset: float = 0.0) -> Point:
        return Point(self.centre[0] + self.magnification * (x - self.centre[0]),
                     self.centre[1] + self.magnification * (y - self.centre[1]), self.z + z_offset)

    def actual_point(self, reference, position) -> Point:
        k = self.error_magnification
        return self.magnify(reference[0] + k * (position[0] - reference[0]),
                            reference[1] + k * (position[1] - reference[1]), 0.0002)

    def _marker(self, marker_id: int, kind: int, stamp, color) -> Marker:
        marker = Marker()
        marker.header.frame_id = self.frame_id
        marker.header.stamp = stamp
        marker.ns = self.namespace
        marker.id = marker_id
        marker.type = kind
        marker.action = Marker.ADD
        marker.pose.orientation.w = 1.0
        marker.color = ColorRGBA(*color)
        return marker

    def build(self, history: PathHistory, state, stamp) -> MarkerArray:
        markers = MarkerArray()
        paths = ((0, [self.magnify(x, y) for x, y in history.reference], (1.0, 0.25, 0.25, 1.0), 0.0004),
                 (1, [self.actual_point(r, p) for r, p in zip(history.reference, history.position)],
                  (0.3, 0.7, 1.0, 1.0), 0.0003))
        for marker_id, points, color, width in paths:
            line = self._marker(marker_id, Marker.LINE_STRIP, stamp, color)
            line.scale.x = width
            line.points = points
            if len(line.points) < 2:
                line.action = Marker.DELETE
            markers.markers.append(line)
        text = self._marker(2, Marker.TEXT_VIEW_FACING, stamp, (1.0, 1.0, 1.0, 1.0))
        text.scale.z = 0.0028
        text.pose.position = Point(self.centre[0], self.centre[1] - 0.036, self.z + 0.002)
        text.text = self.error_text(state)
        if history.frozen:
            text.text += "\nidle: the path of the last goal"
        markers.markers.append(text)
        # the current point, so that a stopped stage is still visible
        dot = self._marker(3, Marker.SPHERE, stamp, (0.2, 0.6, 1.0, 1.0))
        dot.scale.x = dot.scale.y = dot.scale.z = 0.0015
        dot.pose.position = self.actual_point(state.reference, state.position)
        markers.markers.append(dot)
        return markers

    def error_text(self, state) -> str:
        modes = {0: "off", 1: "FB", 2: "FF+FB", 3: "FF"}
        line = (f"error x {state.error[0]*1e9:+8.1f} nm  y {state.error[1]*1e9:+8.1f} nm\n"
                f"pos ({state.position[0]*1e6:.3f}, {state.position[1]*1e6:.3f}) um  "
                f"[{modes.get(state.mode[0], '?')}/{modes.get(state.mode[1], '?')}]\n"
                f"red reference, blue actual: path x{self.magnification:g}, error x{self.error_magnification:g} more")
        if state.fault_flags & 65536:
            line += "\nSAFE STATE"
        return line
