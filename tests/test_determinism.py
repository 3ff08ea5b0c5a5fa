"""The same spec gives the same plan bytes, cold or warm, with one worker or two (apart from the
documented timing field, `solver.wall_s`), and a write killed half-way leaves nothing behind for
long: the next write of that file removes its temporary files."""

from __future__ import annotations

import fcntl
import os
import re
import subprocess
import sys
from pathlib import Path

from compiler.base.atomic import write_text_atomic

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "aluminium_frame.asm"
TIMING = re.compile(rb'\n *"wall_s": [^\n]*\n')
"""The one field of a plan that measures the run rather than answers the spec (plan.md)."""


def compile_bytes(out: Path, cache: Path, workers: int) -> bytes:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(cache))
    result = subprocess.run([sys.executable, "-m", "compiler.cli", "compile", str(EXAMPLE), "-o",
                             str(out), "--workers", str(workers)], cwd=ROOT, env=env,
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    return TIMING.sub(b"\n", out.read_bytes())


def test_the_plan_is_the_same_bytes_cold_or_warm_with_one_worker_or_two(tmp_path: Path) -> None:
    """Before: a warm cache ordered `reach.q`'s joints as the cache's sorted JSON did, a cold one
    as the model does (hundreds of lines differed; the values were equal)."""
    cold_one = compile_bytes(tmp_path / "a.plan.json", tmp_path / "cache1", workers=1)
    cold_two = compile_bytes(tmp_path / "b.plan.json", tmp_path / "cache2", workers=2)
    warm_two = compile_bytes(tmp_path / "c.plan.json", tmp_path / "cache2", workers=2)
    warm_one = compile_bytes(tmp_path / "d.plan.json", tmp_path / "cache1", workers=1)
    assert b'"q": {' in cold_one
    assert cold_one == cold_two == warm_two == warm_one


def test_a_killed_writes_temporary_file_is_removed_by_the_next_write(tmp_path: Path) -> None:
    target = tmp_path / "frame.plan.json"
    stray = tmp_path / ".frame.plan.json.k1ll3d_x.tmp"  # what a write killed before its rename
    stray.write_text('{"half": ')
    other = tmp_path / ".other.plan.json.abcdefgh.tmp"  # another file's: not this write's
    other.write_text("x")
    write_text_atomic(target, "{}\n")
    assert target.read_text() == "{}\n"
    assert not stray.exists()
    assert other.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [other.name, target.name]


def test_a_temporary_file_being_written_is_left_alone(tmp_path: Path) -> None:
    """Another process's write in progress holds a lock on its temporary file: not a stray."""
    target = tmp_path / "frame.plan.json"
    live = tmp_path / ".frame.plan.json.w0rking_.tmp"
    live.write_text("in progress")
    with open(live, "rb") as handle:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        write_text_atomic(target, "{}\n")
        assert live.exists()
    write_text_atomic(target, "{}\n")
    assert not live.exists()
