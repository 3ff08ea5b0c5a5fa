"""The Session: every transition, gestures (given, late, missed), rejection and replanning."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Mapping

import pytest
from exec_fixtures import as_plan, big_plan, fake_replan, frame_plan, sequence_plan

from compiler.cost.weights import reweighted
from compiler.execution.allocation import ReplanRequest
from compiler.execution.events import ActionError, Status, WorkerSim, draw
from compiler.execution.session import Session

EXACT = WorkerSim(delay=0.0, miss_rate=0.0)
"""A worker who gestures the instant a task's nominal duration is over."""
MANUAL = WorkerSim(enabled=False, timeout=10.0)


def session(data: Mapping[str, object], sim: WorkerSim = EXACT, **kw: object) -> Session:
    return Session(as_plan(dict(data)), sim=sim, **kw)  # type: ignore[arg-type]


def types(s: Session) -> list[tuple[str, str]]:
    return [(e["type"], e.get("task") or "+".join(e.get("tasks", []))) for e in s.events]


# -- starting, running, finishing -------------------------------------------------------------


def test_robot_task_finishes_by_itself_and_the_next_starts_at_once() -> None:
    s = session(sequence_plan([("a", "r1", 10.0), ("b", "r2", 5.0)],
                              {"r1": "robot", "r2": "robot"}))
    assert s.step() == {"n": 0, "t": 0.0, "type": "start", "tasks": ["a"]}
    assert s.status("a") is Status.RUNNING and s.status("b") is Status.PENDING
    assert s.step() == {"n": 1, "t": 10.0, "type": "done", "task": "a"}
    assert s.step() == {"n": 2, "t": 10.0, "type": "start", "tasks": ["b"]}
    s.run_to_end()
    assert types(s)[3:] == [("done", "b"), ("end", "")]
    assert s.finished and s.events[-1]["makespan"] == 15.0


def test_human_task_waits_for_the_gesture() -> None:
    s = session(sequence_plan([("a", "w", 10.0)], {"w": "human"}),
                WorkerSim(delay=4.0, miss_rate=0.0), seed=3)
    s.run_to_end()
    assert types(s) == [("start", "a"), ("await", "a"), ("ack", "a"), ("end", "")]
    ack = s.events[2]
    assert ack["by"] == "sim"
    assert ack["t"] == pytest.approx(10.0 + 4.0 * draw(3, "a", 1, "delay0"))


def test_hand_over_robot_waits_for_the_workers_gesture() -> None:
    """A robot whose successor is a worker's task releases the part on the worker's gesture."""
    s = session(sequence_plan([("give", "r", 10.0), ("use", "w", 5.0)],
                              {"r": "robot", "w": "human"}), MANUAL)
    assert s.gesture_by == {"give": "w", "use": "w"}
    s.advance_to(12.0)
    assert s.status("give") is Status.AWAITING
    assert s.pending_acks() == [("give", "w", 10.0, 0)]
    assert s.current("r") == "give" and s.upcoming("w") == "use"
    s.acknowledge()
    assert s.status("give") is Status.DONE and s.status("use") is Status.RUNNING
    assert s.run_of("use").start == 12.0  # type: ignore[union-attr]


def test_together_group_starts_as_one_and_the_hold_ends_on_the_gesture() -> None:
    s = session(frame_plan())
    s.run_to_end()
    starts = [e for e in s.events if e["type"] == "start"]
    assert ["hold_lp", "screw_lp"] in [e["tasks"] for e in starts]
    hold_ack = next(e for e in s.events if e.get("task") == "hold_lp" and e["type"] == "ack")
    screw_ack = next(e for e in s.events if e.get("task") == "screw_lp" and e["type"] == "ack")
    assert screw_ack["t"] < hold_ack["t"]  # the worker screws (30 s) while the cobot holds (60 s)
    assert s.gesture_by["hold_lp"] == "operator"
    assert s.finished and s.done_count() == (8, 8)


def test_a_group_waits_for_all_its_agents() -> None:
    s = session(frame_plan(), MANUAL)
    s.advance_to(1000.0)
    assert s.status("feed_SP") is Status.AWAITING  # hand-over to the worker: stuck until a gesture
    while not s.finished:
        s.advance_to(s.now + 1.0)
        waiting = s.pending_acks()
        if waiting:
            s.acknowledge(waiting[0][0])
        if s.status("align_lp") is Status.DONE and s.status("hold_lp") is Status.PENDING:
            pytest.fail("hold_lp should start the moment align_lp is done")
    hold, screw = s.run_of("hold_lp"), s.run_of("screw_lp")
    assert hold is not None and screw is not None and hold.start == screw.start


def test_per_agent_order_of_the_plan_is_kept() -> None:
    s = session(frame_plan())
    s.run_to_end()
    order = [e["tasks"][0] for e in s.events if e["type"] == "start" and
             s.agent_of(e["tasks"][0]) == "cobot"]
    assert order == ["feed_SP", "feed_CJ", "feed_LP", "hold_lp"]


def test_events_are_exact_times_not_ticks() -> None:
    a = session(frame_plan(), seed=5)
    a.run_to_end()
    b = session(frame_plan(), seed=5)
    t = 0.0
    while not b.finished:
        t += 0.37
        b.advance_to(t)
    assert a.events == b.events


def test_seed_changes_gesture_times_only() -> None:
    sim = WorkerSim(delay=3.0, miss_rate=0.0)
    a, b = session(frame_plan(), sim, seed=1), session(frame_plan(), sim, seed=2)
    a.run_to_end()
    b.run_to_end()
    assert types(a) == types(b)
    assert [e["t"] for e in a.events] != [e["t"] for e in b.events]


# -- gestures ---------------------------------------------------------------------------------


def test_missed_gesture_warns_after_the_timeout_and_the_worker_repeats_it() -> None:
    sim = WorkerSim(delay=2.0, miss_rate=1.0, timeout=7.0)
    s = session(sequence_plan([("a", "w", 10.0)], {"w": "human"}), sim)
    s.step(), s.step()
    warn = s.step()
    assert warn is not None and warn["type"] == "warn" and warn["t"] == 17.0
    assert "no gesture from w for a" in warn["message"]
    assert s.step()["t"] == 24.0  # type: ignore[index]  # misses again, warns again
    assert s.pending_acks() == [("a", "w", 10.0, 2)]
    s.acknowledge("a")  # a person steps in
    assert s.events[-2]["by"] == "manual" and s.finished


def test_missed_gestures_are_seeded_and_the_run_completes() -> None:
    sim = WorkerSim(delay=2.0, miss_rate=0.5, timeout=5.0)
    s = session(frame_plan(), sim, seed=11)
    s.run_to_end()
    kinds = [e["type"] for e in s.events]
    assert s.finished and "warn" in kinds
    for e in s.events:
        if e["type"] == "warn":
            later = [x for x in s.events if x["n"] > e["n"] and x.get("task") == e["task"]]
            assert later[0]["type"] in ("warn", "ack")


def test_manual_mode_warns_once_then_waits_for_a_person() -> None:
    s = session(sequence_plan([("a", "w", 10.0)], {"w": "human"}), MANUAL)
    s.advance_to(100.0)
    assert types(s) == [("start", "a"), ("await", "a"), ("warn", "a")]
    assert s.events[-1]["t"] == 20.0 and s.peek() is None and s.now == 100.0
    event = s.acknowledge()
    assert event["t"] == 100.0 and event["by"] == "manual" and s.finished


def test_a_worker_may_acknowledge_early() -> None:
    s = session(sequence_plan([("a", "w", 10.0)], {"w": "human"}), MANUAL)
    s.advance_to(4.0)
    s.acknowledge()
    assert s.run_of("a").end == 4.0 and s.finished  # type: ignore[union-attr]


def test_acknowledging_nothing_is_refused() -> None:
    s = session(sequence_plan([("a", "r", 10.0), ("b", "r", 1.0)], {"r": "robot"}), MANUAL)
    s.advance_to(1.0)
    with pytest.raises(ActionError, match="no task waits"):
        s.acknowledge()
    with pytest.raises(ActionError, match="does not wait"):
        s.acknowledge("a")


# -- rejection and replanning -----------------------------------------------------------------


def test_rejection_replans_with_the_task_forbidden_to_that_worker() -> None:
    data = frame_plan(helper=True)
    plan = as_plan(data)
    calls: list[ReplanRequest] = []
    s = Session(plan, sim=EXACT, replan=fake_replan(plan, calls))
    s.advance_to(61.0)
    assert s.status("align_cj") is Status.RUNNING
    s.reject("align_cj")
    request = calls[0]
    assert request.forbidden == {("align_cj", "operator")}
    assert request.release_time == 61.0
    assert set(request.pinned) == {"feed_SP", "feed_CJ", "feed_LP"}  # done, done, running
    assert request.pinned["feed_SP"] == ("cobot", 0.0, 30.0)
    replan = s.events[-2]
    assert replan["type"] == "replan" and replan["assignment"]["align_cj"][0] == "helper"
    assert s.events[-1] == {"n": replan["n"] + 1, "t": 61.0, "type": "start",
                            "tasks": ["align_cj"]}
    assert s.agent_of("align_cj") == "helper"
    s.run_to_end()
    assert s.finished


def test_rejecting_a_running_together_task_stops_its_group() -> None:
    plan = as_plan(frame_plan(helper=True))
    s = Session(plan, sim=MANUAL, replan=fake_replan(plan))
    while s.status("screw_lp") is not Status.RUNNING:
        s.advance_to(s.now + 1.0)
        for task, *_ in s.pending_acks():
            s.acknowledge(task)
    s.reject("screw_lp")
    assert s.agent_of("screw_lp") == "helper"
    assert s.status("hold_lp") is Status.RUNNING and s.status("screw_lp") is Status.RUNNING
    assert s.run_of("hold_lp").attempt == 2  # type: ignore[union-attr]


def test_no_replan_possible_keeps_the_task_waiting_for_the_worker() -> None:
    plan = as_plan(frame_plan())  # nobody else can align
    s = Session(plan, sim=EXACT, replan=fake_replan(plan))
    s.advance_to(61.0)
    s.reject()
    failed = s.events[-1]
    assert failed["type"] == "replan_failed" and "cannot replan" in failed["message"]
    assert s.is_blocked("align_cj") and s.status("align_cj") is Status.PENDING
    assert s.agent_of("align_cj") == "operator" and not s.forbidden
    s.run_to_end()
    assert not s.finished and s.status("align_cj") is Status.PENDING
    s.acknowledge("align_cj")  # the worker accepts after all
    assert s.events[-2]["type"] == "accept"
    s.run_to_end()
    assert s.finished


def test_without_a_solver_a_rejection_says_so() -> None:
    s = session(frame_plan())
    s.advance_to(61.0)
    s.reject()
    assert s.events[-1]["type"] == "replan_failed"
    assert "no solver" in s.events[-1]["message"]


def test_simulated_rejections_replan_and_the_run_completes() -> None:
    plan = as_plan(frame_plan(helper=True))
    s = Session(plan, sim=WorkerSim(delay=1.0, miss_rate=0.0, reject_rate=1.0),
                replan=fake_replan(plan))
    s.run_to_end()
    rejected = [e["task"] for e in s.events if e["type"] == "reject"]
    assert rejected and all(e["by"] == "sim" for e in s.events if e["type"] == "reject")
    # the helper takes over what the operator declines, and declines it in turn: blocked
    assert any(e["type"] == "replan_failed" for e in s.events)


def test_robots_cannot_reject() -> None:
    plan = as_plan(frame_plan(helper=True))
    s = Session(plan, sim=EXACT, replan=fake_replan(plan))
    with pytest.raises(ActionError, match="robot"):
        s.reject("feed_SP")


def test_replan_with_the_real_solver() -> None:
    from compiler.execution.replanning import SolverReplan

    plan = as_plan(frame_plan(helper=True))
    s = Session(plan, sim=EXACT, replan=SolverReplan(plan, time_limit=5.0))
    s.advance_to(61.0)
    s.reject("align_cj")
    replan = next(e for e in s.events if e["type"] == "replan")
    assert replan["assignment"]["align_cj"][0] == "helper"
    assert replan["assignment"]["feed_SP"] == ["cobot", 0.0, 30.0]
    assert replan["assignment"]["align_cj"][1] >= 61.0
    s.run_to_end()
    assert s.finished


# -- what-if ----------------------------------------------------------------------------------


def test_what_if_reweights_eq7_and_adopting_it_is_logged_whole() -> None:
    data = frame_plan(helper=True)
    plan = as_plan(data)
    terms = plan.task("hold_lp").costs["cobot"]
    betas = plan.agent("cobot").weights.model_dump()
    assert reweighted(terms, betas, {"complexity": 1, "dexterity": 1, "effort": 1}
                      ) == pytest.approx(terms.total, abs=0.05)
    doubled = reweighted(terms, betas, {"complexity": 1, "dexterity": 2, "effort": 1})
    assert doubled is not None and doubled > terms.total  # type: ignore[operator]
    calls: list[ReplanRequest] = []
    s = Session(plan, sim=EXACT, replan=fake_replan(plan, calls))
    s.advance_to(10.0)
    weights = {"operator": {"complexity": 1.0, "dexterity": 1.0, "effort": 5.0}}
    found = s.what_if(weights)
    assert found is not None and calls[0].costs is not None
    assert calls[0].costs["align_cj"]["operator"] != plan.task("align_cj").costs[
        "operator"].total
    assert len(s.events) == 1  # nothing changed yet
    event = s.adopt(found, weights)
    assert event["type"] == "replan" and event["reason"] == "what-if"
    assert s.weights["operator"]["effort"] == 5.0
    replayed = Session(plan, sim=EXACT)
    replayed.replay(s.events)
    assert replayed.weights == s.weights and replayed.allocation == s.allocation


# -- fatigue ----------------------------------------------------------------------------------


def test_fatigue_rises_under_load_and_recovers_at_rest() -> None:
    s = session(sequence_plan([("a", "r", 30.0), ("b", "w", 30.0)],
                              {"r": "robot", "w": "human"}, torque=6.0), MANUAL)
    s.advance_to(30.0)
    loaded = s.fatigue("r")
    assert loaded > 0.1
    s.advance_to(50.0)  # awaiting the worker's gesture: a robot holding keeps its torque
    assert s.fatigue("r") > loaded
    s.acknowledge()
    held = s.fatigue("r")
    s.advance_to(90.0)
    assert s.fatigue("r") < held  # idle joints recover
    assert s.fatigue("w") > 0.0
    series = s.fatigue_series("r", 10)
    assert len(series) == 10 and max(series) == pytest.approx(held, rel=0.05)


def test_a_worker_rests_while_waiting_to_be_acknowledged() -> None:
    s = session(sequence_plan([("a", "w", 10.0)], {"w": "human"}, torque=6.0), MANUAL)
    s.advance_to(10.0)
    done = s.fatigue("w")
    s.advance_to(30.0)
    assert s.fatigue("w") < done


def test_projection_follows_the_plan_and_the_clock() -> None:
    s = session(frame_plan(), MANUAL)
    p = s.projection()
    assert p["feed_SP"] == (0.0, 30.0) and p["hold_lp"][0] == p["screw_lp"][0]
    s.advance_to(40.0)  # the hand-over of SP is 10 s late
    p = s.projection()
    assert p["feed_SP"] == (0.0, 40.0) and p["feed_CJ"][0] == 40.0


def test_big_plan_runs_to_completion_quickly() -> None:
    s = session(big_plan(200), WorkerSim(delay=2.0, miss_rate=0.1, timeout=5.0), seed=4)
    s.run_to_end()
    assert s.finished and s.done_count()[0] == s.done_count()[1] > 190


@pytest.mark.parametrize("data", [frame_plan(), frame_plan(helper=True), big_plan(200),
                                  sequence_plan([("a", "r", 1.0), ("b", "w", 2.0)],
                                                {"r": "robot", "w": "human"})],
                         ids=["frame", "frame+helper", "big", "sequence"])
def test_the_fixtures_are_valid_plans(data: dict[str, object]) -> None:
    """The hand-built plans pass the project's independent plan check, like compiled ones."""
    from compiler.plan.verify import verify_plan

    assert [str(v) for v in verify_plan(as_plan(data))] == []


def test_compiler_never_imports_textual() -> None:
    code = (
        "import importlib, pkgutil, sys\n"
        "import compiler\n"
        "for m in pkgutil.walk_packages(compiler.__path__, 'compiler.'):\n"
        "    importlib.import_module(m.name)\n"
        "bad = sorted(n for n in sys.modules if n == 'textual' or n.startswith('textual.'))\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr


def test_a_bug_in_the_replanner_is_not_passed_off_as_no_plan() -> None:
    """Only the solver's "no plan exists" becomes `replan_failed`; a replanner that breaks (a
    KeyError) is an error of rolecast's, raised, not "cannot replan without ..." (review)."""
    from compiler.execution.allocation import NoReplan

    plan = as_plan(frame_plan())

    def impossible(request: object) -> None:
        raise NoReplan("the operator is the only one who aligns")

    s = Session(plan, sim=EXACT, replan=impossible)
    s.advance_to(61.0)
    s.reject()
    assert s.events[-1]["type"] == "replan_failed"
    assert s.events[-1]["message"].endswith("the operator is the only one who aligns")

    def broken(request: object) -> None:
        raise KeyError("align_cj")

    s = Session(plan, sim=EXACT, replan=broken)
    s.advance_to(61.0)
    with pytest.raises(KeyError):
        s.reject()
