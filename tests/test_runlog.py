"""The run log: append-only and fsynced; resuming after any kill loses and repeats nothing."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from exec_fixtures import fake_replan, frame_plan
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from compiler.execute import WorkerSim
from compiler.plan_view import view_from_dict
from compiler.runlog import (
    LogExists,
    LogMismatch,
    RunLogError,
    default_log_path,
    open_run,
    plan_hash,
    read_log,
)

SIM = WorkerSim(delay=2.0, miss_rate=0.3, reject_rate=0.3, timeout=6.0)
"""A worker who is late, misses gestures and declines tasks: every kind of event happens."""
DATA = frame_plan(helper=True)
REPLAN = fake_replan(view_from_dict(DATA))


def run(log: Path, resume: bool = False, data: dict[str, Any] = DATA, sim: WorkerSim = SIM,
        seed: int | None = 9) -> list[str]:
    start = open_run(data, plan_path="frame.plan.json", log_path=log, resume=resume, sim=sim,
                     seed=seed, replan=REPLAN)
    start.session.run_to_end()
    start.log.close()
    return start.notes


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    """The log of an uninterrupted run."""
    path = tmp_path_factory.mktemp("ref") / "frame.plan.log"
    run(path)
    return path.read_bytes()


def test_the_reference_run_has_every_kind_of_event(reference: bytes) -> None:
    lines = reference.decode().splitlines()
    header = json.loads(lines[0])
    assert header["format"] == "rolecast-run-log" and header["plan_sha256"] == plan_hash(DATA)
    kinds = {json.loads(line)["type"] for line in lines[1:]}
    assert {"start", "await", "ack", "warn", "reject", "replan", "end"} <= kinds


def test_default_log_path_is_beside_the_plan() -> None:
    assert default_log_path("x/frame.plan.json") == Path("x/frame.plan.log")
    assert default_log_path("x/frame.asm") == Path("x/frame.plan.log")


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.floats(0.0, 1.0), torn=st.booleans())
def test_resume_after_a_kill_at_any_event_gives_the_uninterrupted_log(
    reference: bytes, tmp_path: Path, cut: float, torn: bool
) -> None:
    """Kill at a random event, possibly mid-line; resume; the log ends as if never killed."""
    starts = [0] + [k + 1 for k, b in enumerate(reference) if b == ord("\n")]
    header_end = starts[1]
    line = int(cut * (len(starts) - 2))
    end = starts[line + 1]
    if torn and line + 2 < len(starts):
        end += max(1, (starts[line + 2] - end) // 2)
    path = tmp_path / f"cut{line}{torn}.plan.log"
    path.write_bytes(reference[:max(end, header_end)])
    notes = run(path, resume=True)
    assert path.read_bytes() == reference
    assert any("resumed" in n for n in notes)
    if torn and line + 2 < len(starts):
        assert any("incomplete" in n for n in notes)


def test_resume_is_idempotent_once_the_run_is_over(reference: bytes, tmp_path: Path) -> None:
    path = tmp_path / "done.plan.log"
    path.write_bytes(reference)
    run(path, resume=True)
    assert path.read_bytes() == reference


def test_a_corrupt_last_line_is_reported_and_dropped(reference: bytes, tmp_path: Path) -> None:
    lines = reference.splitlines(keepends=True)
    path = tmp_path / "bad.plan.log"
    path.write_bytes(b"".join(lines[:6]) + b'{"n": 5, "t": oops}\n' + b"garbage\n")
    contents = read_log(path)
    assert len(contents.events) == 5 and "line 7 is not valid JSON" in (contents.damage or "")
    notes = run(path, resume=True)
    assert any("not valid JSON" in n and "kept the 5 events" in n for n in notes)
    assert path.read_bytes() == reference


def test_a_missing_event_refuses_the_resume_untouched_and_says_how_to_repair(
    reference: bytes, tmp_path: Path
) -> None:
    """Event 3 lost, event 4 kept: replaying 4 without 3 is impossible, dropping 4 loses it."""
    lines = reference.splitlines(keepends=True)
    path = tmp_path / "seq.plan.log"
    original = b"".join(lines[:4]) + lines[5]
    path.write_bytes(original)
    assert "is not event number 3" in (read_log(path).damage or "")
    with pytest.raises(RunLogError, match="an event is missing") as info:
        run(path, resume=True)
    assert path.read_bytes() == original
    command = str(info.value).split("with: ")[1]
    assert command.startswith("head -n 4 ")
    path.write_bytes(b"".join(original.splitlines(keepends=True)[:4]))  # the repair it names
    run(path, resume=True)
    assert path.read_bytes() == reference


def test_a_log_of_another_plan_is_refused_untouched(reference: bytes, tmp_path: Path) -> None:
    path = tmp_path / "other.plan.log"
    path.write_bytes(reference)
    other = frame_plan(helper=True)
    other["tasks"][0]["end"] = 31.0
    with pytest.raises(LogMismatch, match="belongs to another plan"):
        run(path, resume=True, data=other)
    assert path.read_bytes() == reference


def test_a_log_that_does_not_replay_is_refused_untouched(reference: bytes, tmp_path: Path) -> None:
    lines = reference.splitlines(keepends=True)
    bogus = json.loads(lines[2])
    bogus.update(type="done", task="screw_lp")
    path = tmp_path / "bogus.plan.log"
    original = lines[0] + lines[1] + json.dumps(bogus).encode() + b"\n" + b"torn"
    path.write_bytes(original)
    with pytest.raises(RunLogError, match="does not fit the plan"):
        run(path, resume=True)
    assert path.read_bytes() == original


def test_not_a_log_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "x.plan.log"
    path.write_text("hello\n")
    with pytest.raises(RunLogError, match="not a rolecast run log"):
        run(path, resume=True)
    with pytest.raises(RunLogError, match="no run log to resume"):
        run(tmp_path / "missing.log", resume=True)


def test_an_existing_log_is_never_overwritten(reference: bytes, tmp_path: Path) -> None:
    path = tmp_path / "exists.plan.log"
    path.write_bytes(reference)
    with pytest.raises(LogExists, match="--resume"):
        run(path)
    assert path.read_bytes() == reference


def test_resume_uses_the_logs_seed_and_simulation(reference: bytes, tmp_path: Path) -> None:
    lines = reference.splitlines(keepends=True)
    path = tmp_path / "seed.plan.log"
    path.write_bytes(b"".join(lines[:5]))
    notes = run(path, resume=True, seed=123, sim=WorkerSim())
    assert any("log's seed 9" in n for n in notes)
    assert path.read_bytes() == reference


def test_every_event_is_on_disk_before_it_is_applied(tmp_path: Path) -> None:
    path = tmp_path / "live.plan.log"
    start = open_run(DATA, plan_path="p", log_path=path, resume=False, sim=SIM, seed=1,
                     replan=REPLAN)
    seen: list[int] = []

    def check(event: dict[str, Any]) -> None:
        seen.append(len(path.read_bytes().splitlines()) - 1)

    start.session.on_event = check
    for _ in range(10):
        start.session.step()
    assert seen == list(range(1, 11))
    start.log.close()
