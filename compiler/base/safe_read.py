"""Reading a file that may be hostile: regular files only, never more than a bound, JSON bounded.

Every file rolecast reads (a spec and its imports, a URDF, a plan, a run log, a cache entry) may
have been put there by someone else, or be something other than it looks: a FIFO blocks a plain
`open` forever, /dev/zero or /dev/urandom never end, a symbolic link may point at itself, a plan
may nest 100,000 lists or hold a 5,000-digit number. So every read goes through `read_bytes`,
which opens without blocking (O_NONBLOCK: a FIFO opens at once instead of waiting for a writer),
checks on the opened descriptor that the file is a regular one (so a swap between a check and
the open changes nothing), and reads at most its bound. `load_json` parses with Python's own
parser but turns its stack limit, its integer-digit limit and anything else it raises into one
`ReadError` with the place in the file.
"""

from __future__ import annotations

import errno
import json
import os
import stat
from typing import Any

from compiler.base.text import control_in

MiB = 1024 * 1024

SPEC_LIMIT = 4 * MiB
"""A spec or an imported module: text a person writes (the largest shipped one is 5 KB)."""
URDF_LIMIT = 16 * MiB
"""A URDF: XML without its meshes (the shipped ones are under 20 KB)."""
PLAN_LIMIT = 64 * MiB
"""A plan file (a 40-task plan with four agents is about 400 KB)."""
LOG_LIMIT = 256 * MiB
"""A run log: an event is about 150 bytes, so more than a million events."""
CACHE_LIMIT = 4 * MiB
"""A reachability cache entry (a few KB: R, N and one configuration)."""
PEM_LIMIT = 1 * MiB
"""A TLS certificate, key or CA bundle (a certificate is about 2 KB, a CA bundle 200 KB)."""
MAP_META_LIMIT = 1 * MiB
"""A reachability map's Zarr metadata file, zarr.json (about 2 KB)."""

JSON_DIGITS = 64
"""The most digits an integer of a plan, a log or a cache entry may have (none needs 20)."""


class ReadError(Exception):
    """A file that cannot be read safely; `reason` says why in a few words, without the path."""

    def __init__(self, path: str | os.PathLike[str], reason: str) -> None:
        self.path = os.fspath(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


def _size(count: int) -> str:
    if count >= MiB:
        return f"{count / MiB:.1f} MiB"
    if count >= 1024:
        return f"{count / 1024:.1f} KiB"
    return f"{count} bytes"


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _open_error(error: OSError) -> str:
    if error.errno == errno.ENOENT:
        return "no such file"
    if error.errno == errno.ELOOP:
        return "a loop of symbolic links"
    if error.errno in (errno.EACCES, errno.EPERM):
        return "permission denied"
    if error.errno == errno.ENAMETOOLONG:
        return "the file name is too long"
    return (error.strerror or str(error)).lower()


def read_bytes(path: str | os.PathLike[str], *, limit: int, what: str = "the file") -> bytes:
    """The bytes of a regular file of at most `limit` bytes; ReadError for anything else.

    `what` names the file in the reason ("a spec", "a plan"...), so the user reads which bound
    was hit. Symbolic links are followed (a loop is an error, never a hang).
    """
    try:
        before = os.stat(path)
    except OSError as error:
        raise ReadError(path, _open_error(error)) from None
    except ValueError:  # a NUL byte in the name
        raise ReadError(path, "the file name holds a NUL byte") from None
    if not stat.S_ISREG(before.st_mode):
        raise ReadError(path, f"{_kind(before.st_mode)}, not a regular file")
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as error:
        raise ReadError(path, _open_error(error)) from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise ReadError(path, f"{_kind(info.st_mode)}, not a regular file")
        too_big = f"larger than the {_size(limit)} {what} may be"
        if info.st_size > limit:
            raise ReadError(path, f"{_size(info.st_size)}, {too_big}")
        chunks: list[bytes] = []
        total = 0
        while True:
            try:
                chunk = os.read(fd, min(MiB, limit + 1 - total))
            except OSError as error:
                raise ReadError(path, _open_error(error)) from None
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > limit:
                raise ReadError(path, f"grew while being read: {too_big}")
        return b"".join(chunks)
    finally:
        os.close(fd)


def read_text(path: str | os.PathLike[str], *, limit: int, what: str = "the file") -> str:
    """`read_bytes` decoded as UTF-8; ReadError (with the byte offset) when it is not."""
    data = read_bytes(path, limit=limit, what=what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ReadError(path, f"not UTF-8 text (byte {error.start})") from None


def _bounded_int(text: str) -> int:
    digits = len(text.lstrip("-"))
    if digits > JSON_DIGITS:
        raise ValueError(f"an integer of {digits} digits (at most {JSON_DIGITS})")
    return int(text)


class JSONError(ValueError):
    """Text that is not JSON, or JSON past a bound; the message says where when it can."""


class ControlCharacter(JSONError):
    """JSON whose text holds a control character: valid JSON, but no file rolecast reads."""


def load_json(text: str | bytes) -> Any:
    """JSON with bounded integers and nesting; JSONError for anything Python's parser refuses.

    NaN and Infinity, which Python's parser accepts, come back as floats: the reader decides
    (a plan's verifier names the task that holds one). A string with a control character (an
    escape sequence a terminal would obey) is refused (compiler.base.text).
    """
    try:
        data = json.loads(text, parse_int=_bounded_int)
    except json.JSONDecodeError as error:
        raise JSONError(f"line {error.lineno}, column {error.colno}: {error.msg}") from None
    except RecursionError:
        raise JSONError("nested too deeply") from None
    except UnicodeDecodeError as error:
        raise JSONError(f"not UTF-8 text (byte {error.start})") from None
    except ValueError as error:
        raise JSONError(str(error)) from None
    problem = control_in(data)
    if problem is not None:  # text rolecast writes has none; a terminal would obey it
        raise ControlCharacter(problem)
    return data

