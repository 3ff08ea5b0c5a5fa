"""The run log: append-only and fsynced; resuming after any kill loses and repeats nothing."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from exec_fixtures import as_plan, fake_replan, frame_plan
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from compiler.execution.events import WorkerSim
from compiler.execution.runlog import (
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
PLAN = as_plan(DATA)
REPLAN = fake_replan(PLAN)


def run(log: Path, resume: bool = False, data: dict[str, Any] = DATA, sim: WorkerSim = SIM,
        seed: int | None = 9) -> list[str]:
    start = open_run(as_plan(data), plan_path="frame.plan.json", log_path=log, resume=resume,
                     sim=sim, seed=seed, replan=REPLAN)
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
    assert header["format"] == "rolecast-run-log" and header["plan_sha256"] == plan_hash(PLAN)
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
    start = open_run(PLAN, plan_path="p", log_path=path, resume=False, sim=SIM, seed=1,
                     replan=REPLAN)
    seen: list[int] = []

    def check(event: dict[str, Any]) -> None:
        seen.append(len(path.read_bytes().splitlines()) - 1)

    start.session.on_event = check
    for _ in range(10):
        start.session.step()
    assert seen == list(range(1, 11))
    start.log.close()


# -- one writer per log, damaged lines, empty logs ------------------------------------------------


def test_a_second_writer_is_refused_while_a_run_holds_the_log(tmp_path: Path) -> None:
    """Before: a second `rolecast run --resume` on a live log interleaved torn records."""
    from compiler.execution.runlog import LogInUse

    path = tmp_path / "live.plan.log"
    first = open_run(PLAN, plan_path="p", log_path=path, resume=False, sim=SIM, seed=1,
                     replan=REPLAN)
    for _ in range(5):
        first.session.step()
    held = path.read_bytes()
    with pytest.raises(LogInUse, match="in use by another run"):
        open_run(PLAN, plan_path="p", log_path=path, resume=True, sim=SIM, seed=1,
                 replan=REPLAN)
    assert path.read_bytes() == held
    first.session.step()
    first.log.close()
    second = open_run(PLAN, plan_path="p", log_path=path, resume=True, sim=SIM, seed=1,
                      replan=REPLAN)  # the lock went with the first run
    second.log.close()


def test_the_command_refuses_a_second_run_on_a_locked_log_in_one_line(
    reference: bytes, tmp_path: Path
) -> None:
    import fcntl
    import subprocess
    import sys

    plan = tmp_path / "frame.plan.json"
    plan.write_text(json.dumps(DATA))
    log = tmp_path / "frame.plan.log"
    lines = reference.splitlines(keepends=True)
    log.write_bytes(lines[0].replace(b'"plan":"frame.plan.json"', f'"plan":"{plan}"'.encode())
                    + b"".join(lines[1:6]))
    with open(log, "rb") as held:
        fcntl.flock(held.fileno(), fcntl.LOCK_EX)  # as a running `rolecast run` holds it
        result = subprocess.run([sys.executable, "-m", "compiler.cli", "run", str(plan),
                                 "--headless", "--log", str(log), "--resume"], capture_output=True,
                                text=True, timeout=120, cwd=tmp_path)
    assert result.returncode == 1
    assert result.stderr.strip().count("\n") == 0, result.stderr
    assert "is in use by another run" in result.stderr


def _manual_run(log: Path, acks: int | None = None) -> None:
    """A --manual run: every gesture a person's acknowledgement, `acks` of them (all: None)."""
    start = open_run(PLAN, plan_path="p", log_path=log, resume=log.exists(),
                     sim=WorkerSim(enabled=False), seed=3, replan=REPLAN)
    done = 0
    for _ in range(200):
        start.session.run_to_end()
        if start.session.finished or (acks is not None and done == acks):
            break
        start.session.acknowledge()
        done += 1
    start.log.close()


def test_a_damaged_line_between_events_is_skipped_and_the_later_acks_are_kept(
    tmp_path: Path
) -> None:
    """Before: a corrupt line in the middle dropped every later event, a person's acks too."""
    whole = tmp_path / "whole.plan.log"
    _manual_run(whole)
    lines = whole.read_bytes().splitlines(keepends=True)
    acks = [k for k, line in enumerate(lines) if b'"type":"ack"' in line]
    assert len(acks) >= 3
    cut = tmp_path / "cut.plan.log"
    _manual_run(cut, acks=2)  # a run stopped after two acknowledgements
    kept = cut.read_bytes().splitlines(keepends=True)
    damaged = kept[:3] + [b'{"n": 2, "t": 3.0, "ty\x00pe"\n'] + kept[3:]
    cut.write_bytes(b"".join(damaged))
    contents = read_log(cut)
    assert contents.skipped == ["line 4 is not valid JSON"]
    assert len(contents.events) == len(kept) - 1, "every event after the bad line is kept"
    start = open_run(PLAN, plan_path="p", log_path=cut, resume=True,
                     sim=WorkerSim(enabled=False), seed=3, replan=REPLAN)
    assert any("warning: line 4 is not valid JSON; skipped it" in n for n in start.notes)
    assert [e for e in start.session.events if e["type"] == "ack"] == [
        e for e in contents.events if e["type"] == "ack"]
    start.log.close()


def test_an_empty_log_is_taken_over_without_deleting_it(tmp_path: Path) -> None:
    """A run killed before its first line leaves 0 bytes: that is no run, so a new one starts
    there (fresh or with --resume) instead of asking the user to delete the file."""
    for resume in (False, True):
        path = tmp_path / f"empty{resume}.plan.log"
        path.write_bytes(b"")
        notes = run(path, resume=resume)
        assert read_log(path).events and path.read_bytes().startswith(b'{"format"')
        assert not resume or any("was empty" in n for n in notes)
    busy = tmp_path / "busy.plan.log"
    busy.write_bytes(b"x")
    with pytest.raises(LogExists):
        run(busy)


NASTY_VALUES: list[Any] = [None, True, -1, 1e308, float("nan"), "", "x", [], {}, [[1]],
                           {"a": 1}, {"t": [1]}, 2**63, "screw_lp", "operator"]


def test_a_tampered_log_is_resumed_or_refused_never_a_crash(
    reference: bytes, tmp_path: Path
) -> None:
    """Every field of the first event of each type, and of the header, set to a nasty value:
    the resume goes on or is refused with a RunLogError, never anything else."""
    lines = reference.splitlines(keepends=True)
    firsts: dict[str, int] = {"header": 0}
    for index, line in enumerate(lines[1:], 1):
        firsts.setdefault(json.loads(line)["type"], index)
    path = tmp_path / "tampered.plan.log"
    for index in firsts.values():
        record = json.loads(lines[index])
        for key in [*record, "assignment"]:
            for value in NASTY_VALUES:
                changed = dict(record, **{key: value})
                edited = list(lines)
                edited[index] = json.dumps(changed).encode() + b"\n"
                path.write_bytes(b"".join(edited))
                try:
                    start = open_run(PLAN, plan_path="frame.plan.json", log_path=path,
                                     resume=True, sim=SIM, seed=9, replan=REPLAN)
                except RunLogError:
                    continue
                start.log.close()
