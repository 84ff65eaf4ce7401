"""A headless Chromium driven over the Chrome DevTools Protocol, for the animation tests.

The protocol runs over ``--remote-debugging-pipe`` (JSON messages separated by NUL bytes on
file descriptors 3 and 4), so no port is opened and no websocket client is needed: the
standard library suffices. Network access is cut three ways: host names resolve to nothing
(``--host-resolver-rules``), a dead proxy is configured, and every request the page makes is
recorded from ``Network.requestWillBeSent`` so that tests can assert there were none besides
the page itself.

WebGL without a GPU uses SwiftShader (``--use-angle=swiftshader --enable-unsafe-swiftshader``).

Without Chromium the tests skip, unless ``TOSSCATCH_REQUIRE_BROWSER=1`` (set it in CI), which
turns the skip into a failure.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

ARTIFACTS = Path(__file__).resolve().parents[3] / "test-artifacts"
WIDTH, HEIGHT = 1200, 800  # [px] viewport of every test page


def chromium_path() -> str | None:
    """The Chromium binary: ``$TOSSCATCH_CHROMIUM``, else ``chromium`` on PATH."""
    env = os.environ.get("TOSSCATCH_CHROMIUM")
    if env:
        return env if os.access(env, os.X_OK) else None
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    return None


class CDPError(RuntimeError):
    """The browser answered a command with an error, or did not answer in time."""


class Chromium:
    """One headless Chromium process with one page attached (flattened session)."""

    FLAGS = (
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--no-default-browser-check",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-extensions",
        "--disable-dev-shm-usage",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--host-resolver-rules=MAP * ~NOTFOUND",
        "--proxy-server=127.0.0.1:9",
        "--proxy-bypass-list=<-loopback>",
        "--allow-file-access-from-files",
        f"--window-size={WIDTH},{HEIGHT}",
        "--remote-debugging-pipe",
    )

    def __init__(self, binary: str) -> None:
        self._profile = tempfile.mkdtemp(prefix="tosscatch-chromium-")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def wire_fds() -> None:  # in the child: the protocol wants fds 3 (in) and 4 (out)
            a, b = os.dup(to_browser_r), os.dup(from_browser_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self._stderr = open(Path(self._profile) / "stderr.log", "wb")  # noqa: SIM115
        self.process = subprocess.Popen(
            [binary, *self.FLAGS, f"--user-data-dir={self._profile}", "about:blank"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=self._stderr,
            pass_fds=(3, 4),
            preexec_fn=wire_fds,  # the test process does not run other threads here
        )
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buffer = b""
        self._next_id = 0
        self.url = "about:blank"
        self.session = ""
        self.events: list[dict[str, Any]] = []
        try:
            self._attach()
        except BaseException:
            self.close()
            raise

    def _attach(self) -> None:
        targets = self.call("Target.getTargets")["targetInfos"]
        page = next(t for t in targets if t["type"] == "page")
        self.session = self.call("Target.attachToTarget", targetId=page["targetId"], flatten=True)[
            "sessionId"
        ]
        for domain in ("Runtime", "Log", "Network", "Page"):
            self.page(f"{domain}.enable")
        self.page(
            "Emulation.setDeviceMetricsOverride",
            width=WIDTH,
            height=HEIGHT,
            deviceScaleFactor=1,
            mobile=False,
        )

    # -- protocol --------------------------------------------------------------------------

    def _send(self, method: str, params: dict[str, Any], session: str | None) -> int:
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method, "params": params}
        if session is not None:
            message["sessionId"] = session
        os.write(self._to_browser, json.dumps(message).encode() + b"\0")
        return self._next_id

    def _pump(self, timeout: float) -> bool:
        """Read what the browser has sent within ``timeout`` seconds; False on timeout."""
        ready, _, _ = select.select([self._from_browser], [], [], max(timeout, 0.0))
        if not ready:
            return False
        chunk = os.read(self._from_browser, 1 << 20)
        if not chunk:
            raise CDPError("the browser closed the protocol pipe: " + self.stderr_tail())
        self._buffer += chunk
        return True

    def _messages(self) -> Iterator[dict[str, Any]]:
        while b"\0" in self._buffer:
            raw, self._buffer = self._buffer.split(b"\0", 1)
            yield json.loads(raw)

    def call(
        self, method: str, session: str | None = None, timeout: float = 30.0, **params: Any
    ) -> Any:
        """Send a command and return its result; events that arrive meanwhile are kept."""
        wanted = self._send(method, params, session)
        deadline = time.monotonic() + timeout
        while True:
            for message in self._messages():
                if message.get("id") == wanted:
                    if "error" in message:
                        raise CDPError(f"{method}: {message['error']}")
                    return message.get("result", {})
                if "method" in message:
                    self.events.append(message)
            if not self._pump(deadline - time.monotonic()) and time.monotonic() >= deadline:
                raise CDPError(f"{method}: no answer within {timeout} s")

    def page(self, method: str, timeout: float = 30.0, **params: Any) -> Any:
        """A command to the attached page."""
        return self.call(method, session=self.session, timeout=timeout, **params)

    def wait_event(self, method: str, timeout: float = 30.0) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        seen = 0
        while True:
            for event in self.events[seen:]:
                if event["method"] == method:
                    return event
            seen = len(self.events)
            for message in self._messages():
                if "method" in message:
                    self.events.append(message)
            if (
                not self._pump(min(0.2, deadline - time.monotonic()))
                and time.monotonic() >= deadline
            ):
                raise CDPError(f"no {method} within {timeout} s")

    # -- page helpers ----------------------------------------------------------------------

    def navigate(self, url: str, timeout: float = 60.0) -> None:
        self.events.clear()
        self.url = url
        result = self.page("Page.navigate", url=url)
        if result.get("errorText"):
            raise CDPError(f"navigation to {url} failed: {result['errorText']}")
        self.wait_event("Page.loadEventFired", timeout=timeout)

    def evaluate(self, expression: str, timeout: float = 30.0) -> Any:
        """The value of a JavaScript expression (promises are awaited)."""
        result = self.page(
            "Runtime.evaluate",
            expression=expression,
            returnByValue=True,
            awaitPromise=True,
            timeout=timeout,
        )
        if "exceptionDetails" in result:
            raise CDPError(f"{expression!r} threw: {result['exceptionDetails']}")
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout: float = 30.0) -> Any:
        """Poll a JavaScript expression until it is truthy; return its value."""
        deadline = time.monotonic() + timeout
        while True:
            value = self.evaluate(expression)
            if value:
                return value
            if time.monotonic() >= deadline:
                raise CDPError(f"{expression!r} still falsy after {timeout} s")
            self._pump(0.05)

    def screenshot(self) -> bytes:
        data = self.page("Page.captureScreenshot", format="png")["data"]
        return base64.b64decode(data)

    def errors(self) -> list[str]:
        """Console errors, uncaught exceptions and error log entries seen so far."""
        for message in self._messages():
            if "method" in message:
                self.events.append(message)
        out = []
        for event in self.events:
            method, params = event["method"], event.get("params", {})
            if method == "Runtime.exceptionThrown":
                out.append(json.dumps(params.get("exceptionDetails", {}))[:800])
            elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                args = [a.get("value", a.get("description")) for a in params.get("args", [])]
                out.append(f"console.{params['type']}: {args}")
            elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
                entry = params["entry"]
                out.append(f"log: {entry.get('text')} ({entry.get('url', '')})")
        return out

    def requests(self) -> list[str]:
        return [
            e["params"]["request"]["url"]
            for e in self.events
            if e["method"] == "Network.requestWillBeSent"
        ]

    def stderr_tail(self) -> str:
        self._stderr.flush()
        return (Path(self._profile) / "stderr.log").read_text(errors="replace")[-2000:]

    def close(self) -> None:
        with contextlib.suppress(CDPError, OSError):
            self.call("Browser.close", timeout=5.0)
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(timeout=10)
        for fd in (self._to_browser, self._from_browser):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._stderr.close()
        shutil.rmtree(self._profile, ignore_errors=True)


@pytest.fixture(scope="module")
def chromium() -> Iterator[Chromium]:
    binary = chromium_path()
    if binary is None and os.environ.get("TOSSCATCH_REQUIRE_BROWSER") == "1":
        pytest.fail("TOSSCATCH_REQUIRE_BROWSER=1 but chromium was not found")
    if binary is None:
        pytest.skip(
            "chromium not found: install it with scripts/install_browser.sh"
            " or point TOSSCATCH_CHROMIUM at a Chromium binary"
        )
    browser = Chromium(binary)
    try:
        yield browser
    finally:
        browser.close()


@pytest.fixture(scope="session")
def artifacts() -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    return ARTIFACTS
