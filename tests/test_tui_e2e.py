"""`rolecast run` in a real terminal (tmux): keys sent with send-keys, screens read by capture-pane.

Each test runs its own tmux server on a private socket, so nothing here touches another tmux.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from exec_fixtures import frame_plan, write

ROOT = Path(__file__).resolve().parent.parent
TMUX = shutil.which("tmux")
pytestmark = pytest.mark.skipif(TMUX is None, reason="tmux is not installed (apt-get install "
                                "-y tmux): the end-to-end dashboard test needs a terminal")


def _command() -> list[str]:
    """`rolecast run` once the CLI has it; until then the same function through `python -m tui`."""
    rolecast = Path(sys.executable).with_name("rolecast")
    if rolecast.exists():
        probe = subprocess.run([str(rolecast), "run", "--help"], capture_output=True, timeout=60)
        if probe.returncode == 0:
            return [str(rolecast), "run"]
    return [sys.executable, "-m", "tui"]


class Terminal:
    def __init__(self, socket: str, cwd: Path) -> None:
        self.socket = socket
        self.cwd = cwd

    def tmux(self, *args: str) -> str:
        assert TMUX is not None
        out = subprocess.run([TMUX, "-L", self.socket, *args], capture_output=True, text=True,
                             timeout=30)
        return out.stdout

    def start(self, args: list[str], name: str = "run") -> None:
        line = " ".join(_command() + args)
        script = f"cd {self.cwd} && {line}; echo EXIT=$?; sleep 60"
        # A cache of its own: the run computes every reachability index cold, in the process
        # pool a full-screen app must be able to start (or fall back from).
        env = {**os.environ, "TERM": "xterm-256color", "PYTHONPATH": str(ROOT),
               "ROLECAST_CACHE_DIR": os.path.join(str(self.cwd), ".rolecast-cache")}
        assert TMUX is not None
        subprocess.run([TMUX, "-L", self.socket, "new-session", "-d", "-s", name, "-x", "100",
                        "-y", "30", script], check=True, env=env, timeout=30)

    def screen(self, name: str = "run") -> str:
        return self.tmux("capture-pane", "-p", "-t", name)

    def wait_for(self, text: str, timeout: float = 40.0, name: str = "run",
                 also: tuple[str, ...] = ()) -> str:
        """The first screen showing `text` and every one of `also` (a busy machine draws the
        status bar a frame before the panels)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            shown = self.screen(name)
            if all(t in shown for t in (text, *also)):
                return shown
            time.sleep(0.2)
        raise AssertionError(f"'{text}' (with {also}) never appeared; the screen was:\n"
                             f"{self.screen(name)}")

    def keys(self, *keys: str, name: str = "run") -> None:
        self.tmux("send-keys", "-t", name, *keys)

    def program_pid(self, name: str = "run") -> int:
        shell = int(self.tmux("display-message", "-p", "-t", name, "#{pane_pid}").strip())
        children = subprocess.run(["pgrep", "-P", str(shell)], capture_output=True, text=True)
        return int(children.stdout.split()[0])


@pytest.fixture
def terminal(tmp_path: Path) -> Iterator[Terminal]:
    term = Terminal(f"rolecast-e2e-{os.getpid()}-{tmp_path.name}", tmp_path)
    yield term
    term.tmux("kill-server")


def _events(log: Path) -> list[dict[str, object]]:
    lines = log.read_text().splitlines()
    assert json.loads(lines[0])["format"] == "rolecast-run-log"
    return [json.loads(line) for line in lines[1:]]


def test_a_plan_runs_to_completion(terminal: Terminal, tmp_path: Path) -> None:
    write(frame_plan(), tmp_path / "frame.plan.json")
    terminal.start(["frame.plan.json", "--speed", "200"])
    # The header ends "8/8 tasks done" until the closing message joins it and a 100-column
    # terminal cuts the count to "8/8 ta…": what is always on the final screen is its start.
    terminal.wait_for("assembly done", also=("AND/OR graph", "Timeline", "8/8 ta"))
    terminal.keys("q")
    shown = terminal.wait_for("EXIT=0")
    assert "8/8 tasks" in shown and "done; log frame.plan.log" in shown
    events = _events(tmp_path / "frame.plan.log")
    assert events[-1]["type"] == "end"


def test_a_killed_run_resumes_with_nothing_lost_or_twice(terminal: Terminal,
                                                        tmp_path: Path) -> None:
    write(frame_plan(), tmp_path / "frame.plan.json")
    terminal.start(["frame.plan.json", "--speed", "40"])
    terminal.wait_for("feed_CJ", timeout=20)
    time.sleep(1.0)
    os.kill(terminal.program_pid(), signal.SIGKILL)
    terminal.wait_for("EXIT=137")
    cut = _events(tmp_path / "frame.plan.log")
    assert cut and cut[-1]["type"] != "end"

    terminal.start(["frame.plan.json"], name="again")  # without --resume: refused, kept
    shown = terminal.wait_for("EXIT=1", name="again")
    assert "--resume" in shown
    assert _events(tmp_path / "frame.plan.log") == cut

    terminal.start(["frame.plan.json", "--resume", "--speed", "200"], name="resume")
    terminal.wait_for("assembly done", name="resume")
    terminal.keys("q", name="resume")
    shown = terminal.wait_for("EXIT=0", name="resume")
    assert "resumed from frame.plan.log" in shown
    events = _events(tmp_path / "frame.plan.log")
    assert events[: len(cut)] == cut
    assert [e["n"] for e in events] == list(range(len(events)))
    started = [t for e in events if e["type"] == "start" for t in e["tasks"]]  # type: ignore[attr-defined]
    assert sorted(started) == sorted(t["name"] for t in frame_plan()["tasks"])
    assert sum(e["type"] == "end" for e in events) == 1


def _header_time(terminal: Terminal, name: str = "run", timeout: float = 10.0) -> float:
    """The simulated time the dashboard's header shows (`t =   14.4 s`), once it shows one: a
    capture taken while the terminal repaints can lack the header's row."""
    import re

    deadline = time.monotonic() + timeout
    while True:
        screen = terminal.screen(name)
        found = re.search(r"t =\s+([0-9.]+) s", screen)
        if found:
            return float(found.group(1))
        assert time.monotonic() < deadline, screen
        time.sleep(0.1)


def test_quit_mid_run_keeps_what_the_dashboard_showed(terminal: Terminal,
                                                     tmp_path: Path) -> None:
    """Regression: the header said t = 14.4 s, `q` printed `0/9 tasks, t = 0.0 s` and a resume
    started again at 0.0 s. Now the log keeps the clock, and the resume goes on from it."""
    write(frame_plan(), tmp_path / "frame.plan.json")
    terminal.start(["frame.plan.json", "--speed", "2"])
    terminal.wait_for("feed_SP", timeout=20)
    deadline = time.monotonic() + 30
    while _header_time(terminal) < 6.0 and time.monotonic() < deadline:
        time.sleep(0.2)
    terminal.keys("space")  # paused: the header holds still while it is read
    time.sleep(0.5)
    shown = _header_time(terminal)
    assert 6.0 <= shown < 30.0  # feed_SP (0-30 s) is still running
    terminal.keys("q")
    out = terminal.wait_for("EXIT=0")
    assert f"t = {shown:.1f} s, stopped" in out, out
    events = _events(tmp_path / "frame.plan.log")
    assert events[-1]["type"] == "stop" and round(float(events[-1]["t"]), 1) == shown

    terminal.start(["frame.plan.json", "--resume", "--speed", "2"], name="again")
    terminal.wait_for("feed_SP", name="again")
    assert _header_time(terminal, name="again") >= shown
    terminal.keys("space", name="again")
    terminal.keys("q", name="again")
    out = terminal.wait_for("EXIT=0", name="again")
    assert f"simulated time {shown:.1f} s" in out, out


def test_a_log_of_another_plan_is_refused(terminal: Terminal, tmp_path: Path) -> None:
    write(frame_plan(), tmp_path / "frame.plan.json")
    other = frame_plan()
    other["tasks"][0]["end"] = 29.0
    write(other, tmp_path / "other.plan.json")
    log = tmp_path / "frame.plan.log"
    log.write_text('{"format":"rolecast-run-log","version":1,"plan_sha256":"abc"}\n')
    terminal.start(["frame.plan.json", "--resume"])
    shown = terminal.wait_for("EXIT=1")
    assert "belongs to another plan" in shown
    assert log.read_text().count("\n") == 1


def test_the_example_spec_compiles_and_runs(terminal: Terminal, tmp_path: Path) -> None:
    from compiler import pipeline

    if not hasattr(pipeline, "compile_spec"):
        pytest.skip("compiler.pipeline.compile_spec is not there yet")
    shutil.copy(ROOT / "examples" / "aluminium_frame.asm", tmp_path)
    terminal.start(["aluminium_frame.asm", "--speed", "200"])
    shown = terminal.wait_for("assembly done", timeout=90)
    assert "join_frame" in shown
    terminal.keys("q")
    terminal.wait_for("EXIT=0")
    assert (tmp_path / "aluminium_frame.plan.json").is_file()
    assert _events(tmp_path / "aluminium_frame.plan.log")[-1]["type"] == "end"
