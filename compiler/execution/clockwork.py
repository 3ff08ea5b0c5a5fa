"""What happens next in a run by itself: the next event the state leads to, at the exact time it
happens (a task's start plus its duration), never the time a UI tick noticed it.

Live events are a function of the state alone, so a run resumed from any prefix of its log
produces exactly the events the uninterrupted run would.
"""

from __future__ import annotations

from collections.abc import Callable

from compiler.execution.allocation import NoReplan
from compiler.execution.events import PRIORITY, Event, Status, TaskRun, draw
from compiler.execution.state import RunContext, RunState

Offer = Callable[[float, Event], None]


def next_event(context: RunContext, state: RunState) -> Event | None:
    """The next event (None: waiting for a person, or over)."""
    if state.replan_pending is not None:
        return replan_event(context, state, *state.replan_pending)
    candidates: list[tuple[float, int, int, Event]] = []
    order = context.plan.task_order

    def offer(time: float, event: Event) -> None:
        task = event.get("task") or event.get("tasks", [""])[0]
        index = order.get(task, -1)
        when = max(time, state.clock)
        candidates.append((when, PRIORITY[event["type"]], index, {"t": when, **event}))

    gesture_by = state.structure.gesture_by
    for task, run in state.runs.items():
        if run.status is Status.RUNNING:
            assert run.start is not None
            due = run.start + run.duration
            kind = "done" if gesture_by[task] is None else "await"
            offer(due, {"type": kind, "task": task})
        elif run.status is Status.AWAITING and gesture_by[task] is None:
            offer(state.clock, {"type": "done", "task": task})  # a replan took the hand-over
        elif run.status is Status.AWAITING:
            _offer_gesture(context, state, task, run, offer)
    group = _startable(context, state)
    if group is not None:
        offer(state.clock, _start_or_reject(context, state, group))
    if not candidates and state.all_done():
        if state.cycle < context.cycles:  # a shift: the next cycle starts at once
            offer(state.clock, {"type": "cycle", "index": state.cycle + 1,
                                "makespan": state.clock - state.cycle_starts[-1]})
        else:
            offer(state.clock, {"type": "end", "makespan": state.clock})
    if not candidates:
        return None
    return min(candidates, key=lambda c: c[:3])[3]


def _offer_gesture(context: RunContext, state: RunState, task: str, run: TaskRun,
                   offer: Offer) -> None:
    base = run.gesture_base if run.gesture_base is not None else state.clock
    worker = state.structure.gesture_by[task]
    sim, seed = context.sim, context.seed
    if sim.enabled:
        missed = draw(seed, task, run.attempt, _drawn(state, f"miss{run.gestures}")
                      ) < sim.miss_rate
        if not missed:
            delay = sim.delay * draw(seed, task, run.attempt,
                                     _drawn(state, f"delay{run.gestures}"))
            offer(base + delay, {"type": "ack", "task": task, "by": "sim"})
            return
    elif run.gestures > 0:
        return  # a person is at the keys: warn once, then wait
    since = run.end if run.end is not None else base
    waited = base + sim.timeout - since
    offer(base + sim.timeout, {
        "type": "warn", "task": task,
        "message": f"no gesture from {worker} for {task} after {waited:.0f} s",
    })


def _drawn(state: RunState, purpose: str) -> str:
    """What a draw of the simulated worker is for: a shift's later cycles draw afresh (the same
    gestures every cycle would be no worker), the first draws what a run of one cycle does."""
    return purpose if state.cycle == 1 else f"{purpose}@{state.cycle}"


def _startable(context: RunContext, state: RunState) -> tuple[str, ...] | None:
    """The first group (in plan order) whose tasks are ready, agents free, and turn come."""
    runs, structure = state.runs, state.structure
    busy = {r.agent for r in runs.values() if r.status in (Status.RUNNING, Status.AWAITING)}
    best: tuple[tuple[float, int], tuple[str, ...]] | None = None
    for agent in structure.order:
        task = state.upcoming(agent)
        if task is None or agent in busy:
            continue
        group = structure.groups.get(task, (task,))
        if any(runs[g].blocked for g in group):
            continue
        if any(runs[p].status is not Status.DONE for g in group for p in structure.preds[g]):
            continue
        if any(runs[g].agent in busy or state.upcoming(runs[g].agent) != g for g in group):
            continue
        key = (state.allocation.tasks[group[0]][1], context.plan.task_order[group[0]])
        if best is None or key < best[0]:
            best = (key, group)
    return None if best is None else best[1]


def _start_or_reject(context: RunContext, state: RunState, group: tuple[str, ...]) -> Event:
    """Start the group, unless the simulated worker declines one of its tasks."""
    sim = context.sim
    if sim.enabled and sim.reject_rate > 0:
        for task in group:
            run = state.runs[task]
            if context.plan.agent(run.agent).is_human and not run.accepted:
                if draw(context.seed, task, run.attempt, _drawn(state, "reject")
                        ) < sim.reject_rate:
                    return {"type": "reject", "task": task, "agent": run.agent, "by": "sim"}
    return {"type": "start", "tasks": list(group)}


def replan_event(context: RunContext, state: RunState, task: str, agent: str) -> Event:
    """Solve the rest with the refused pair forbidden; the event keeps the whole answer."""
    if context.replan is None:
        return {"t": state.clock, "type": "replan_failed", "task": task, "agent": agent,
                "message": "no solver is available to replan"}
    try:
        found = context.replan(state.replan_request())
    except NoReplan as error:  # the solver's word on an impossible request; a bug propagates
        found, why = None, str(error).splitlines()[0] if str(error) else "no feasible plan"
    else:
        why = "no plan exists without it"
    if found is None:
        return {"t": state.clock, "type": "replan_failed", "task": task, "agent": agent,
                "message": f"cannot replan without {agent} doing {task}: {why}"}
    return {"t": state.clock, "type": "replan", "task": task, "agent": agent,
            "reason": "reject", **found.to_event()}
