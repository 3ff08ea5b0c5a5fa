"""A run's state is a frozen value and an event's transition a pure function of it (issue 20).

What a user depends on: a state the dashboard holds never changes under it, a replay is the
same function as the live run, and nothing but an event changes a run. On main before this,
`actions.py`, `clockwork.py` and `transitions.py` wrote the Session's fields directly and any
caller could (`session.runs[t].status = ...`, `session.finished = True`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from exec_fixtures import as_plan, fake_replan, frame_plan, sequence_plan

from compiler.execution.events import Status, WorkerSim
from compiler.execution.session import Session
from compiler.execution.state import RunContext, initial_state
from compiler.execution.transitions import transition

EXACT = WorkerSim(delay=0.0, miss_rate=0.0)


def frame_session(seed: int = 0) -> Session:
    plan = as_plan(frame_plan())
    return Session(plan, sim=EXACT, replan=fake_replan(plan), seed=seed)


def test_the_state_cannot_be_written_through_the_session() -> None:
    s = frame_session()
    s.step()
    for name, value in (("finished", True), ("clock", 99.0), ("runs", {}), ("cycle", 3),
                        ("plan", None), ("gesture_by", {})):
        with pytest.raises(AttributeError, match="only an event changes"):
            setattr(s, name, value)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.state.runs[next(iter(s.state.runs))].status = Status.DONE  # type: ignore[misc]
    with pytest.raises(TypeError):
        s.state.runs["x"] = s.state.runs[next(iter(s.state.runs))]  # type: ignore[index]
    with pytest.raises(ValueError, match="read-only"):
        agent = next(iter(s.state.fatigue.v))
        s.state.fatigue.v[agent][...] = 1.0
    structure = s.state.structure
    with pytest.raises(TypeError):
        structure.order["cobot"] = ()  # type: ignore[index]
    with pytest.raises(AttributeError):
        structure.order["cobot"].append("x")  # type: ignore[attr-defined]
    with pytest.raises(TypeError):
        s.betas["cobot"]["effort"] = 9.0  # type: ignore[index]
    with pytest.raises(TypeError):
        s.allocation.tasks["feed_SP"] = ("operator", 0.0, 1.0)  # type: ignore[index]
    assert not s.finished and s.clock == 0.0


def test_a_start_that_names_no_task_is_refused() -> None:
    """An event is read as its model before it changes anything, and a start's tasks are
    checked one by one (review: a `None` among them ran under the key None while the event's
    own `task` was left pending)."""
    from compiler.execution.events import ReplayError

    s = frame_session()
    with pytest.raises(ReplayError, match=r"event 0 \(start\): tasks.0: Input should be a valid"):
        s.emit({"t": 0.0, "type": "start", "tasks": [None]})
    with pytest.raises(ReplayError, match="not in the plan"):
        s.emit({"t": 0.0, "type": "start", "tasks": ["no_such_task"]})
    assert all(r.status is Status.PENDING for r in s.runs.values()) and None not in s.runs


def test_a_transition_leaves_the_state_it_was_given_as_it_was() -> None:
    """The dashboard's state of a moment ago is still that moment's after the next event."""
    s = frame_session()
    s.advance_to(40.0)
    before = s.state
    statuses = {t: r.status for t, r in before.runs.items()}
    v = {a: x.copy() for a, x in before.fatigue.v.items()}
    event = s.peek()
    assert event is not None
    after = transition(s.context, before, {"n": len(s.events), **event})
    assert after is not before and after.clock == event["t"]
    assert {t: r.status for t, r in before.runs.items()} == statuses
    assert all(np.array_equal(before.fatigue.v[a], v[a]) for a in v)
    # the same event on the same state is the same state: a replay is the live run
    again = transition(s.context, before, {"n": len(s.events), **event})
    assert again == after


def test_replaying_the_events_through_the_pure_transition_gives_the_live_runs_state() -> None:
    s = frame_session(seed=4)
    s.run_to_end()
    context = RunContext.of(s.plan, sim=EXACT, seed=4, replan=s.replan, cycles=1)
    state = initial_state(context)
    for event in s.events:
        state = transition(context, state, event)
    assert state.finished and state.clock == s.clock
    assert {t: (r.status, r.start, r.end) for t, r in state.runs.items()} == {
        t: (r.status, r.start, r.end) for t, r in s.runs.items()}
    assert state.messages == s.messages
    assert all(np.array_equal(state.fatigue.v[a], s.state.fatigue.v[a])
               for a in state.fatigue.v)


def test_a_decline_and_its_replan_change_only_the_new_state() -> None:
    plan = as_plan(sequence_plan([("a", "w", 10.0), ("b", "w", 5.0)],
                                 {"w": "human", "r": "robot"}))
    s = Session(plan, sim=WorkerSim(enabled=False), replan=fake_replan(plan))
    held = s.state
    s.reject("a")
    assert ("a", "w") in s.forbidden or s.agent_of("a") == "r"
    assert held.forbidden == frozenset() and held.replan_pending is None
    assert held.messages == () and s.messages
