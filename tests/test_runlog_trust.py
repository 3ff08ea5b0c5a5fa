"""A run log's header and events are input, checked as such before a resume (issue 25).

Before: `sim.miss_rate 1.0` in the header made a resumed run never end (its log grew without
bound); `sim.delay 1e300`, a seed changed by hand, `"t": NaN` and `"by": "root"` were accepted
silently. Now the header's simulation is bounded and every event the run makes by itself is
computed again and must be the logged one."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from exec_fixtures import as_plan, fake_replan, frame_plan

from compiler.execution.events import ReplayError, WorkerSim
from compiler.execution.runlog import RunLogError, open_run

ROOT = Path(__file__).resolve().parents[1]
SIM = WorkerSim(delay=2.0, miss_rate=0.3, reject_rate=0.3, timeout=6.0)
DATA = frame_plan(helper=True)
PLAN = as_plan(DATA)
REPLAN = fake_replan(PLAN)


@pytest.fixture(scope="module")
def killed(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    """The header and the first 12 events of a run killed there."""
    path = tmp_path_factory.mktemp("log") / "frame.plan.log"
    start = open_run(PLAN, plan_path="frame.plan.json", log_path=path, resume=False, sim=SIM,
                     seed=9, replan=REPLAN)
    for _ in range(12):
        start.session.step()
    start.log.close()
    return [json.loads(line) for line in path.read_text().splitlines()]


def _resume(tmp_path: Path, records: list[dict[str, Any]]) -> None:
    path = tmp_path / "frame.plan.log"
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    start = open_run(PLAN, plan_path="frame.plan.json", log_path=path, resume=True, sim=SIM,
                     seed=None, replan=REPLAN)
    start.session.run_to_end(limit=10_000)
    start.log.close()
    assert start.session.finished


def test_the_untouched_log_resumes_to_the_end(tmp_path: Path,
                                              killed: list[dict[str, Any]]) -> None:
    _resume(tmp_path, killed)


@pytest.mark.parametrize(("field", "value", "said"), [
    ("miss_rate", 1.0, "miss_rate 1.0 is not from 0 to 0.9"),
    ("delay", 1e300, "delay 1e+300 is not from 0 to 600"),
    ("timeout", 0.0, "timeout 0.0 is not from 0 to 3600"),
    ("enabled", "yes", "enabled 'yes' is not true or false"),
])
def test_a_worker_simulation_no_run_could_end_with_is_refused(
        tmp_path: Path, killed: list[dict[str, Any]], field: str, value: Any, said: str) -> None:
    header = dict(killed[0], sim={**killed[0]["sim"], field: value})
    with pytest.raises(RunLogError, match="worker simulation") as caught:
        _resume(tmp_path, [header, *killed[1:]])
    assert said in str(caught.value)


def test_a_seed_changed_by_hand_is_refused_at_the_first_event_it_changes(
        tmp_path: Path, killed: list[dict[str, Any]]) -> None:
    header = dict(killed[0], seed=killed[0]["seed"] + 1)
    with pytest.raises(RunLogError, match="another seed or worker simulation"):
        _resume(tmp_path, [header, *killed[1:]])


@pytest.mark.parametrize(("field", "value", "said"), [
    ("t", float("nan"), "is not a finite number of seconds"),
    ("t", 1e9, "the run makes"),
    ("by", "root", "'by' is 'root', none of sim, manual"),
    # a key the event type does not have, or one of the wrong kind, is named (an extra key was
    # "the run makes 'ack ... at 31.017 s' here, not 'ack ... at 31.017 s'": the same words)
    ("colour", "red", "colour: Extra inputs are not permitted"),
    ("task", 7, "task: Input should be a valid string"),
])
def test_an_event_edited_by_hand_is_refused(tmp_path: Path, killed: list[dict[str, Any]],
                                            field: str, value: Any, said: str) -> None:
    index = next(k for k, e in enumerate(killed) if e.get("by") == "sim")
    edited = [dict(e) for e in killed]
    edited[index][field] = value
    with pytest.raises(RunLogError, match="does not fit the plan") as caught:
        _resume(tmp_path, edited)
    assert said in str(caught.value)


@pytest.mark.parametrize(("weights", "said"), [
    ({"cobot": {"complexity": 1.0}}, "weights.cobot.dexterity: Field required"),
    ({"cobot": {"complexity": 1.0, "dexterity": 1.0, "efort": 1.0}}, "weights.cobot.effort"),
    ({"cobot": {"complexity": 1.0, "dexterity": -1.0, "effort": 1.0}},
     "weights.cobot.dexterity: Input should be greater than or equal to 0"),
    ({"ghost": {"complexity": 1.0, "dexterity": 1.0, "effort": 1.0}},
     "weights for ghost, not an agent of the plan"),
])
def test_an_adopted_what_if_with_betas_no_run_has_is_refused(
        tmp_path: Path, killed: list[dict[str, Any]], weights: dict[str, Any], said: str
) -> None:
    """A what-if's betas are every term's, finite, not negative, for agents of the plan (review:
    a partial or misspelt set resumed, then failed at the next what-if with a KeyError)."""
    session = _resumed_session(tmp_path, killed)
    assert session.replan is not None
    answer = session.what_if({"cobot": {"complexity": 1.0, "dexterity": 2.0, "effort": 1.0}})
    assert answer is not None
    good = session.adopt(answer, {"cobot": {"complexity": 1.0, "dexterity": 2.0, "effort": 1.0}})
    edited = [*killed, dict(good, weights=weights)]
    with pytest.raises(RunLogError, match="does not fit the plan") as caught:
        _resume(tmp_path, edited)
    assert said in str(caught.value)
    with pytest.raises(ReplayError, match="weights"):  # nor is a live one logged
        session.emit({**good, "weights": weights})


def _resumed_session(tmp_path: Path, records: list[dict[str, Any]]) -> Any:
    """A session (with no log) where the killed run stood."""
    from compiler.execution.session import Session

    session = Session(PLAN, sim=SIM, seed=records[0]["seed"], replan=REPLAN)
    session.replay(records[1:])
    return session


def test_the_command_refuses_such_a_log_in_one_line(tmp_path: Path) -> None:
    """End to end: `rolecast run --headless --resume` of a log whose worker never gestures."""
    plan = tmp_path / "frame.plan.json"
    plan.write_text(json.dumps(frame_plan()))
    log = tmp_path / "frame.plan.log"
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(tmp_path / "cache"))

    def run(*extra: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "compiler.cli", "run", str(plan),
                               "--headless", "--log", str(log), *extra], cwd=ROOT, env=env,
                              capture_output=True, text=True, timeout=120)

    assert run().returncode == 0
    lines = log.read_text().splitlines()
    header = json.loads(lines[0])
    header["sim"]["miss_rate"] = 1.0
    log.write_text("\n".join([json.dumps(header), *lines[1:6]]) + "\n")
    before = log.read_bytes()
    done = run("--resume")
    assert done.returncode == 1
    (line,) = done.stderr.strip().splitlines()
    assert line.startswith("rolecast: error: ") and "miss_rate 1.0" in line
    assert log.read_bytes() == before


def test_a_resumed_shift_says_how_many_cycles_its_header_holds(tmp_path: Path,
                                                              killed: list[dict[str, Any]]) -> None:
    """A header edited from 1 cycle to 100,000 resumed a near-endless run without a word; the
    number of cycles a resume runs (the log's) is now always said."""
    header = dict(killed[0], cycles=100_000)
    path = tmp_path / "frame.plan.log"
    path.write_text("".join(json.dumps(r) + "\n" for r in [header, *killed[1:]]))
    start = open_run(PLAN, plan_path="frame.plan.json", log_path=path, resume=True, sim=SIM,
                     seed=None, replan=REPLAN)
    start.log.close()
    assert "resuming a shift of 100000 cycles, as the log's header says" in start.notes
