"""A real headless Chromium, driven over the DevTools protocol: what the tests and the README's
pictures see of a report or a view.

The browser starts with a fresh profile and everything that would reach out switched off
(background networking, component updates, sync, QUIC), so a page that loads anything from
outside this machine shows it as a request (`Page.requests`); every console error and uncaught
exception is collected (`Page.errors`), and the screenshot is the PNG the browser rendered.
WebGL runs on SwiftShader, Chromium's software renderer, since there is no GPU (`--disable-gpu`).
"""

from __future__ import annotations

import base64
import itertools
import json
import shutil
import subprocess
import tempfile
import time
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--enable-unsafe-swiftshader", "--use-angle=swiftshader", "--hide-scrollbars",
    "--mute-audio", "--remote-debugging-port=0",
)
NAMES = ("chromium", "chromium-browser", "google-chrome", "chrome")


def find_chromium() -> str | None:
    """The browser's executable on PATH (Debian's package is `chromium`), or None."""
    for name in NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


class BrowserError(RuntimeError):
    """The browser did not start, or a page did not load in time."""


@dataclass
class Page:
    """What loading one URL gave."""

    url: str
    errors: list[str] = field(default_factory=list)
    """Console errors and uncaught exceptions, in order."""
    requests: list[str] = field(default_factory=list)
    """Every URL the page asked for."""
    png: bytes = b""

    def outside(self, allowed: tuple[str, ...] = ("file:", "data:", "blob:", "about:",
                                                  "http://127.0.0.1", "ws://127.0.0.1",
                                                  "http://localhost", "ws://localhost")
                ) -> list[str]:
        """The requests to anywhere but this machine."""
        return [u for u in self.requests if not u.startswith(allowed)]


class Browser:
    """One Chromium process with one tab; `load` a URL, get its errors and a screenshot."""

    def __init__(self, executable: str | None = None, *, width: int = 1280,
                 height: int = 900) -> None:
        found = executable or find_chromium()
        if found is None:
            raise BrowserError("no Chromium found (Debian: apt-get install chromium)")
        self.width, self.height = width, height
        self._profile = tempfile.mkdtemp(prefix="rolecast-chromium-")
        self._process = subprocess.Popen(
            [found, *FLAGS, f"--user-data-dir={self._profile}",
             f"--window-size={width},{height}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self._ids = itertools.count(1)
        self._socket: Any = None
        self._events: list[dict[str, Any]] = []
        try:
            self._connect()
        except BaseException:
            self.close()
            raise

    # -- the protocol -------------------------------------------------------------------------

    def _connect(self, timeout: float = 30.0) -> None:
        from websockets.sync.client import connect

        marker = Path(self._profile) / "DevToolsActivePort"
        deadline = time.monotonic() + timeout
        while not marker.is_file() or len(marker.read_text().split()) < 2:
            if self._process.poll() is not None:
                raise BrowserError(f"Chromium exited at start (status {self._process.returncode})")
            if time.monotonic() > deadline:
                raise BrowserError("Chromium did not open its DevTools port")
            time.sleep(0.05)
        port = int(marker.read_text().split()[0])
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as reply:
            targets = json.loads(reply.read())
        page = next(t for t in targets if t.get("type") == "page")
        self._socket = connect(page["webSocketDebuggerUrl"], max_size=None, open_timeout=10)
        for method in ("Page.enable", "Runtime.enable", "Log.enable", "Network.enable"):
            self.call(method)
        self.call("Emulation.setDeviceMetricsOverride", width=self.width, height=self.height,
                  deviceScaleFactor=1, mobile=False)

    def call(self, method: str, timeout: float = 60.0, **params: Any) -> dict[str, Any]:
        """One DevTools command; the events that arrive meanwhile are kept for `load`."""
        ident = next(self._ids)
        self._socket.send(json.dumps({"id": ident, "method": method, "params": params}))
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BrowserError(f"no answer to {method} within {timeout:g} s")
            message = json.loads(self._socket.recv(timeout=left))
            if message.get("id") == ident:
                if "error" in message:
                    raise BrowserError(f"{method}: {message['error'].get('message')}")
                result: dict[str, Any] = message.get("result", {})
                return result
            if "method" in message:
                self._events.append(message)

    def _pump(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            try:
                message = json.loads(self._socket.recv(timeout=left))
            except TimeoutError:
                return
            if "method" in message:
                self._events.append(message)

    def wait(self, seconds: float) -> None:
        """Let the page run for `seconds`, keeping what it reports (for the next `load`)."""
        self._pump(seconds)

    def evaluate(self, expression: str) -> Any:
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True,
                           awaitPromise=True)
        return result.get("result", {}).get("value")

    # -- pages --------------------------------------------------------------------------------

    def load(self, url: str, *, ready: str = "document.readyState === 'complete'",
             timeout: float = 60.0, settle: float = 1.0, full_page: bool = False) -> Page:
        """Open `url`, wait until the JavaScript expression `ready` holds (then `settle` s
        more, for the last frames to render), and take a screenshot."""
        self._events.clear()
        self.call("Page.navigate", url=url)
        deadline = time.monotonic() + timeout
        while not self.evaluate(f"Boolean({ready})"):
            if time.monotonic() > deadline:
                raise BrowserError(f"{url}: not ready within {timeout:g} s ({ready})")
            self._pump(0.2)
        self._pump(settle)
        page = Page(url)
        if full_page:
            size = self.call("Page.getLayoutMetrics")["cssContentSize"]
            self.call("Emulation.setDeviceMetricsOverride", width=self.width,
                      height=int(size["height"]), deviceScaleFactor=1, mobile=False)
            self._pump(settle)
        shot = self.call("Page.captureScreenshot", format="png")
        page.png = base64.b64decode(shot["data"])
        if full_page:
            self.call("Emulation.setDeviceMetricsOverride", width=self.width,
                      height=self.height, deviceScaleFactor=1, mobile=False)
        for event in self._events:
            method, params = event["method"], event.get("params", {})
            if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                page.errors.append(" ".join(str(a.get("value", a.get("description", "")))
                                            for a in params.get("args", [])))
            elif method == "Runtime.exceptionThrown":
                details = params.get("exceptionDetails", {})
                page.errors.append(str(details.get("exception", {}).get("description")
                                       or details.get("text")))
            elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
                entry = params["entry"]
                page.errors.append(f"{entry.get('source')}: {entry.get('text')} "
                                   f"{entry.get('url', '')}".strip())
            elif method == "Network.requestWillBeSent":
                page.requests.append(params.get("request", {}).get("url", ""))
        return page

    def close(self) -> None:
        if self._socket is not None:
            try:
                self._socket.close()
            except Exception:  # noqa: BLE001 - closing a socket to a browser that is going away
                pass
            self._socket = None
        if self._process.poll() is None:
            self._process.terminate()
            try:
                self._process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def non_blank(png: bytes, *, least: int = 8) -> bool:
    """Whether a screenshot shows something: at least `least` distinct colours, and under
    98 % of its pixels the one most common colour (a blank page is one colour)."""
    import io

    from PIL import Image

    image = Image.open(io.BytesIO(png)).convert("RGB")
    small = image.resize((image.width // 4 or 1, image.height // 4 or 1))
    colours = small.getcolors(maxcolors=1 << 20) or []
    if len(colours) < least:
        return False
    top = max(count for count, _ in colours)
    return top < 0.98 * small.width * small.height
