"""A headless Chromium driven through the DevTools protocol (its websocket, with tornado's client): load a
page, evaluate JavaScript in it, take a screenshot. Used by the live view's browser test and by
scripts/live_view_screenshot. Chromium runs with a throw-away profile and --no-sandbox when run as root (CI)."""
import asyncio
import base64
import itertools
import json
import os
import shutil
import subprocess
import tempfile
import time
import urllib.request

import tornado.websocket

CHROMIUM = "/usr/bin/chromium"   # Debian 12's package `chromium`


class BrowserError(RuntimeError):
    """Chromium did not start, a DevTools call failed or timed out, or page JavaScript threw; says which."""


class HeadlessChromium:
    def __init__(self, url: str, width: int = 1400, height: int = 960, timeout: float = 60.0):
        if not os.access(CHROMIUM, os.X_OK):
            raise BrowserError(f"{CHROMIUM} not found (apt-get install chromium)")
        self.timeout = timeout
        self.profile = tempfile.mkdtemp(prefix="xystage_chromium_")
        self.log_path = os.path.join(self.profile, "chromium.log")
        args = [CHROMIUM, "--headless=new", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
                "--no-default-browser-check", "--hide-scrollbars", "--remote-debugging-port=0",
                "--remote-allow-origins=*", f"--user-data-dir={self.profile}", f"--window-size={width},{height}",
                # no network of its own (CI has none), and no throttling of the page's timers
                "--disable-background-networking", "--disable-component-update", "--disable-extensions",
                "--disable-sync", "--disable-default-apps", "--no-pings", "--mute-audio", "--password-store=basic",
                "--disable-background-timer-throttling", "--disable-renderer-backgrounding",
                "--disable-backgrounding-occluded-windows", "about:blank"]
        if os.geteuid() == 0:
            args.insert(1, "--no-sandbox")   # chromium refuses to run as root with its sandbox
        with open(self.log_path, "w") as log:
            self.process = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT)
        self.ids = itertools.count(1)
        self.loop = asyncio.new_event_loop()
        try:
            port = self._devtools_port()
            page = self._page_target(port)
            self.ws = self._run(self._connect(page))
            self.call("Page.enable")
            self.call("Runtime.enable")
            self.call("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1,
                      mobile=False)   # the page's size, whatever the headless window's frame takes
            self.navigate(url)
        except Exception:
            self.close()
            raise

    def _devtools_port(self) -> int:
        """Chromium writes the port it chose into <profile>/DevToolsActivePort."""
        path = os.path.join(self.profile, "DevToolsActivePort")
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise BrowserError(f"chromium exited with {self.process.returncode}: {self._log_tail()}")
            if os.path.exists(path):
                with open(path) as f:
                    first = f.readline().strip()
                if first.isdigit():
                    return int(first)
            time.sleep(0.05)
        raise BrowserError(f"chromium did not open its DevTools port in {self.timeout:g} s: {self._log_tail()}")

    def _page_target(self, port: int) -> str:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=self.timeout) as reply:
            targets = json.loads(reply.read())
        pages = [t for t in targets if t.get("type") == "page"]
        if not pages:
            raise BrowserError(f"chromium lists no page target: {targets}")
        return pages[0]["webSocketDebuggerUrl"]

    def _log_tail(self) -> str:
        with open(self.log_path) as f:
            return f.read()[-800:]

    def _run(self, awaitable):
        return self.loop.run_until_complete(asyncio.wait_for(awaitable, self.timeout))

    @staticmethod
    async def _connect(url):   # inside the coroutine: tornado's future then belongs to this loop
        return await tornado.websocket.websocket_connect(url, max_message_size=1 << 27)

    async def _call(self, method, params):
        ident = next(self.ids)
        await self.ws.write_message(json.dumps({"id": ident, "method": method, "params": params}))
        while True:
            text = await self.ws.read_message()
            if text is None:
                raise BrowserError(f"DevTools connection closed during {method}")
            reply = json.loads(text)
            if reply.get("id") == ident:   # events (no id) and other replies are skipped
                if "error" in reply:
                    raise BrowserError(f"{method}: {reply['error']}")
                return reply.get("result", {})

    def call(self, method: str, **params) -> dict:
        try:
            return self._run(self._call(method, params))
        except asyncio.TimeoutError:
            raise BrowserError(f"DevTools {method} did not answer in {self.timeout:g} s; chromium's log ends: "
                               f"{self._log_tail()}") from None

    def navigate(self, url: str) -> None:
        self.call("Page.navigate", url=url)
        self.wait_for("document.readyState === 'complete' && location.href !== 'about:blank'", self.timeout,
                      f"{url} to load")

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page (JSON-serialisable values)."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in result:
            details = result["exceptionDetails"]
            raise BrowserError(f"page JavaScript threw on '{expression}': "
                               f"{details.get('exception', {}).get('description', details.get('text'))}")
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout: float, why: str):
        """Poll a JavaScript expression until it is truthy (wall-clock timeout that says what it waited for)."""
        deadline = time.monotonic() + timeout
        while True:
            value = self.evaluate(expression)
            if value:
                return value
            if time.monotonic() > deadline:
                raise BrowserError(f"timed out after {timeout:g} s waiting for {why} ({expression})")
            time.sleep(0.05)

    def screenshot(self, path: str) -> None:
        data = self.call("Page.captureScreenshot", format="png")["data"]
        with open(path, "wb") as f:
            f.write(base64.b64decode(data))

    def close(self) -> None:
        if getattr(self, "ws", None) is not None:
            self.ws.close()
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.loop.close()
        shutil.rmtree(self.profile, ignore_errors=True)
