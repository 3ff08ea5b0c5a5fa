"""Asking an address whether a Dask scheduler answers there, before Dask's client is let near it.

Dask's client connects with a timeout, but only up to the TCP (and TLS) connection: it then waits
for the scheduler's first message, the handshake, without one, and reads a frame of whatever
length the other end announces. A silent server hangs it for good, an HTTP server's answer reads
as a frame length of 5e18 bytes (an internal error), and a server announcing 2.5 GiB gets them
held in memory. So rolecast first opens a connection of its own (TLS with the same certificates
where the address is tls://) and reads that first message itself, within a deadline and a size
bound, and parses it with msgpack only (nothing in it is unpickled): anything but a Dask
scheduler's handshake is refused in one line, in seconds.

Dask's wire format (distributed.comm.tcp): a message is an 8-byte length L, then L bytes: an 8-byte
frame count n, n 8-byte frame lengths, then the frames; the handshake is one msgpack frame, a map
holding the scheduler's Python version and pickle protocol. A real scheduler sends it as soon as
a connection is made, and reads the client's; the probe sends its own first, as Dask's client
does, reads the scheduler's, and closes.
"""

from __future__ import annotations

import socket
import ssl
import struct
import sys
import time
from typing import Any

HANDSHAKE_LIMIT = 64 * 1024
"""The largest first message taken from a scheduler: a real handshake is about 60 bytes."""
FRAMES_LIMIT = 16
"""The most frames of that message (a real handshake has one)."""

_UINT64 = struct.Struct("<Q")
_PICKLE_PROTOCOL = 5


class ProbeError(Exception):
    """What answered at the address, in words: not a Dask scheduler, or nothing in time."""


def _recv_exactly(sock: socket.socket, count: int, deadline: float) -> bytes:
    parts: list[bytes] = []
    got = 0
    while got < count:
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError
        sock.settimeout(left)
        part = sock.recv(min(count - got, 65536))
        if not part:
            raise ProbeError("it closed the connection before a Dask handshake"
                             + (f" (after {got} bytes)" if got else ""))
        parts.append(part)
        got += len(part)
    return b"".join(parts)


def _preview(data: bytes) -> str:
    text = data.split(b"\r\n", 1)[0][:40]
    if text and all(32 <= b < 127 for b in text):
        return f" (it began {text.decode('ascii')!r})"
    return ""


def read_handshake(sock: socket.socket, deadline: float) -> dict[str, Any]:
    """The scheduler's handshake read off `sock`, bounded in time and size; ProbeError else."""
    import msgpack

    head = _recv_exactly(sock, 8, deadline)
    (length,) = _UINT64.unpack(head)
    if length > HANDSHAKE_LIMIT:
        raise ProbeError(f"its first message announces {length:,} bytes, not the few bytes of a "
                         f"Dask handshake{_preview(head)}")
    body = _recv_exactly(sock, length, deadline)
    try:
        (count,) = _UINT64.unpack_from(body, 0)
        if not 1 <= count <= FRAMES_LIMIT:
            raise ValueError(f"{count} frames")
        sizes = struct.unpack_from(f"<{count}Q", body, 8)
        start = 8 + 8 * count
        if start + sum(sizes) != len(body):
            raise ValueError("frame lengths that do not add up")
        message = msgpack.unpackb(body[start:start + sizes[0]], raw=False,
                                  strict_map_key=False, use_list=True)
    except (ValueError, TypeError, struct.error, msgpack.UnpackException) as error:
        raise ProbeError(f"its first message is not a Dask handshake ({error})") from None
    if not isinstance(message, dict) or not {"python", "pickle-protocol"} <= set(message):
        raise ProbeError("its first message is not a Dask handshake (no Python version and "
                         "pickle protocol in it)")
    return message


def _handshake_bytes() -> bytes:
    """The client's own handshake, framed as Dask frames it (no compression offered)."""
    import msgpack

    frame = msgpack.packb({"compression": None, "python": list(sys.version_info[:3]),
                           "pickle-protocol": _PICKLE_PROTOCOL})
    body = _UINT64.pack(1) + _UINT64.pack(len(frame)) + frame
    return _UINT64.pack(len(body)) + body


def probe(host: str, port: int, context: ssl.SSLContext | None, timeout: float) -> None:
    """Connect to host:port (through TLS with `context` if given) and read the first message
    within `timeout` seconds in all; ProbeError saying what answered instead of a scheduler."""
    deadline = time.monotonic() + timeout
    try:
        raw = socket.create_connection((host, port), timeout=timeout)
    except TimeoutError:
        raise ProbeError(f"no connection within {timeout:g} s") from None
    except OSError as error:
        raise ProbeError((error.strerror or str(error)).lower()) from None
    sock: socket.socket = raw
    try:
        if context is not None:
            raw.settimeout(max(deadline - time.monotonic(), 0.001))
            try:
                sock = context.wrap_socket(raw, server_side=False)
            except ssl.SSLCertVerificationError as error:
                raise ProbeError("its TLS certificate is not one the given CA signed "
                                 f"({error.verify_message})") from None
            except ssl.SSLError as error:
                raise ProbeError(f"the TLS handshake failed ({error.reason or error}): is it a "
                                 "TLS scheduler, and does it accept the given certificate?")\
                    from None
        # Written first, as Dask's client does (both ends write, then read): a server that
        # waits for a request (HTTP) then answers it, and the answer is named.
        sock.settimeout(max(deadline - time.monotonic(), 0.001))
        sock.sendall(_handshake_bytes())
        read_handshake(sock, deadline)
    except TimeoutError:
        raise ProbeError(f"nothing answered as a Dask scheduler within {timeout:g} s (a silent "
                         "server, or not a Dask scheduler)") from None
    except ssl.SSLError as error:
        raise ProbeError(f"the TLS connection failed ({error.reason or error})") from None
    except ConnectionError as error:
        raise ProbeError((error.strerror or str(error)).lower()) from None
    finally:
        sock.close()
