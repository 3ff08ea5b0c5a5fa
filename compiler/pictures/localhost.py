"""The view's server: on 127.0.0.1 only, for this machine's own pages only, quiet about bad
clients.

Three things viser's server does not do, and a scene of someone's cell needs:

- **Its port, chosen here.** viser binds `port`, and while it is taken `port + 1`, and so on,
  past 65535 (OverflowError in its thread, and the command waits for it forever) and as if a
  privileged port were merely taken. Here the socket is bound first, in the command's own
  thread: the port asked for or one of the next few, never past 65535; a privileged port says
  that it is one; none free says so. viser then serves on that very socket (no window for
  another process to take the port between the two).
- **Only this machine's pages.** A browser lets any web page open a websocket to
  `ws://127.0.0.1:PORT`, and viser answers it with the whole scene and takes its GUI updates.
  Every request must name the server as its `Host` (`127.0.0.1:PORT` or `localhost:PORT`: a
  page of `evil.example` rebound to 127.0.0.1 by DNS names `evil.example`), and a websocket
  handshake that carries an `Origin` must come from the served page itself
  (`http://127.0.0.1:PORT` or `http://localhost:PORT`); anything else gets 403. A client that
  sends no Origin is not a web page (a browser always sends one), and a local program could
  forge any header anyway.
- **One line for a bad client.** A client that sends frames viser cannot decode raised a
  traceback per frame in the terminal; here each kind of failure is one line, once.

viser takes no socket and no handshake hook, so both are handed to the one call it makes to
`websockets.asyncio.server.serve`, replaced for the few milliseconds `ViserServer()` takes to
start (its thread makes that call before the constructor returns) and put back at once.
`tests/test_view_server.py` holds viser to it with a real client.
"""

from __future__ import annotations

import contextlib
import errno
import http
import logging
import socket
import sys
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any

from compiler.base.text import shown

if TYPE_CHECKING:
    import viser

HOST = "127.0.0.1"
TRIES = 10
"""How many ports from the one asked for are tried: a taken port moves the view a little, not
to a port nobody would guess."""
START_S = 60.0
"""s viser is given to start serving on a bound socket (it takes about 0.1 s)."""
PRIVILEGED = 1024
"""Below this, binding a port takes root on most systems
(/proc/sys/net/ipv4/ip_unprivileged_port_start)."""


class PortError(Exception):
    """No port to serve on, in one line."""


def bind(port: int) -> socket.socket:
    """A listening TCP socket on 127.0.0.1: `port`, or the first free one of the next
    `TRIES - 1`, never past 65535."""
    last = min(port + TRIES - 1, 65535)
    for candidate in range(port, last + 1):
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as asyncio's own servers
        try:
            sock.bind((HOST, candidate))
            sock.listen(100)
        except OSError as error:
            sock.close()
            if error.errno == errno.EADDRINUSE:
                continue
            if error.errno in (errno.EACCES, errno.EPERM):
                why = (f"port {candidate} is a privileged port (below {PRIVILEGED}), which "
                       "only root may serve on" if candidate < PRIVILEGED
                       else f"permission denied for port {candidate}")
                raise PortError(f"{why}: choose another with --port (the default is "
                                "8080)") from None
            raise PortError(f"cannot serve on {HOST}:{candidate}: "
                            f"{(error.strerror or str(error)).lower()}") from None
        return sock
    span = f"port {port} is taken" if last == port else f"ports {port} to {last} are all taken"
    beyond = " (there is no port above 65535)" if port + TRIES - 1 > 65535 else ""
    raise PortError(f"{span}{beyond}: choose another with --port")


def allowed(port: int) -> tuple[set[str], list[str]]:
    """(the Host headers, the Origin headers) of this machine's own page at `port`."""
    names = ("127.0.0.1", "localhost")
    return {f"{n}:{port}" for n in names}, [f"http://{n}:{port}" for n in names]


def _host_check(hosts: set[str], inner: Callable[..., Any] | None) -> Callable[..., Any]:
    """websockets' `process_request`: 403 for a request not addressed to the server by its
    own name, else viser's own (which serves the page's files)."""

    def process_request(connection: Any, request: Any) -> Any:
        named = request.headers.get_all("Host")
        if len(named) != 1 or named[0] not in hosts:
            return connection.respond(http.HTTPStatus.FORBIDDEN,
                                      "rolecast view serves this machine's own pages only\n")
        return inner(connection, request) if inner is not None else None

    return process_request


@contextlib.contextmanager
def _serving_on(sock: socket.socket) -> Iterator[None]:
    """While viser starts: its call to websockets' `serve` serves on `sock`, with the Host and
    Origin checks."""
    import websockets.asyncio.server as server_module

    original = server_module.serve
    port = sock.getsockname()[1]
    hosts, origins = allowed(port)

    def serve(handler: Any, host: Any = None, at: Any = None, **options: Any) -> Any:
        options["process_request"] = _host_check(hosts, options.get("process_request"))
        options["origins"] = [None, *origins]
        return original(handler, sock=sock, **options)

    server_module.serve = serve  # type: ignore[assignment,misc]
    try:
        yield
    finally:
        server_module.serve = original  # type: ignore[misc]


class _OneLine(logging.Handler):
    """Each kind of failure of a client's connection, in one line, the first time only."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.seen: set[str] = set()

    def emit(self, record: logging.LogRecord) -> None:
        error = record.exc_info[1] if record.exc_info else None
        # The first line says what failed ("connection handler failed", asyncio's "Task
        # exception was never retrieved"); the rest names one task or connection of many.
        what = record.getMessage().split("\n", 1)[0]
        kind = f"{what}/{type(error).__name__}"
        if kind in self.seen:
            return
        self.seen.add(kind)
        why = f": {type(error).__name__}: {error}" if error is not None else ""
        text = shown(" ".join(f"{what}{why}".split())[:200])
        print(f"rolecast view: note: a client's connection failed ({text}); further failures "
              "of this kind are not shown", file=sys.stderr, flush=True)


def quiet_bad_clients() -> None:
    """websockets' and asyncio's loggers (a connection's handler that failed, a message task
    that raised) print one line per kind of failure instead of a traceback each."""
    handler = _OneLine()
    for name in ("websockets", "asyncio"):
        logger = logging.getLogger(name)
        logger.handlers = [handler]
        logger.propagate = False


def start_viser(sock: socket.socket) -> viser.ViserServer:
    """A viser server on the socket `bind` gave, for this machine's own pages only.

    viser's constructor waits, with no timeout, for its thread to say it serves; a thread that
    died first (as on port 65536) left the command waiting for good, deaf to Ctrl-C. So it is
    built in a thread of its own and waited for at most `START_S`: PortError past that."""
    import io
    import threading

    import viser

    quiet_bad_clients()
    built: list[viser.ViserServer] = []
    failed: list[BaseException] = []

    def build() -> None:
        try:
            built.append(viser.ViserServer(host=HOST, port=sock.getsockname()[1],
                                           verbose=False))
        except BaseException as error:  # noqa: BLE001 - handed to the command's thread
            failed.append(error)

    with _serving_on(sock), contextlib.redirect_stdout(io.StringIO()):  # viser's banner
        builder = threading.Thread(target=build, name="rolecast-view-start", daemon=True)
        builder.start()
        builder.join(START_S)
    if failed:
        raise failed[0]
    if not built:
        port = sock.getsockname()[1]
        sock.close()
        raise PortError(f"the view's server did not start on {HOST}:{port} within "
                        f"{START_S:g} s")
    return built[0]
