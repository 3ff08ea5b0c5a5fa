"""One writer at a time for a file that several rolecast runs may build at once (a map's store).

Two `rolecast map` runs into one store both found it absent, both laid it out under a temporary
name and both renamed it into place: the second rename failed (ENOTEMPTY, an internal error)
and left its temporary folder behind. So a build holds an exclusive lock for its store's whole
life: `flock` on a lock file beside it, which the kernel releases when the process ends however
it ends (a killed build never leaves a store locked). A second run waits for the first, saying
so in one line, and then finds the store built.

The lock file is removed when the lock is let go, so no run leaves one behind; a run that was
waiting on the removed file sees that the name no longer holds the file it locked and locks
the new one instead.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import stat
from collections.abc import Callable, Iterator
from pathlib import Path

from compiler.base.atomic import WriteError


class LockError(WriteError):
    """A store whose lock file cannot be made or used (a folder not writable, something else
    at the lock's name): the store cannot be written, in words."""


def lock_path(target: str | os.PathLike[str]) -> Path:
    """The lock file of `target`: a hidden file beside it."""
    path = Path(target)
    return path.with_name(f".{path.name}.lock")


def _open(path: Path, target: str | os.PathLike[str]) -> int:
    flags = os.O_RDWR | os.O_CREAT | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0) \
        | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags, 0o600)
    except OSError as error:
        reason = f"its lock file {path.name} is a symbolic link" if error.errno == errno.ELOOP \
            else (error.strerror or str(error)).lower()
        raise LockError(target, reason) from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise LockError(target, f"its lock file {path.name} is not a regular file")
    return fd


def _holder(fd: int) -> str:
    with contextlib.suppress(OSError, ValueError):
        text = os.pread(fd, 32, 0).decode("ascii").strip()
        if text.isdigit():
            return f"process {int(text)}"
    return "another process"


def _same_file(fd: int, path: Path) -> bool:
    try:
        now = os.stat(path, follow_symlinks=False)
    except OSError:
        return False
    held = os.fstat(fd)
    return (now.st_dev, now.st_ino) == (held.st_dev, held.st_ino)


@contextlib.contextmanager
def exclusive(target: str | os.PathLike[str],
              waiting: Callable[[str], None] | None = None) -> Iterator[None]:
    """Hold the lock of `target` for the body. When another process holds it, `waiting` is
    told who (once) and the call blocks until the lock is free."""
    path = lock_path(target)
    told = False
    while True:
        fd = _open(path, target)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if waiting is not None and not told:
                told = True
                waiting(_holder(fd))
            try:
                fcntl.flock(fd, fcntl.LOCK_EX)
            except BaseException:
                os.close(fd)
                raise
        if _same_file(fd, path):
            break
        os.close(fd)  # its holder removed it as it let go: lock the file there now
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)
        os.close(fd)
