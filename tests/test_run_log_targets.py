"""Where a script puts a run's log (issue 22): `run --headless` could not be repeated (the log
exists: exit 1), `--log /dev/null` was refused, and `--log -` made a file named `-`. Now `--log -`
keeps no log, a device or a pipe gets the log as a stream, and `--overwrite` starts a new run in
place of the log that is there."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from exec_fixtures import frame_plan

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture()
def plan(tmp_path: Path) -> Path:
    path = tmp_path / "frame.plan.json"
    path.write_text(json.dumps(frame_plan()))
    return path


def _run(plan: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(plan.parent / "cache"))
    return subprocess.run([sys.executable, "-m", "compiler.cli", "run", str(plan), *args],
                          cwd=plan.parent, env=env, capture_output=True, text=True, timeout=120,
                          stdin=subprocess.DEVNULL)


def _events(text: str) -> list[dict[str, object]]:
    """The log's events in a headless run's output (without what the stream adds to them)."""
    return [{k: v for k, v in json.loads(line).items() if k not in ("agents", "V")}
            for line in text.splitlines() if line.startswith("{")]


def test_a_repeated_headless_run_says_how_and_overwrite_starts_again(plan: Path) -> None:
    first = _run(plan, "--headless", "--seed", "1")
    assert first.returncode == 0, first.stderr
    log = plan.with_name("frame.plan.log")
    again = _run(plan, "--headless", "--seed", "2")
    assert again.returncode == 1
    assert "--overwrite to start a new one in its place" in again.stderr
    replaced = _run(plan, "--headless", "--seed", "2", "--overwrite")
    assert replaced.returncode == 0, replaced.stderr
    lines = log.read_text().splitlines()
    assert json.loads(lines[0])["seed"] == 2
    assert [json.loads(x) for x in lines[1:]] == _events(replaced.stdout)
    both = _run(plan, "--headless", "--resume", "--overwrite")
    assert both.returncode == 2 and "give one of them" in both.stderr  # wrong use: exit 2


def test_log_dash_keeps_no_log(plan: Path) -> None:
    done = _run(plan, "--headless", "--log", "-")
    assert done.returncode == 0, done.stderr
    assert _events(done.stdout)[-1]["type"] == "end"
    assert "no log" in done.stderr
    assert not (plan.parent / "-").exists() and not plan.with_name("frame.plan.log").exists()
    resumed = _run(plan, "--headless", "--log", "-", "--resume")
    assert resumed.returncode == 1 and "--log - keeps none" in resumed.stderr
    dashboard = _run(plan, "--log", "-")
    assert dashboard.returncode == 2 and "only a headless run" in dashboard.stderr


def test_a_device_gets_the_log_as_a_stream_and_stays_a_device(plan: Path) -> None:
    done = _run(plan, "--headless", "--log", os.devnull)
    assert done.returncode == 0, done.stderr
    assert stat.S_ISCHR(os.stat(os.devnull).st_mode)
    again = _run(plan, "--headless", "--log", os.devnull)
    assert again.returncode == 0, again.stderr
    resumed = _run(plan, "--headless", "--log", os.devnull, "--resume")
    assert resumed.returncode == 1 and "no run in it to resume" in resumed.stderr


def test_a_pipe_reads_the_whole_log(plan: Path) -> None:
    fifo = plan.with_name("log.pipe")
    os.mkfifo(fifo)
    read: list[str] = []
    reader = threading.Thread(target=lambda: read.append(fifo.read_text()), daemon=True)
    reader.start()
    done = _run(plan, "--headless", "--log", str(fifo))
    reader.join(timeout=60)
    assert done.returncode == 0, done.stderr
    lines = read[0].splitlines()
    assert json.loads(lines[0])["format"] == "rolecast-run-log"
    assert [json.loads(x) for x in lines[1:]] == _events(done.stdout)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
