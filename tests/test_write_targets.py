"""Where `-o` points at something that is not a regular file (issue 25): the atomic writer renamed
its temporary file over any non-directory, so `compile -o /dev/null` run as root replaced the
machine's null device with a plain file. A character device or a FIFO is written in place, as
every Unix tool writes it; a symbolic link keeps being a link; a socket is refused in one line."""

from __future__ import annotations

import os
import socket
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from compiler.base.atomic import WriteError, write_text_atomic

ROOT = Path(__file__).resolve().parents[1]


def _rolecast(*args: str, tmp: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(tmp / "cache"))
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)


def _model(target: Path, tmp: Path) -> subprocess.CompletedProcess[str]:
    return _rolecast("model", "human", "--height", "1.7", "--mass", "70", "-o", str(target),
                     tmp=tmp)


@pytest.mark.skipif(os.geteuid() != 0, reason="making a device node (mknod) needs root")
def test_a_character_device_stays_a_device(tmp_path: Path) -> None:
    null = tmp_path / "null"  # a null device of the test's own: the machine's is never at risk
    os.mknod(null, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    done = _model(null, tmp_path)
    assert done.returncode == 0, done.stderr
    assert stat.S_ISCHR(os.lstat(null).st_mode)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".null.")]


def test_a_fifo_is_written_in_place_and_stays_a_fifo(tmp_path: Path) -> None:
    fifo = tmp_path / "urdf.pipe"
    os.mkfifo(fifo)
    read: list[bytes] = []
    reader = threading.Thread(target=lambda: read.append(fifo.read_bytes()), daemon=True)
    reader.start()
    done = _model(fifo, tmp_path)
    reader.join(timeout=60)
    assert done.returncode == 0, done.stderr
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert read and read[0].lstrip().startswith(b"<?xml") and b"</robot>" in read[0]


def test_the_file_a_symbolic_link_names_is_replaced_and_the_link_stays(tmp_path: Path) -> None:
    real = tmp_path / "real.txt"
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    write_text_atomic(link, "new")
    assert link.is_symlink() and real.read_text() == "new"


def test_a_socket_is_refused_in_one_line(tmp_path: Path) -> None:
    where = tmp_path / "s.sock"
    server = socket.socket(socket.AF_UNIX)
    server.bind(str(where))
    try:
        with pytest.raises(WriteError, match="it is a socket, not a file"):
            write_text_atomic(where, "x")
        done = _model(where, tmp_path)
        assert done.returncode == 1
        assert done.stderr.strip().splitlines() == [
            f"rolecast: error: cannot write {where}: it is a socket, not a file"]
        assert stat.S_ISSOCK(os.lstat(where).st_mode)
    finally:
        server.close()


@pytest.mark.skipif(os.geteuid() != 0, reason="making a device node (mknod) needs root")
def test_a_private_write_replaces_a_link_to_a_device_and_never_the_device(tmp_path: Path) -> None:
    """A cache entry is rolecast's own: a link there to a device is damage, and the link is what
    goes; the device it names stays a device (resolving the link first renamed over it)."""
    zero = tmp_path / "zero"
    os.mknod(zero, stat.S_IFCHR | 0o666, os.makedev(1, 5))
    entry = tmp_path / "entry.json"
    entry.symlink_to(zero)
    write_text_atomic(entry, "{}", private=True)
    assert stat.S_ISCHR(os.lstat(zero).st_mode)
    assert entry.is_file() and not entry.is_symlink() and entry.read_text() == "{}"
    with pytest.raises(WriteError, match="it is a device"):
        write_text_atomic(zero, "{}", private=True)
    assert stat.S_ISCHR(os.lstat(zero).st_mode)


def test_a_shift_into_a_pipe_writes_no_plot_beside_it(tmp_path: Path) -> None:
    """`shift -o /dev/null` wrote /dev/null.html beside the device; a stream gets the file only."""
    fifo = tmp_path / "shift.pipe"
    os.mkfifo(fifo)
    read: list[bytes] = []
    reader = threading.Thread(target=lambda: read.append(fifo.read_bytes()), daemon=True)
    reader.start()
    done = _rolecast("shift", "examples/aluminium_frame.asm", "--cycles", "2", "-o", str(fifo),
                     tmp=tmp_path)
    reader.join(timeout=60)
    assert done.returncode == 0, done.stderr
    assert read and b'"cycles"' in read[0]
    assert "no plot beside it" in done.stdout
    assert sorted(p.name for p in tmp_path.iterdir() if p.name != "cache") == ["shift.pipe"]


def _read_fifo(fifo: Path) -> tuple[threading.Thread, list[bytes]]:
    read: list[bytes] = []
    reader = threading.Thread(target=lambda: read.append(fifo.read_bytes()), daemon=True)
    reader.start()
    return reader, read


def test_compile_and_report_into_a_pipe(tmp_path: Path) -> None:
    """The issue's other writers: `compile -o` and `report -o` at a FIFO write into it."""
    fifo = tmp_path / "out.pipe"
    os.mkfifo(fifo)
    reader, read = _read_fifo(fifo)
    done = _rolecast("compile", "examples/aluminium_frame.asm", "-o", str(fifo), tmp=tmp_path)
    reader.join(timeout=60)
    assert done.returncode == 0, done.stderr
    assert read and b'"format": "rolecast-plan"' in read[0]
    plan = tmp_path / "frame.plan.json"
    plan.write_bytes(read[0])
    reader, read = _read_fifo(fifo)
    done = _rolecast("report", str(plan), "-o", str(fifo), tmp=tmp_path)
    reader.join(timeout=60)
    assert done.returncode == 0, done.stderr
    assert read and read[0].startswith(b"<!DOCTYPE html>")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
