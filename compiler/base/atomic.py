"""Atomic file writes: a reader sees the old file or the new one, never half of either.

A write that cannot happen (a folder that is not there or not writable, a directory where the
file should be) is the user's to fix, so it raises `WriteError`, which says which file and why in
one line; the CLI prints it as `rolecast: error: cannot write P: <reason>` and exits 1.

Only a regular file (or a name not taken yet) is replaced by a rename. A character device or a
FIFO (`-o /dev/null`, `-o /dev/stdout`, a named pipe a script reads) is written in place, as
every Unix tool writes it: renaming over it replaced the machine's null device with a plain file
when run as root. A symbolic link is followed, so the file it names is replaced and the link
stays. Anything else (a block device, a socket) is refused.
"""

from __future__ import annotations

import fcntl
import os
import re
import stat
import tempfile
from pathlib import Path


class WriteError(OSError):
    """A file that cannot be written, with the reason in words."""

    def __init__(self, path: str | os.PathLike[str], reason: str) -> None:
        super().__init__(f"cannot write {os.fspath(path)}: {reason}")
        self.path = os.fspath(path)
        self.reason = reason

    def __str__(self) -> str:
        return f"cannot write {self.path}: {self.reason}"


def _reason(error: OSError) -> str:
    return error.strerror.lower() if error.strerror else str(error)


def _kind(target: Path) -> str:
    """'new', 'file' (a regular file: replaced by a rename), 'stream' (a character device or a
    FIFO: written in place) or 'dir'; anything else is a WriteError."""
    try:
        mode = os.stat(target).st_mode  # through symbolic links: what the name stands for
    except (FileNotFoundError, NotADirectoryError):
        return "new"  # the folder's problem, which check_writable words
    except OSError as error:
        raise WriteError(target, _reason(error)) from None
    if stat.S_ISREG(mode):
        return "file"
    if stat.S_ISCHR(mode) or stat.S_ISFIFO(mode):
        return "stream"
    if stat.S_ISDIR(mode):
        return "dir"
    what = "a block device" if stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode) else (
        "not a regular file")
    raise WriteError(target, f"it is {what}, not a file")


def is_stream(path: str | os.PathLike[str]) -> bool:
    """A character device or a FIFO: written in place, and nothing is written beside it."""
    try:
        return _kind(Path(path)) == "stream"
    except WriteError:
        return False


def check_writable(path: str | os.PathLike[str]) -> None:
    """Raise WriteError when `path` cannot be a file we create or replace (checked up front, so
    that a long compile does not end in an error it could have given at once)."""
    target = Path(path)
    kind = _kind(target)
    if kind == "dir":
        raise WriteError(path, "it is a directory")
    if kind == "stream":
        return
    parent = target.parent
    if not parent.exists():
        raise WriteError(path, f"no such directory: {parent}")
    if not parent.is_dir():
        raise WriteError(path, f"{parent} is not a directory")


def _remove_strays(target: Path) -> None:
    """Delete the temporary files of earlier writes of `target` that died before their rename.

    A write holds a lock on its temporary file until the rename, so a file that can be locked
    was left by a process that is gone (killed mid-write); one being written is left alone.
    """
    pattern = re.compile(rf"\.{re.escape(target.name)}\.[a-z0-9_]{{8}}\.tmp")
    try:
        names = os.listdir(target.parent)
    except OSError:
        return
    for name in names:
        if not pattern.fullmatch(name):
            continue
        stray = target.parent / name
        try:
            fd = os.open(stray, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
        except OSError:
            continue
        try:
            if stat.S_ISREG(os.fstat(fd).st_mode):
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                os.unlink(stray)
        except OSError:
            pass  # locked by a live write, or gone already
        finally:
            os.close(fd)


def _locked_temporary(target: Path) -> tuple[int, str]:
    """A new temporary file beside `target`, locked for the life of this write."""
    while True:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        fcntl.flock(fd, fcntl.LOCK_EX)
        try:
            if os.stat(tmp).st_ino == os.fstat(fd).st_ino:
                return fd, tmp
        except FileNotFoundError:
            pass  # removed as a stray by another write before the lock was taken: again
        os.close(fd)


def _never_over_a_device(target: Path) -> None:
    """The last check before the rename: whatever the name is now (not what it links to), it is
    not a device node, which a rename would replace with a plain file."""
    try:
        mode = os.lstat(target).st_mode
    except FileNotFoundError:
        return
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        raise WriteError(target, "it is a device, which is never replaced by a file")


def _write_stream(target: Path, data: bytes) -> None:
    """A character device or a FIFO: written in place, never created or renamed over."""
    try:
        fd = os.open(target, os.O_WRONLY | os.O_NOCTTY)
    except OSError as error:
        raise WriteError(target, _reason(error)) from None
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
    except OSError as error:
        raise WriteError(target, _reason(error)) from None
    finally:
        os.close(fd)


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes, *,
                       private: bool = False) -> None:
    """Write to a temporary file beside `path`, fsync it, then rename it over `path`; the
    temporary files a killed earlier write of `path` left behind are removed first. A device or
    a FIFO is written in place (see the module's docstring), unless the file is `private`:
    rolecast's own (a cache entry), where anything but a regular file is damage, replaced."""
    target = Path(path)
    check_writable(target)
    if not private and _kind(target) == "stream":
        _write_stream(target, data)
        return
    if not private and target.is_symlink():
        target = target.resolve()  # the link stays; the file it names is replaced
    _remove_strays(target)
    try:
        fd, tmp = _locked_temporary(target)
    except OSError as error:
        raise WriteError(path, _reason(error)) from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
            _never_over_a_device(target)
            os.replace(tmp, target)  # while still locked: no other write takes it for a stray
    except BaseException as error:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(error, OSError):
            raise WriteError(path, _reason(error)) from None
        raise
    fsync_directory(target.parent)


def fsync_directory(directory: Path) -> None:
    """Make a new or renamed file's directory entry durable too (a no-op where that is not
    possible)."""
    try:
        dir_fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(dir_fd)
    except OSError:
        pass
    finally:
        os.close(dir_fd)


def write_text_atomic(path: str | os.PathLike[str], text: str, *, private: bool = False) -> None:
    write_bytes_atomic(path, text.encode("utf-8"), private=private)
