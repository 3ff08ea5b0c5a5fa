"""No reachability worker outlives rolecast (issue 25): SIGKILL or SIGTERM of `compile` while
its process pool ran left the pool's idle workers alive for good, adopted by init."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_the_pool_dies_with_the_compile(tmp_path: Path, how: signal.Signals) -> None:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(tmp_path / "cache"))
    compile_ = subprocess.Popen(
        [sys.executable, "-m", "compiler.cli", "compile", "--no-cache",
         str(ROOT / "examples" / "control_box.asm"), "-o", str(tmp_path / "p.plan.json")],
        cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    parent = psutil.Process(compile_.pid)
    workers: list[psutil.Process] = []
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and compile_.poll() is None:
        workers = [c for c in parent.children(recursive=True) if c.is_running()]
        if len(workers) >= 2:
            break
        time.sleep(0.05)
    if len(workers) < 2:
        compile_.kill()
        pytest.skip("the compile ended before its pool started (a machine with one core)")
    time.sleep(0.5)  # the workers are busy with their first jobs
    os.kill(compile_.pid, how)
    compile_.wait(timeout=30)
    gone, alive = psutil.wait_procs(workers, timeout=10)
    for process in alive:
        process.kill()
    assert not alive, f"{len(alive)} pool worker(s) outlived rolecast"
