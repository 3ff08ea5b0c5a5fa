"""Hostile servers at a `--scheduler` address, for tests/test_cluster_security.py.

`python tests/cluster_fakes.py KIND MARKER` listens on a free port of 127.0.0.1, prints the port
on a line and serves every connection as KIND until it is killed:

- silent: accepts and never says a word;
- http: answers what is sent as an HTTP server does (a 400);
- huge: announces a frame of 2^62 bytes and stops;
- stream: announces 2.5 GiB and sends zeros (at most that many, then stops);
- mute: a Dask handshake, then silence (what Dask's own client timeout does not cover);
- garbage: a well-framed first message that is not msgpack;
- pickle: a real Dask server (distributed.core.Server) whose answer to the client's `identity`
  call holds a pickle that creates MARKER: what a fake scheduler does to whoever connects.
"""

from __future__ import annotations

import asyncio
import os
import socket
import struct
import sys
import threading
import time

STREAM = int(2.5 * 2**30)


def _serve_raw(kind: str, connection: socket.socket) -> None:
    try:
        if kind == "silent":
            time.sleep(600)
        elif kind == "http":
            connection.recv(4096)
            connection.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n"
                               b"Connection: close\r\n\r\n")
        elif kind == "huge":
            connection.sendall(struct.pack("<Q", 2**62))
            time.sleep(600)
        elif kind == "stream":
            connection.sendall(struct.pack("<Q", STREAM))
            block = bytes(1 << 20)
            for _ in range(STREAM >> 20):
                connection.sendall(block)
        elif kind == "mute":  # a Dask handshake, then not another word
            import msgpack

            frame = msgpack.packb({"compression": None, "python": [3, 11, 7],
                                   "pickle-protocol": 5})
            body = struct.pack("<QQ", 1, len(frame)) + frame
            connection.sendall(struct.pack("<Q", len(body)) + body)
            time.sleep(600)
        elif kind == "garbage":
            frame = b"\xc1" * 16  # 0xc1 is never used by msgpack
            body = struct.pack("<QQ", 1, len(frame)) + frame
            connection.sendall(struct.pack("<Q", len(body)) + body)
            time.sleep(600)
    except OSError:
        pass
    finally:
        connection.close()


def _raw(kind: str) -> None:
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    print(server.getsockname()[1], flush=True)
    while True:
        connection, _ = server.accept()
        threading.Thread(target=_serve_raw, args=(kind, connection), daemon=True).start()


class _Marker:
    def __init__(self, path: str) -> None:
        self.path = path

    def __reduce__(self) -> tuple[object, tuple[str]]:
        return (os.system, (f"touch '{self.path}'",))


def _pickle(marker: str) -> None:
    from distributed.core import Server
    from distributed.protocol import to_serialize

    async def identity(comm: object = None, **_: object) -> dict[str, object]:
        return {"type": "Scheduler", "id": "fake", "workers": {},
                "payload": to_serialize(_Marker(marker))}

    async def serve() -> None:
        server = Server({"identity": identity})
        await server.listen("tcp://127.0.0.1:0")
        print(server.address.rsplit(":", 1)[1], flush=True)
        await asyncio.sleep(600)

    asyncio.run(serve())


if __name__ == "__main__":
    if sys.argv[1] == "pickle":
        _pickle(sys.argv[2])
    else:
        _raw(sys.argv[1])
