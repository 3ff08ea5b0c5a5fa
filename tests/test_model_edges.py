"""Mistakes in a user's robot model and in where a run is logged, found as a user finds them:
one line naming the file and what is wrong, never an internal error (review of issue 11's edges).
Each failed on main before: a zero axis and an inverted range passed `check` (NaN kinematics,
every pose "unreachable"), a malformed visual crashed `view` (exit 70), a log that takes no
writes crashed `run --headless` (exit 70)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PANDA = (ROOT / "robots" / "panda.urdf").read_text(encoding="utf-8")
SPEC = """robot bot {
  urdf "bot.urdf"
  tcp panda_hand_tcp
  skills pickup, place
  capacity 100
}
pose a = (0.4, 0, 0.1)
part P "p" { mass 100 g }
part Q "q" { mass 100 g }
agent r : bot { base (0, 0, 0) }
assembly x {
  feed P: pickup P at a
  feed Q: pickup Q at a
  join P, Q -> x { task t: place at a }
}
"""


def _rolecast(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120, check=False,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin",
                               "ROLECAST_CACHE_DIR": str(cwd / "cache")})


def _cell(tmp_path: Path, urdf: str) -> Path:
    (tmp_path / "bot.urdf").write_text(urdf, encoding="utf-8")
    spec = tmp_path / "cell.asm"
    spec.write_text(SPEC, encoding="utf-8")
    return spec


@pytest.mark.parametrize(("edit", "said"), [
    (lambda u: u.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', 1),
     "joint 'panda_joint1': <axis xyz=\"0 0 0\"> is not a direction"),
    (lambda u: u.replace('lower="-2.8973" upper="2.8973"', 'lower="2.8973" upper="-2.8973"', 1),
     "joint 'panda_joint1': its lower limit 2.8973 is above its upper limit -2.8973"),
])
def test_a_joint_that_cannot_move_is_an_error_at_the_urdf_line(tmp_path: Path, edit: object,
                                                              said: str) -> None:
    assert callable(edit)
    urdf = edit(PANDA)
    assert urdf != PANDA
    spec = _cell(tmp_path, urdf)
    done = _rolecast("check", spec.name, cwd=tmp_path)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "cell.asm:2:3: error:" in done.stderr and said in done.stderr, done.stderr
    assert "Traceback" not in done.stderr and "RuntimeWarning" not in done.stderr


def test_a_malformed_visual_is_the_urdfs_mistake_in_view(tmp_path: Path) -> None:
    opening = PANDA.index(">", PANDA.index('<link name="panda_link1"')) + 1
    urdf = (PANDA[:opening] + '<visual><geometry><box size="a b c"/></geometry></visual>'
            + PANDA[opening:])
    spec = _cell(tmp_path, urdf)
    assert _rolecast("check", spec.name, cwd=tmp_path).returncode == 0  # pinocchio skips it
    import socket

    with socket.socket() as probe:  # a free port, in case the view did start serving
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    done = _rolecast("view", spec.name, "--no-browser", "--port", str(port), cwd=tmp_path)
    assert done.returncode == 1, done.stderr
    assert ("the URDF of agent 'r': link panda_link1: <box size=\"a b c\"> is not 3 "
            "non-negative numbers") in done.stderr
    assert "internal error" not in done.stderr


@pytest.mark.skipif(not Path("/proc/self/status").is_file(), reason="needs Linux's /proc")
def test_a_log_that_takes_no_writes_is_one_line(tmp_path: Path) -> None:
    plan = tmp_path / "frame.plan.json"
    made = _rolecast("compile", str(ROOT / "examples" / "aluminium_frame.asm"), "-o", str(plan),
                     cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    # A 0-byte regular file (taken over as an empty log) that refuses every write.
    done = _rolecast("run", str(plan), "--headless", "--log", "/proc/self/status", cwd=tmp_path)
    assert done.returncode == 1, done.stderr
    assert "rolecast: error: cannot write /proc/self/status:" in done.stderr
    assert "internal error" not in done.stderr


def test_view_of_a_plan_that_does_not_verify_says_so_first(tmp_path: Path) -> None:
    import json
    import signal
    import socket

    plan = tmp_path / "frame.plan.json"
    made = _rolecast("compile", str(ROOT / "examples" / "aluminium_frame.asm"), "-o", str(plan),
                     cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    data = json.loads(plan.read_text(encoding="utf-8"))
    (hold,) = [t for t in data["tasks"] if t["name"] == "hold_lp"]
    step = hold["costs"]["cobot"]["steps"][0]
    step["reach"]["q"] = {joint: 0.0 for joint in step["reach"]["q"]}  # a posture made up
    plan.write_text(json.dumps(data), encoding="utf-8")
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    view = subprocess.Popen(
        [sys.executable, "-m", "compiler.cli", "view", str(plan), "--no-browser", "--port",
         str(port)], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin",
             "ROLECAST_CACHE_DIR": str(tmp_path / "cache")})
    try:
        assert view.stdout is not None
        line = view.stdout.readline()  # the URL: every note is out before it
        assert "http://127.0.0.1:" in line
    finally:
        view.send_signal(signal.SIGINT)
        _, err = view.communicate(timeout=60)
    assert view.returncode == 0
    assert "rolecast view: note: the plan does not verify (" in err
    assert "hold_lp' on 'cobot'" in err


def test_a_plan_with_a_urdf_of_ones_own_works_from_any_folder(tmp_path: Path) -> None:
    """Its URDF is named relative to the plan file, so verify and run find it from the plan's
    folder and from elsewhere (before: relative to where compile ran, and nowhere else)."""
    import json

    _cell(tmp_path, PANDA)
    out = tmp_path / "plans"
    out.mkdir()
    made = _rolecast("compile", "cell.asm", "-o", "plans/cell.plan.json", cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    plan = json.loads((out / "cell.plan.json").read_text(encoding="utf-8"))
    assert [a["urdf"] for a in plan["agents"]] == ["../bot.urdf"]
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    for cwd, name in ((out, "cell.plan.json"), (elsewhere, "../plans/cell.plan.json"),
                      (tmp_path, "plans/cell.plan.json")):
        checked = _rolecast("verify", name, cwd=cwd)
        assert checked.returncode == 0 and "physics NOT" not in checked.stdout, checked.stderr
    ran = _rolecast("run", "cell.plan.json", "--headless", "--log", "cell.log", cwd=out)
    assert ran.returncode == 0, ran.stderr


def test_a_cache_that_cannot_be_written_is_said_once(tmp_path: Path) -> None:
    """The run still works (nothing is lost but time), and the user hears why every compile is
    slow (review: it was skipped without a word)."""
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("", encoding="utf-8")
    done = subprocess.run(
        [sys.executable, "-m", "compiler.cli", "compile",
         str(ROOT / "examples" / "aluminium_frame.asm"), "-o", str(tmp_path / "x.plan.json")],
        cwd=tmp_path, capture_output=True, text=True, timeout=300, check=False,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin", "ROLECAST_CACHE_DIR": str(blocker)})
    assert done.returncode == 0, done.stderr
    said = [line for line in done.stderr.splitlines() if line.startswith("rolecast: warning:")]
    assert len(said) == 1, done.stderr
    assert "reachability cache" in said[0] and "cannot be written" in said[0]
