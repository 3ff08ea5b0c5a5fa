"""`rolecast view`'s server: only this machine's own pages may connect, a port is chosen within
1-65535 and said when it cannot be had, and a bad client costs one line in the terminal.

Everything here talks to the real server with a real websocket client (the `websockets`
library, as a browser's page would) or runs the command as a user does.
"""

from __future__ import annotations

import errno
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import msgspec
import pytest
from pictures_helpers import ROOT, compiled, env, free_port, rolecast
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from compiler.plan import read_plan


def _protocol() -> list[Any]:
    import viser

    return [f"viser-v{viser.__version__}"]


@pytest.fixture(scope="module")
def server() -> Iterator[int]:
    """A view of the paper's example on a real viser server, in this process."""
    from compiler.pictures.cell import Cell, plan_bodies
    from compiler.pictures.serve import start

    plan = read_plan(compiled("aluminium_frame"))
    running, _ = start(Cell(plan, plan_bodies(plan), [], "none (this test)"), free_port())
    try:
        yield running.get_port()
    finally:
        running.stop()


def _replay(port: int, **options: Any) -> int:
    """Bytes of the first frame of the scene a client is sent."""
    with connect(f"ws://127.0.0.1:{port}", subprotocols=_protocol(), max_size=None,
                 open_timeout=10, **options) as client:
        frame = client.recv(timeout=10)
        return len(frame)


@pytest.mark.parametrize("origin", ["http://evil.example", "http://evil.example:{port}",
                                    "http://127.0.0.1:{other}", "null",
                                    "https://127.0.0.1:{port}"])
def test_a_page_of_another_origin_is_refused(server: int, origin: str) -> None:
    """Regression: `Origin: http://evil.example` was sent the whole scene (352 KB)."""
    with pytest.raises(InvalidStatus) as refused:
        _replay(server, origin=origin.format(port=server, other=server + 1))
    assert refused.value.response.status_code == 403


@pytest.mark.parametrize("origin", ["http://127.0.0.1:{port}", "http://localhost:{port}", None])
def test_the_served_page_itself_is_let_in(server: int, origin: str | None) -> None:
    options = {} if origin is None else {"origin": origin.format(port=server)}
    assert _replay(server, **options) > 1000  # the scene's first frame


def test_a_request_addressed_to_another_host_is_refused(server: int) -> None:
    """DNS rebinding: a page of evil.example whose name now points at 127.0.0.1 names its own
    host, and would be of its own origin."""
    for host in (f"evil.example:{server}", f"127.0.0.1:{server + 1}", "127.0.0.1"):
        sock = socket.create_connection(("127.0.0.1", server), timeout=10)
        with pytest.raises(InvalidStatus) as refused:
            with connect(f"ws://{host}", sock=sock, subprotocols=_protocol(),
                         origin=f"http://{host}", open_timeout=10):
                pass
        assert refused.value.response.status_code == 403, host
    # The page itself is not served to it either.
    with socket.create_connection(("127.0.0.1", server), timeout=10) as sock:
        sock.sendall(f"GET / HTTP/1.1\r\nHost: evil.example:{server}\r\n\r\n".encode())
        assert sock.recv(100).startswith(b"HTTP/1.1 403")
    with socket.create_connection(("127.0.0.1", server), timeout=10) as sock:
        sock.sendall(f"GET / HTTP/1.1\r\nHost: localhost:{server}\r\n\r\n".encode())
        assert sock.recv(100).startswith(b"HTTP/1.1 200")


# -- the command: ports and bad clients ----------------------------------------------------------


def _taken(port: int) -> socket.socket | None:
    """A listening socket on 127.0.0.1:port (None when something else has it already)."""
    sock = socket.socket()
    try:
        sock.bind(("127.0.0.1", port))
    except OSError as error:
        sock.close()
        assert error.errno == errno.EADDRINUSE
        return None
    sock.listen(1)
    return sock


def test_the_last_port_taken_is_one_line_not_a_hang() -> None:
    """Regression: viser's thread went on to port 65536 (OverflowError); the command never
    printed a URL and ignored SIGTERM and SIGINT."""
    holder = _taken(65535)
    try:
        started = time.monotonic()
        done = rolecast("view", "examples/aluminium_frame.asm", "--no-browser", "--port",
                        "65535", timeout=120)
        assert done.returncode == 2, done.stderr
        assert done.stderr == ("rolecast: error: port 65535 is taken (there is no port above "
                               "65535): choose another with --port\n")
        assert time.monotonic() - started < 60  # said before any compile
    finally:
        if holder is not None:
            holder.close()


def test_a_taken_port_moves_the_view_a_little_and_says_so_and_no_further() -> None:
    from compiler.pictures.localhost import TRIES, PortError, bind

    base = free_port()
    holders = [h for h in (_taken(p) for p in range(base, base + TRIES)) if h is not None]
    try:
        with pytest.raises(PortError, match=f"ports {base} to {base + TRIES - 1} are all taken"):
            bind(base)
        holders.pop().close()
        sock = bind(base)
        assert base < sock.getsockname()[1] < base + TRIES
        sock.close()
    finally:
        for holder in holders:
            holder.close()


def _unprivileged_start() -> int:
    try:
        return int(Path("/proc/sys/net/ipv4/ip_unprivileged_port_start").read_text())
    except (OSError, ValueError):
        return 1024


def _without_root() -> list[str]:
    """A command prefix that runs it without the right to bind privileged ports: nothing for
    a normal user; for root, setpriv taking CAP_NET_BIND_SERVICE out of its bounding set."""
    if os.geteuid() != 0:
        return []
    found = shutil.which("setpriv")
    if found is None:
        pytest.skip("running as root without setpriv: every port is free to bind")
    return [found, "--bounding-set", "-net_bind_service"]


def test_a_privileged_port_says_so_instead_of_moving_to_1024() -> None:
    """Regression: `--port 80` as a normal user said "taken" and served on 1024."""
    port = 80
    if _unprivileged_start() <= port:
        pytest.skip("this machine lets every user bind port 80")
    done = subprocess.run(
        [*_without_root(), sys.executable, "-m", "compiler.cli", "view",
         "examples/aluminium_frame.asm", "--no-browser", "--port", str(port)], cwd=ROOT,
        capture_output=True, text=True, timeout=120, env=env())
    assert done.returncode == 2, done.stderr
    assert done.stderr == ("rolecast: error: port 80 is a privileged port (below 1024), which "
                           "only root may serve on: choose another with --port (the default "
                           "is 8080)\n")


def test_garbage_from_a_client_is_one_line_per_kind_never_a_traceback() -> None:
    """Regression: seven garbage frames printed seven tracebacks to the user's terminal."""
    plan = compiled("aluminium_frame")
    port = free_port()
    process = subprocess.Popen(
        [sys.executable, "-m", "compiler.cli", "view", str(plan), "--no-browser", "--port",
         str(port)], cwd=ROOT, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)
    try:
        line = process.stdout.readline() if process.stdout else ""
        assert f"http://127.0.0.1:{port}" in line, line
        from viser_state import read_scene

        selector = read_scene(port).gui_by_label("task")["uuid"]

        def update(uuid: str, updates: dict[str, Any]) -> bytes:
            return msgspec.msgpack.encode({"type": "GuiUpdateMessage", "uuid": uuid,
                                           "updates": updates})

        frames: list[bytes | str] = [
            b"garbage", b"\x00" * 40, "a text frame", msgspec.msgpack.encode([1, 2]),
            msgspec.msgpack.encode({"type": "NoSuchMessage"}),
            update("x", {"value": read_plan(plan).tasks[0].name}),
            update(selector, {"no_such_property": 1}),  # raises inside viser's message task
            update(selector, {"value": "no such task"}),  # the view's own callback
            update(selector, {"value": 12345})]
        for frame in frames * 3:
            with connect(f"ws://127.0.0.1:{port}", subprotocols=_protocol(),
                         max_size=None) as client:
                client.send(frame)
                try:
                    while True:
                        client.recv(timeout=1.0)
                except Exception:  # noqa: BLE001 - the server drops us, or goes quiet
                    pass
        assert _replay(port) > 1000  # it still serves
    finally:
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=30)
    assert process.returncode == 0, err
    assert "Traceback" not in err
    notes = [n for n in err.splitlines() if "a client's connection failed" in n]
    assert 1 <= len(notes) <= 6, err  # one per kind of failure, not one per frame
    assert len(set(notes)) == len(notes)
    assert "rolecast view: stopped" in out
