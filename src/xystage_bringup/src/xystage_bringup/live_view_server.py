"""The live view's web server (tornado): the page, and the websocket that pushes the stage to it."""
import concurrent.futures
import ipaddress
import json
import os
import socket
import threading
import time

import rospkg
import rospy
import tornado.httpserver
import tornado.ioloop
import tornado.netutil
import tornado.web
import tornado.websocket

from xystage_bringup.live_view_stage import Commands, ImageWatch, StageWatch, clean

LOCAL_NAMES = {"localhost", socket.gethostname(), socket.getfqdn()}   # Host names a page may use besides addresses


class Socket(tornado.websocket.WebSocketHandler):
    """One page. Only a page of this server may connect: tornado's check_origin (same origin) refuses another
    site's page in the same browser, and the Host must be an address or this machine's name, so that a site
    whose DNS name was re-pointed at 127.0.0.1 (DNS rebinding) is refused too."""

    def initialize(self, view):
        self.view = view

    def check_origin(self, origin):
        host = self.request.host_name
        try:
            ipaddress.ip_address(host.strip("[]"))
            named_by_address = True
        except ValueError:
            named_by_address = False
        return super().check_origin(origin) and (named_by_address or host in LOCAL_NAMES)

    def open(self):
        self.view.clients.add(self)
        samples, snapshot = self.view.watch.hello()
        snapshot.update(self.view.images.hello())
        self.write_message(json.dumps({"type": "hello", "ns": rospy.get_namespace().rstrip("/"),
                                       "samples": samples, "topics": snapshot, "gains": self.view.gains},
                                      allow_nan=False))

    def on_close(self):
        self.view.clients.discard(self)

    async def on_message(self, text):
        try:
            request = json.loads(text)
            kind = request.get("type")
        except (ValueError, AttributeError):
            request, kind = {}, None
        commands = self.view.commands
        actions = {"set_gains": lambda: commands.set_gains(request.get("changes") or {}),
                   "stop": commands.stop, "reset_fault": commands.reset_fault}
        action = actions.get(kind)
        try:
            reply = {"ok": False, "message": f"unknown request {text[:80]!r}"} if action is None else \
                await tornado.ioloop.IOLoop.current().run_in_executor(self.view.workers, action)
        except Exception as error:   # e.g. the controller went away during a set: the page must hear why
            reply = {"ok": False, "message": f"{kind} failed: {error}"}
        reply.update({"type": "reply", "request": kind})
        if not self.ws_connection or self.ws_connection.is_closing():
            return
        self.write_message(json.dumps(clean(reply), allow_nan=False))


class LiveView:
    def __init__(self):
        self.address = rospy.get_param("~address", "127.0.0.1")
        self.port = int(rospy.get_param("~port", 8090))
        bucket = float(rospy.get_param("~bucket", 0.01))
        history = float(rospy.get_param("~history", 10.0))
        push_rate = float(rospy.get_param("~push_rate", 20.0))
        image_rate = float(rospy.get_param("~image_rate", 5.0))
        image_max_pixels = rospy.get_param("~image_max_pixels", 512)
        for name, value in (("~bucket", bucket), ("~history", history), ("~push_rate", push_rate),
                            ("~image_rate", image_rate)):
            if not value > 0 or value == float("inf"):
                raise ValueError(f"{rospy.resolve_name(name)} must be a finite number > 0, got {value}")
        if not isinstance(image_max_pixels, int) or isinstance(image_max_pixels, bool) or image_max_pixels < 16:
            raise ValueError(f"{rospy.resolve_name('~image_max_pixels')} must be an integer >= 16, "
                             f"got {image_max_pixels!r}")
        self.watch = StageWatch(bucket, history)
        self.images = ImageWatch(image_rate, image_max_pixels)
        self.commands = Commands(self.watch)
        self.clients = set()
        self.gains = None
        self.workers = concurrent.futures.ThreadPoolExecutor(max_workers=2)
        self.loop = tornado.ioloop.IOLoop.current()
        web = os.path.join(rospkg.RosPack().get_path("xystage_bringup"), "web")
        app = tornado.web.Application([
            (r"/ws", Socket, {"view": self}),
            (r"/()", tornado.web.StaticFileHandler, {"path": web, "default_filename": "index.html"}),
            (r"/(.*)", tornado.web.StaticFileHandler, {"path": web}),
        ])
        sockets = tornado.netutil.bind_sockets(self.port, address=self.address)
        tornado.httpserver.HTTPServer(app).add_sockets(sockets)
        host, port = sockets[0].getsockname()[:2]
        self.url = f"http://{host if ':' not in host else '[' + host + ']'}:{port}/"
        rospy.set_param("~url", self.url)
        rospy.loginfo("live_view: serving %s (bucket %g s of loop time with min/max envelope)", self.url, bucket)
        tornado.ioloop.PeriodicCallback(self.push, 1000.0 / push_rate).start()
        threading.Thread(target=self.commands.connect_gains, args=(self.on_config,), daemon=True).start()

    def on_config(self, config):   # rospy thread: hand the gains to the loop
        if config is None:         # dynamic_reconfigure calls back before its first configuration arrived
            return
        payload = clean(self.commands.gains_payload(config))
        self.loop.add_callback(self._set_gains, payload)

    def _set_gains(self, payload):
        self.gains = payload
        self.broadcast({"type": "gains", "gains": payload})

    def push(self):
        samples, topics = self.watch.drain()
        topics.update(self.images.drain(time.monotonic()))
        if samples or topics:
            self.broadcast({"type": "update", "samples": samples, "topics": topics})

    def broadcast(self, message):
        if not self.clients:
            return
        text = json.dumps(message, allow_nan=False)
        for client in list(self.clients):
            try:
                client.write_message(text)
            except tornado.websocket.WebSocketClosedError:
                self.clients.discard(client)

    def spin(self):
        rospy.on_shutdown(lambda: self.loop.add_callback(self.loop.stop))
        self.loop.start()
        self.workers.shutdown(wait=False)
