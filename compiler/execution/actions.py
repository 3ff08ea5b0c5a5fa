"""What a person does to a run: acknowledge a task with a gesture, decline one, ask what other
weights would give, and adopt that answer. Each is an event like any other: these functions say
which event a person's key makes in a state (or why it makes none), and the Session logs it
before a transition applies it, so a replay shows the same run.
"""

from __future__ import annotations

from collections.abc import Mapping

from compiler.execution.allocation import Allocation
from compiler.execution.events import ActionError, Event, Status
from compiler.execution.state import RunContext, RunState


def acknowledgement(context: RunContext, state: RunState, now: float,
                    task: str | None = None) -> Event:
    """The worker's gesture: ends a task that waits for one (or a worker's running task), or
    accepts a task a failed replan left blocked."""
    plan = context.plan
    if task is None:
        waiting = state.pending_acks(plan.task_order)
        if waiting:
            task = waiting[0][0]
        else:
            running = [t for t, r in state.runs.items() if r.status is Status.RUNNING
                       and plan.agent(r.agent).is_human]
            blocked = [t for t, r in state.runs.items() if r.blocked]
            if not running and not blocked:
                raise ActionError("no task waits for a gesture")
            task = (running or blocked)[0]
    run = state.runs.get(task)
    if run is None:
        raise ActionError(f"{task} is not in the plan being run")
    if run.blocked:
        return {"t": now, "type": "accept", "task": task, "by": "manual"}
    if (run.status is Status.AWAITING and state.structure.gesture_by[task] is not None) or (
            run.status is Status.RUNNING and plan.agent(run.agent).is_human):
        return {"t": now, "type": "ack", "task": task, "by": "manual"}
    raise ActionError(f"{task} does not wait for a gesture ({run.status.value})")


def rejection(context: RunContext, state: RunState, now: float, task: str | None = None
              ) -> Event:
    """The worker declines a task of theirs: replan the rest with it forbidden to them."""
    plan = context.plan
    if task is None:
        workers = [a.name for a in plan.agents if a.is_human]
        mine = [state.current(a) for a in workers] + [state.upcoming(a) for a in workers]
        found = [t for t in mine if t is not None]
        if not found:
            raise ActionError("no worker has a task to decline")
        task = found[0]
    run = state.runs.get(task)
    if run is None or run.status is Status.DONE:
        raise ActionError(f"{task} is not a task still to do")
    if not plan.agent(run.agent).is_human:
        raise ActionError(f"{task} is {run.agent}'s, a robot's: only a worker declines")
    if state.replan_pending is not None:
        raise ActionError("a replan is already under way")
    return {"t": now, "type": "reject", "task": task, "agent": run.agent, "by": "manual"}


def what_if(context: RunContext, state: RunState, weights: Mapping[str, Mapping[str, float]]
            ) -> Allocation | None:
    """The rest of the plan with other betas (eq. 7), without changing anything yet."""
    if context.replan is None:
        return None
    merged = {**state.weights, **{a: dict(w) for a, w in weights.items()}}
    return context.replan(state.replan_request(context.plan.reweighted_costs(merged)))


def adoption(state: RunState, now: float, allocation: Allocation,
             weights: Mapping[str, Mapping[str, float]]) -> Event:
    """Run the what-if's answer from now on (logged whole, like any replan)."""
    if state.finished:
        raise ActionError("the run is over")
    for task, run in state.runs.items():
        placed = allocation.tasks.get(task)
        if run.status is not Status.PENDING and (placed is None or placed[0] != run.agent):
            raise ActionError(f"the run has moved on ({task} has started): solve again")
    return {"t": now, "type": "replan", "reason": "what-if",
            "weights": {a: dict(w) for a, w in weights.items()}, **allocation.to_event()}
