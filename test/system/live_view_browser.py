#!/usr/bin/python3
"""System test of the live view (test/system/live_view.test: the lockstep stack with live_view:=true): a headless
Chromium loads the page through the DevTools protocol; the plots grow while a circle runs and hold that circle;
a gain typed into the page and applied reaches the controller (dynamic_reconfigure and its parameter); a gain
the controller refuses shows the controller's reason and changes nothing; a malformed gain is refused in the
page; Stop ends the running goal; Reset fault shows the driver's answer; the websocket refuses other sites'
pages; the page's sockets are the ones docs/security.md lists. Runs in ~50 s (chromium starts in ~5 s)."""
import asyncio
import math
import os
import sys
import time
import unittest
import xmlrpc.client

import rosgraph
import rospy
import tornado.httpclient
import tornado.websocket
from actionlib_msgs.msg import GoalStatus

from xystage_msgs.srv import ResetFault
from xystage_bringup import goals
from xystage_bringup.devtools import HeadlessChromium

HERE = os.path.dirname(os.path.realpath(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(HERE, "..", "reliability"))
import reliability_exposure as exposure  # noqa: E402  (the docs/security.md table parser and ss reader)
import stage_testing as st  # noqa: E402

NS = "/xystage"
RADIUS = 5e-6                 # m
CIRCLE_HZ = 4.0               # Hz (125.7 um/s: well inside the reachable speeds)
PAGE_TIMEOUT = 60.0           # wall s (chromium starts in ~5 s, in 40 s on a machine loaded 10x over)
POSITION_TOL = 1e-9           # m: a bucket mean of the reference lies on the circle's span to within this
SHOWN_REL_TOL = 1e-5          # the page shows gains to 6 significant digits
MIN_NEW_POINTS = 20           # buckets (0.2 s of loop time) that must be drawn in 1 wall s while the goal runs


class LiveViewBrowserTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("live_view_browser_test", anonymous=True)
        started = time.monotonic()
        st.wait_for(lambda: rospy.has_param(NS + "/live_view/url"), 60.0, f"{NS}/live_view/url")
        cls.url = rospy.get_param(NS + "/live_view/url")
        cls.action = st.trajectory_client(timeout=60.0)
        with open(os.devnull, "w") as quiet:   # Debian's rospkg: "the rosdep view is empty", unrelated
            saved, sys.stderr = sys.stderr, quiet
            import dynamic_reconfigure.client
            sys.stderr = saved
        cls.gains = dynamic_reconfigure.client.Client(NS + "/controller", timeout=30.0)
        rospy.loginfo("live_view_browser: stack, page server and gains client up after %.1f wall s",
                      time.monotonic() - started)
        cls.browser = HeadlessChromium(cls.url)
        rospy.loginfo("live_view_browser: chromium up after %.1f wall s", time.monotonic() - started)
        cls.browser.wait_for("liveView.connected && liveView.gains !== null", PAGE_TIMEOUT,
                             "the page to connect and show the gains")
        rospy.loginfo("live_view_browser: page shows the gains after %.1f wall s", time.monotonic() - started)

    @classmethod
    def tearDownClass(cls):
        cls.browser.close()

    def js(self, expression):
        return self.browser.evaluate(expression)

    def apply_gains_from_page(self, values):
        """Type values into the page's gain inputs and click Apply; return the server's reply (or None when the
        page refused before sending)."""
        before = self.js("liveView.replies.length")
        for name, text in values.items():
            self.js(f"(() => {{ const el = document.getElementById('gain-{name}'); el.value = {text!r}; "
                    f"el.dispatchEvent(new Event('input')); }})()")
        self.js("document.getElementById('apply-gains').click()")
        if self.js("document.getElementById('gains-msg').className").endswith("bad"):
            return None
        self.browser.wait_for(f"liveView.replies.length > {before}", PAGE_TIMEOUT, "the reply to set_gains")
        return self.js("liveView.replies[liveView.replies.length - 1]")

    def test_plot_grows_and_follows_a_running_circle(self):
        # Given a circle running on the stage
        goal = goals.circle(RADIUS, frequency=CIRCLE_HZ, centre=[goals.CENTRE, goals.CENTRE], cycles=40,
                            settling_cycles=1)
        self.action.send_goal(goal)
        st.wait_for(lambda: self.action.get_state() == GoalStatus.ACTIVE, 30.0, "the circle to start")
        self.browser.wait_for("document.getElementById('goal').textContent.startsWith('ACTIVE: CIRCLE')",
                              PAGE_TIMEOUT, "the goal panel to show the running circle")
        # (the approach to the circle's first point, at most 41 um at 100 um/s, is over 1 s of loop time later)
        # (the goal panel follows the action's status, on the wall clock: the first samples can reach the page later)
        self.browser.wait_for("liveView.last !== null", PAGE_TIMEOUT, "the page's first sample of the running circle")
        started = self.js("liveView.last.t")
        self.browser.wait_for(f"liveView.last.t >= {started} + 1.0", PAGE_TIMEOUT, "1 s of the circle on the page")
        # When the page's counter of drawn points is read twice while the circle runs
        first = self.js("liveView.pointsDrawn")
        time.sleep(1.0)   # 100 buckets at real-time speed (lockstep_max_speed 1)
        second = self.js("liveView.pointsDrawn")
        if second - first < MIN_NEW_POINTS:   # a loaded machine runs lockstep slower: give it time, not a pass
            st.wait_for(lambda: self.js("liveView.pointsDrawn") >= first + MIN_NEW_POINTS, 20.0,
                        f"{MIN_NEW_POINTS} more drawn points (pointsDrawn {first} -> {second} in 1 s)")
        self.assertEqual(self.action.get_state(), GoalStatus.ACTIVE, "the points were drawn while the circle ran")
        # Then more buckets were drawn, and the last 50 (2 periods) trace the circle's X span
        ref_x = [v for v in self.js("liveView.column('ref_x').slice(-50)") if v is not None]
        self.assertEqual(len(ref_x), 50)
        lo, hi = goals.CENTRE - RADIUS - POSITION_TOL, goals.CENTRE + RADIUS + POSITION_TOL
        self.assertTrue(all(lo <= v <= hi for v in ref_x),
                        f"reference X outside the circle: {min(ref_x)}..{max(ref_x)} m")
        self.assertGreater(max(ref_x) - min(ref_x), RADIUS, "50 buckets (2 periods) span most of the diameter")
        # and every drawn error bucket lies inside its own full-rate envelope
        inside = self.js("(() => { const e = liveView.column('err_x'), lo = liveView.column('err_min_x'), "
                         "hi = liveView.column('err_max_x'); return e.every((v, i) => v === null || "
                         "(lo[i] <= v && v <= hi[i])); })()")
        self.assertTrue(inside)
        self.assertIn(self.js("liveView.feedback.id"), [s["id"] for s in self.js("liveView.status")])
        # When Stop is clicked, Then the circle ends PREEMPTED (the stage holds)
        self.js("document.getElementById('stop').click()")
        st.wait_for(lambda: self.action.get_state() in st.TERMINAL_STATES, 30.0, "the circle to end after Stop")
        self.assertEqual(self.action.get_state(), GoalStatus.PREEMPTED)

    def test_gain_applied_on_the_page_reaches_the_controller(self):
        before = controller_gains()
        wanted = float(f"{0.8 * before['x_kp']:.6g}")
        try:
            reply = self.apply_gains_from_page({"x_kp": str(wanted)})
            self.assertIsNotNone(reply, self.js("document.getElementById('gains-msg').textContent"))
            self.assertTrue(reply["ok"], reply["message"])
            self.assertTrue(math.isclose(controller_gains()["x_kp"], wanted, rel_tol=1e-12))
            st.wait_for(lambda: math.isclose(self.gains.get_configuration(30.0)["x_kp"], wanted, rel_tol=1e-12),
                        PAGE_TIMEOUT, "dynamic_reconfigure's published configuration to hold the new x_kp")
            self.browser.wait_for(f"Math.abs(liveView.gains.config.x_kp - {wanted}) <= 1e-12 * {wanted}",
                                  PAGE_TIMEOUT, "the page to show the new gain in force")
        finally:
            self.gains.update_configuration({"x_kp": before["x_kp"]})

    def test_gain_the_controller_refuses_shows_its_reason_and_changes_nothing(self):
        before = controller_gains()
        # 1.7 dB gain margin on the nominal plant (test/reliability/reliability_gains.py): refused
        reply = self.apply_gains_from_page({"x_kp": "1e9", "x_ki": "1e12"})
        self.assertIsNotNone(reply)
        self.assertFalse(reply["ok"])
        shown = self.js("document.getElementById('gains-msg').textContent")
        self.assertIn("REFUSED by the controller", shown)
        self.assertIn("x axis: too little stability margin", shown)
        after = controller_gains()
        self.assertEqual((after["x_kp"], after["x_ki"]), (before["x_kp"], before["x_ki"]))
        self.browser.wait_for(f"Math.abs(Number(document.getElementById('gain-x_kp').value) - {before['x_kp']!r}) "
                              f"<= {SHOWN_REL_TOL} * {before['x_kp']!r}", PAGE_TIMEOUT,
                              "the page to show the gain in force again")

    def test_malformed_gain_is_refused_in_the_page(self):
        sent = self.js("liveView.replies.length")
        self.assertIsNone(self.apply_gains_from_page({"y_kd": "1e-3x"}))
        self.assertIn("y_kd: '1e-3x' is not a number", self.js("document.getElementById('gains-msg').textContent"))
        time.sleep(0.3)
        self.assertEqual(self.js("liveView.replies.length"), sent)
        self.js("document.getElementById('revert-gains').click()")

    def test_reset_fault_button_shows_the_drivers_answer(self):
        before = self.js("liveView.replies.length")
        self.js("document.getElementById('reset').click()")
        self.browser.wait_for(f"liveView.replies.length > {before}", PAGE_TIMEOUT, "the reply to reset_fault")
        shown = self.js("document.getElementById('command-msg').textContent")
        direct = rospy.ServiceProxy(NS + "/driver/reset_fault", ResetFault)()   # no fault: the same answer again
        self.assertEqual(shown, ("reset: " if direct.success else "REFUSED: ") + direct.message)

    def test_websocket_refuses_other_sites_and_rebound_names(self):
        ws_url = self.url.replace("http://", "ws://") + "ws"
        host = self.url.split("/")[2]
        self.assertEqual(websocket_status(ws_url, {"Origin": self.url.rstrip("/")}), 101)   # the page itself
        self.assertEqual(websocket_status(ws_url, {"Origin": "http://evil.example"}), 403)
        port = host.rpartition(":")[2]
        self.assertEqual(websocket_status(ws_url, {"Origin": f"http://evil.example:{port}",
                                                   "Host": f"evil.example:{port}"}), 403)

    def test_sockets_of_the_page_are_the_ones_docs_security_lists(self):
        master = rosgraph.Master(rospy.get_name())
        node = NS + "/live_view"
        uri = master.lookupNode(node)
        _, _, pid = xmlrpc.client.ServerProxy(uri).getPid(rospy.get_name())
        xmlrpc_port = int(uri.rstrip("/").rpartition(":")[2])
        http_port = int(self.url.rstrip("/").rpartition(":")[2])
        documented = {(r[1], r[2]) for r in exposure.doc_table("exposure") if r[0] == node}
        measured = set()
        for address, port in exposure.listening_sockets().get(pid, []):
            kind = "XML-RPC" if port == xmlrpc_port else documented_http(documented) if port == http_port else "TCPROS"
            measured.add((kind, address))
        self.assertEqual(measured, documented)


def controller_gains():
    """The gains in force: the dynamic_reconfigure server sets its parameters before it answers a set (the
    client's cached configuration follows later, on a topic)."""
    return rospy.get_param(NS + "/controller")


def websocket_status(url, headers):
    """HTTP status of a websocket handshake with these headers (101: switched to the websocket)."""
    async def attempt():
        try:
            connection = await tornado.websocket.websocket_connect(
                tornado.httpclient.HTTPRequest(url, headers=headers))
        except tornado.httpclient.HTTPClientError as error:
            return error.code
        connection.close()
        return 101
    return asyncio.new_event_loop().run_until_complete(asyncio.wait_for(attempt(), PAGE_TIMEOUT))


def documented_http(documented):
    """The socket name docs/security.md gives the page's own port (the row that is neither XML-RPC nor TCPROS)."""
    names = [kind for kind, _ in documented if kind not in ("XML-RPC", "TCPROS")]
    return names[0] if names else "HTTP"


if __name__ == "__main__":
    import rostest
    rostest.rosrun("xystage_bringup", "live_view_browser", LiveViewBrowserTest)
