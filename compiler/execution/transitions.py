"""The one transition of a run: `transition(context, state, event) -> state`, pure, for a live
event and for a logged one replayed alike (so a resumed run is the uninterrupted one).

An event is read as its model in compiler.execution.stream (a discriminated union on `type`,
the stream's and the log's contract; the log keeps its JSON), so a handler reads typed fields
and a logged event of the wrong shape is refused in one line before anything changes. Each
event first moves the clock to its time, integrating every agent's fatigue up to it, then
changes what it is about. The state is frozen: a handler returns a new one and touches nothing
else, so a state the dashboard holds never changes under it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from types import MappingProxyType
from typing import Any

from pydantic import ValidationError

from compiler.execution import stream
from compiler.execution.allocation import Allocation
from compiler.execution.events import Event, ReplayError, Status, TaskRun, number
from compiler.execution.state import (
    RunContext,
    RunState,
    next_cycle,
    with_allocation,
    with_weights,
)

Curves = dict[str, list[tuple[float, float]]]
"""agent -> the (t, V) points its curve passed through on the way to an event."""


def transition(context: RunContext, state: RunState, event: Event) -> RunState:
    """The state after `event`."""
    return traced(context, state, event)[0]


def traced(context: RunContext, state: RunState, event: Event) -> tuple[RunState, Curves]:
    """The state after `event`, and every agent's fatigue curve on the way to it (what the
    dashboard draws of the past)."""
    typed = typed_event(event)
    if typed.t < state.clock - 1e-9:
        raise ReplayError(f"event {typed.n} goes back in time ({typed.t} < {state.clock})")
    fatigue, curves = context.fatigue.advance(state.fatigue, state.busy, typed.t)
    handler: Callable[[RunContext, RunState, Any], RunState] = _HANDLERS[typed.type]
    return handler(context, replace(state, clock=typed.t, fatigue=fatigue), typed), curves


def typed_event(event: Event) -> Any:
    """The event as its model (ReplayError, in one line, for one that is none)."""
    model, problem = _parsed(event)
    if problem is not None:
        raise ReplayError(problem if model is _UNKNOWN else
                          f"event {event.get('n')} ({event.get('type')}): {problem}")
    return model


def shape_problem(event: Event) -> str | None:
    """Why `event` is no event of its type (a key missing, one too many, a value of the wrong
    kind), in one line; None when it is one."""
    return _parsed(event)[1]


_UNKNOWN = object()
"""`_parsed`'s model for an event whose type is none a run knows."""


def _parsed(event: Event) -> tuple[Any, str | None]:
    """(the event's model, None), or (None or _UNKNOWN, why it has none)."""
    kind = event.get("type")
    if not isinstance(kind, str) or kind not in _HANDLERS:
        return _UNKNOWN, f"unknown event type {kind!r}"
    try:
        return stream.STREAM.validate_python(event), None
    except ValidationError as error:
        return None, _first(error)


def _first(error: ValidationError) -> str:
    first = error.errors()[0]
    where = ".".join(str(part) for part in first["loc"][1:]) or "the event"
    return f"{where}: {first['msg']}"


def _run(state: RunState, event: Any, task: str, *allowed: Status) -> TaskRun:
    run = state.runs.get(task)
    if run is None or (allowed and run.status not in allowed):
        stands = "not in the plan" if run is None else run.status.value
        raise ReplayError(f"event {event.n} ({event.type}) on {task}: {stands}")
    return run


def _with_runs(state: RunState, changed: dict[str, TaskRun], **fields: Any) -> RunState:
    return replace(state, runs=MappingProxyType({**state.runs, **changed}), **fields)


def _said(state: RunState, message: str) -> tuple[str, ...]:
    return (*state.messages, message)


def _on_start(context: RunContext, state: RunState, event: stream.Start) -> RunState:
    for task in event.tasks:  # one at a time: a task named twice is running the second time
        run = _run(state, event, task, Status.PENDING)
        state = _with_runs(state, {task: replace(
            run, status=Status.RUNNING, start=state.clock, attempt=run.attempt + 1, gestures=0,
            gesture_base=None, end=None)})
    return state


def _on_end_of_task(context: RunContext, state: RunState, event: stream.Done | stream.Ack
                    ) -> RunState:
    """`done` (by itself) and `ack` (a gesture) end a running or awaited task alike."""
    run = _run(state, event, event.task, Status.RUNNING, Status.AWAITING)
    return _with_runs(state, {event.task: replace(run, status=Status.DONE, end=state.clock)})


def _on_await(context: RunContext, state: RunState, event: stream.Await) -> RunState:
    run = _run(state, event, event.task, Status.RUNNING)
    return _with_runs(state, {event.task: replace(
        run, status=Status.AWAITING, end=state.clock, gesture_base=state.clock)})


def _on_warn(context: RunContext, state: RunState, event: stream.Warn) -> RunState:
    run = _run(state, event, event.task, Status.AWAITING)
    return _with_runs(state, {event.task: replace(
        run, gestures=run.gestures + 1, gesture_base=state.clock)},
        messages=_said(state, f"⚠ {event.message}"))


def _on_reject(context: RunContext, state: RunState, event: stream.Reject) -> RunState:
    task, agent = event.task, event.agent
    run = _run(state, event, task, Status.PENDING, Status.RUNNING, Status.AWAITING)
    if run.status is not Status.PENDING:  # the group it started with goes back, too
        changed = {peer: replace(state.runs[peer], status=Status.PENDING, start=None, end=None)
                   for peer in state.structure.groups.get(task, (task,))}
    else:
        changed = {task: replace(run, attempt=run.attempt + 1)}
    return _with_runs(state, changed, forbidden=state.forbidden | {(task, agent)},
                      replan_pending=(task, agent),
                      messages=_said(state, f"✗ {agent} declined {task}"))


def _on_replan(context: RunContext, state: RunState, event: stream.Replan) -> RunState:
    betas = {agent: b.model_dump() for agent, b in (event.weights or {}).items()}
    unknown = sorted(set(betas) - set(state.weights))
    if unknown:
        raise ReplayError(f"event {event.n} (replan): weights for {', '.join(unknown)}, "
                          "not an agent of the plan")
    weighted = with_weights(state, betas)
    allocation = Allocation(tuple(event.chosen), dict(event.assignment), event.cost,
                            event.makespan)
    moved = with_allocation(context, weighted, allocation)
    return replace(moved, replan_pending=None, messages=_said(
        state, f"↻ replanned ({event.reason}): cost {number(event.cost)}, makespan "
               f"{number(event.makespan)}"))


def _on_replan_failed(context: RunContext, state: RunState, event: stream.ReplanFailed
                      ) -> RunState:
    task, agent = event.task, event.agent
    return _with_runs(state, {task: replace(state.runs[task], blocked=True)},
                      replan_pending=None, forbidden=state.forbidden - {(task, agent)},
                      messages=_said(state, f"⚠ {event.message}; {task} waits for {agent} "
                                            "(press a to accept)"))


def _on_accept(context: RunContext, state: RunState, event: stream.Accept) -> RunState:
    run = _run(state, event, event.task, Status.PENDING)
    return _with_runs(state, {event.task: replace(run, blocked=False, accepted=True)})


def _on_end(context: RunContext, state: RunState, event: stream.End) -> RunState:
    shift = f" (the shift's {context.cycles} cycles)" if context.cycles > 1 else ""
    return replace(state, finished=True,
                   messages=_said(state, f"✓ assembly done at {state.clock:.1f} s{shift}"))


def _on_cycle(context: RunContext, state: RunState, event: stream.Cycle) -> RunState:
    """A cycle of a shift is done and the next starts (state.next_cycle)."""
    index = event.index
    if index != state.cycle + 1 or state.cycle >= context.cycles or not state.all_done():
        raise ReplayError(f"event {event.n} starts cycle {index} while cycle "
                          f"{state.cycle} of {context.cycles} is under way")
    told = replace(state, messages=_said(
        state, f"✓ cycle {state.cycle} of {context.cycles} done at {state.clock:.1f} s; "
               f"cycle {index} starts"))
    return next_cycle(context, told)


def _on_stop(context: RunContext, state: RunState, event: stream.Stop) -> RunState:
    """The run was stopped here: nothing changes but the clock."""
    return state


_HANDLERS: dict[str, Callable[[RunContext, RunState, Any], RunState]] = {
    "start": _on_start, "done": _on_end_of_task, "await": _on_await, "ack": _on_end_of_task,
    "warn": _on_warn, "reject": _on_reject, "replan": _on_replan,
    "replan_failed": _on_replan_failed, "accept": _on_accept, "end": _on_end, "stop": _on_stop,
    "cycle": _on_cycle,
}
"""Every event type a run log holds, and what it does."""
