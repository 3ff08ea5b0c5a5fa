"""`rolecast run --shift N`: consecutive cycles of a plan in one run, fatigue carried between them,
the cycles in the run log so that a resume continues the shift, and the headless runner."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from exec_fixtures import as_plan, frame_plan

from compiler.execution.events import WorkerSim
from compiler.execution.runlog import open_run
from compiler.execution.session import Session

ROOT = Path(__file__).resolve().parents[1]
PLAN = as_plan(frame_plan())
SIM = WorkerSim(delay=2.0, miss_rate=0.3, reject_rate=0.0, timeout=6.0)
"""A worker who is late and misses gestures (warnings), but never declines: no replan."""


def _session(cycles: int, **kwargs: object) -> Session:
    session = Session(PLAN, sim=SIM, seed=3, cycles=cycles, **kwargs)  # type: ignore[arg-type]
    session.run_to_end()
    return session


def test_a_shift_runs_its_cycles_one_after_the_other_and_carries_fatigue() -> None:
    one, three = _session(1), _session(3)
    assert one.finished and three.finished
    cycles = [e for e in three.events if e["type"] == "cycle"]
    assert [e["index"] for e in cycles] == [2, 3]
    assert [e["type"] for e in three.events].count("end") == 1
    assert three.cycle == 3 and len(three.cycle_starts) == 3
    assert three.done_count() == one.done_count()  # each cycle is the whole plan
    # the first cycle is the one-cycle run, event for event (up to its end)
    first = three.events[:len(one.events) - 1]
    assert [(e["type"], e["t"]) for e in first] == [(e["type"], e["t"]) for e in one.events[:-1]]
    # fatigue is carried: the cobot starts cycle 2 with what cycle 1 left it, not rested
    second = three.cycle_starts[1]
    assert three.fatigue("cobot", second) == pytest.approx(one.fatigue("cobot", second))
    assert three.fatigue("cobot", second) > 0.05
    # and the gauge's series covers the whole shift
    series = three.fatigue_series("cobot", 50, three.clock)
    assert max(series[25:]) > 0.05
    # cycles differ: the simulated worker draws afresh each cycle
    lengths = [three.cycle_starts[1], three.cycle_starts[2] - three.cycle_starts[1]]
    assert lengths[0] != lengths[1]


def test_a_session_starts_from_a_given_fatigue_state() -> None:
    team = PLAN.fatigue_models()
    params = team["operator"].params
    tired = np.full(len(params.joints), 0.6)
    session = Session(PLAN, sim=SIM, seed=3, initial_fatigue={"operator": tired})
    assert session.fatigue("operator", 0.0) == pytest.approx(0.6)
    # idle at first, the operator recovers by eq. (4) with no load
    first = min(s for t, (a, s, _) in session.allocation.tasks.items() if a == "operator")
    # eq. (4) unloaded, written out: dV/dt = -r V / C per joint, so V = V0 exp(-r t / C);
    # eq. (6): the larger mean over the arms.
    decayed = tired * np.exp(-params.recovery * first / np.asarray(params.capacity))
    expected = max(float(np.mean(decayed[list(arm)])) for arm in team["operator"].arms if arm)
    assert session.fatigue("operator", first) == pytest.approx(expected, rel=1e-9)
    assert expected < 0.6
    with pytest.raises(ValueError, match="initial fatigue state"):
        Session(PLAN, initial_fatigue={"operator": np.zeros(2)})


def _run(log: Path, resume: bool = False, cycles: int | None = 3) -> list[str]:
    start = open_run(PLAN, plan_path="frame.plan.json", log_path=log, resume=resume, sim=SIM,
                     seed=3, replan=None, cycles=cycles)
    start.session.run_to_end()
    start.log.close()
    return start.notes


def test_the_log_records_the_cycles_and_a_resume_continues_the_shift(tmp_path: Path) -> None:
    reference = tmp_path / "ref.plan.log"
    _run(reference)
    raw = reference.read_bytes()
    lines = raw.decode().splitlines()
    assert json.loads(lines[0])["cycles"] == 3
    kinds = [json.loads(line)["type"] for line in lines[1:]]
    assert kinds.count("cycle") == 2 and kinds[-1] == "end"
    starts = [0] + [k + 1 for k, b in enumerate(raw) if b == ord("\n")]
    at_cycle = 1 + kinds.index("cycle")  # the line of the first cycle event
    for line in (at_cycle - 1, at_cycle, at_cycle + 1, len(lines) - 2):
        cut = tmp_path / f"cut{line}.plan.log"
        cut.write_bytes(raw[:starts[line + 1]])
        notes = _run(cut, resume=True, cycles=None)
        assert cut.read_bytes() == raw, line
        assert any("resumed" in n for n in notes)
    # the log's shift wins over the command line's, and says so
    cut = tmp_path / "other.plan.log"
    cut.write_bytes(raw[:starts[at_cycle]])
    notes = _run(cut, resume=True, cycles=5)
    assert cut.read_bytes() == raw
    assert any("the log's shift of 3 cycles (not 5)" in n for n in notes)


def test_a_run_of_one_cycle_writes_the_log_it_always_did(tmp_path: Path) -> None:
    log = tmp_path / "one.plan.log"
    _run(log, cycles=None)
    header = json.loads(log.read_text().splitlines()[0])
    assert "cycles" not in header


def test_run_shift_headless_end_to_end(tmp_path: Path) -> None:
    """`rolecast run SPEC --shift 2 --headless`, then a resume of the shift cut in cycle 2."""
    spec = tmp_path / "frame.asm"
    shutil.copy(ROOT / "examples" / "aluminium_frame.asm", spec)
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(tmp_path / "cache"))

    def rolecast(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "compiler.cli", "run", str(spec), *args],
                              cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)

    done = rolecast("--shift", "2", "--headless")
    assert done.returncode == 0, done.stderr
    events = [json.loads(line) for line in done.stdout.splitlines()]
    assert [e["index"] for e in events if e["type"] == "cycle"] == [2]
    assert events[-1]["type"] == "end"
    assert "cycle 2 of 2, 8/8 tasks" in done.stderr and "done" in done.stderr
    log = tmp_path / "frame.plan.log"
    full = log.read_bytes()
    assert json.loads(full.decode().splitlines()[0])["cycles"] == 2
    # killed during cycle 2: the resume finishes the shift, the log as if never cut
    cycle_line = 1 + next(k for k, e in enumerate(events) if e["type"] == "cycle")
    lines = full.decode().splitlines(keepends=True)
    log.write_text("".join(lines[:cycle_line + 4]))
    resumed = rolecast("--headless", "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert log.read_bytes() == full
    assert "cycle 2 of 2" in resumed.stderr
    bad = rolecast("--shift", "0", "--headless")
    assert bad.returncode == 2 and "must be at least 1" in bad.stderr
