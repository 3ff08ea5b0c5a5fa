"""What a person does to a run: acknowledge a task with a gesture, decline one, ask what other
weights would give, and adopt that answer. Each is an event like any other, logged before it
changes the state, so a replay shows the same run.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from compiler.execution.allocation import Allocation
from compiler.execution.events import ActionError, Event, Status
from compiler.execution.team import reweighted_costs

if TYPE_CHECKING:
    from compiler.execution.session import Session


def acknowledge(session: Session, task: str | None = None) -> Event:
    """The worker's gesture: ends a task that waits for one (or a worker's running task)."""
    session.advance_to(session.now)
    if task is None:
        waiting = session.pending_acks()
        if waiting:
            task = waiting[0][0]
        else:
            running = [t for t, r in session.runs.items() if r.status is Status.RUNNING
                       and session.plan.agent(r.agent).is_human]
            blocked = [t for t, r in session.runs.items() if r.blocked]
            if not running and not blocked:
                raise ActionError("no task waits for a gesture")
            task = (running or blocked)[0]
    run = session.runs.get(task)
    if run is None:
        raise ActionError(f"{task} is not in the plan being run")
    if run.blocked:
        event = session.emit({"t": session.now, "type": "accept", "task": task, "by": "manual"})
    elif run.status is Status.AWAITING and session.gesture_by[task] is not None:
        event = session.emit({"t": session.now, "type": "ack", "task": task, "by": "manual"})
    elif run.status is Status.RUNNING and session.plan.agent(run.agent).is_human:
        event = session.emit({"t": session.now, "type": "ack", "task": task, "by": "manual"})
    else:
        raise ActionError(f"{task} does not wait for a gesture ({run.status.value})")
    session.advance_to(session.now)
    return event


def reject(session: Session, task: str | None = None) -> Event:
    """The worker declines a task of theirs: replan the rest with it forbidden to them."""
    session.advance_to(session.now)
    if task is None:
        workers = [a.name for a in session.plan.agents if a.is_human]
        mine = [session.current(a) for a in workers] + [session.upcoming(a) for a in workers]
        found = [t for t in mine if t is not None]
        if not found:
            raise ActionError("no worker has a task to decline")
        task = found[0]
    run = session.runs.get(task)
    if run is None or run.status is Status.DONE:
        raise ActionError(f"{task} is not a task still to do")
    if not session.plan.agent(run.agent).is_human:
        raise ActionError(f"{task} is {run.agent}'s, a robot's: only a worker declines")
    if session.replan_pending is not None:
        raise ActionError("a replan is already under way")
    event = session.emit({"t": session.now, "type": "reject", "task": task, "agent": run.agent,
                          "by": "manual"})
    session.advance_to(session.now)  # the replan and whatever it lets start, at once
    return event


def what_if(session: Session, weights: Mapping[str, Mapping[str, float]]) -> Allocation | None:
    """The rest of the plan with other betas (eq. 7), without changing anything yet."""
    if session.replan is None:
        return None
    merged = {**session.weights, **{a: dict(w) for a, w in weights.items()}}
    return session.replan(session.replan_request(reweighted_costs(session.plan, merged)))


def adopt(session: Session, allocation: Allocation,
          weights: Mapping[str, Mapping[str, float]]) -> Event:
    """Run the what-if's answer from now on (logged whole, like any replan)."""
    session.advance_to(session.now)
    if session.finished:
        raise ActionError("the run is over")
    for task, run in session.runs.items():
        placed = allocation.tasks.get(task)
        if run.status is not Status.PENDING and (placed is None or placed[0] != run.agent):
            raise ActionError(f"the run has moved on ({task} has started): solve again")
    return session.emit({"t": session.now, "type": "replan", "reason": "what-if",
                         "weights": {a: dict(w) for a, w in weights.items()},
                         **allocation.to_event()})
