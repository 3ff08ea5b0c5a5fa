"""What happens next in a run by itself: the next event the state leads to, at the exact time it
happens (a task's start plus its duration), never the time a UI tick noticed it.

Live events are a function of the state alone, so a run resumed from any prefix of its log
produces exactly the events the uninterrupted run would.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from compiler.execution.allocation import NoReplan
from compiler.execution.events import PRIORITY, Event, Status, TaskRun, draw

if TYPE_CHECKING:
    from compiler.execution.session import Session

Offer = Callable[[float, Event], None]


def next_event(session: Session) -> Event | None:
    """The next event (None: waiting for a person, or over)."""
    if session.replan_pending is not None:
        return replan_event(session, *session.replan_pending)
    candidates: list[tuple[float, int, int, Event]] = []
    order = session.plan.task_order

    def offer(time: float, event: Event) -> None:
        task = event.get("task") or event.get("tasks", [""])[0]
        index = order.get(task, -1)
        when = max(time, session.clock)
        candidates.append((when, PRIORITY[event["type"]], index, {"t": when, **event}))

    for task, run in session.runs.items():
        if run.status is Status.RUNNING:
            assert run.start is not None
            due = run.start + run.duration
            kind = "done" if session.gesture_by[task] is None else "await"
            offer(due, {"type": kind, "task": task})
        elif run.status is Status.AWAITING and session.gesture_by[task] is None:
            offer(session.clock, {"type": "done", "task": task})  # a replan took the hand-over
        elif run.status is Status.AWAITING:
            _offer_gesture(session, task, run, offer)
    group = _startable(session)
    if group is not None:
        offer(session.clock, _start_or_reject(session, group))
    if not candidates and all(r.status is Status.DONE for r in session.runs.values()):
        if session.cycle < session.cycles:  # a shift: the next cycle starts at once
            offer(session.clock, {"type": "cycle", "index": session.cycle + 1,
                                  "makespan": session.clock - session.cycle_starts[-1]})
        else:
            offer(session.clock, {"type": "end", "makespan": session.clock})
    if not candidates:
        return None
    return min(candidates, key=lambda c: c[:3])[3]


def _offer_gesture(session: Session, task: str, run: TaskRun, offer: Offer) -> None:
    base = run.gesture_base if run.gesture_base is not None else session.clock
    worker = session.gesture_by[task]
    sim, seed = session.sim, session.seed
    if sim.enabled:
        missed = draw(seed, task, run.attempt, _drawn(session, f"miss{run.gestures}")
                      ) < sim.miss_rate
        if not missed:
            delay = sim.delay * draw(seed, task, run.attempt,
                                     _drawn(session, f"delay{run.gestures}"))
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


def _drawn(session: Session, purpose: str) -> str:
    """What a draw of the simulated worker is for: a shift's later cycles draw afresh (the same
    gestures every cycle would be no worker), the first draws what a run of one cycle does."""
    return purpose if session.cycle == 1 else f"{purpose}@{session.cycle}"


def _startable(session: Session) -> tuple[str, ...] | None:
    """The first group (in plan order) whose tasks are ready, agents free, and turn come."""
    runs = session.runs
    busy = {r.agent for r in runs.values() if r.status in (Status.RUNNING, Status.AWAITING)}
    best: tuple[tuple[float, int], tuple[str, ...]] | None = None
    for agent in session.order:
        task = session.upcoming(agent)
        if task is None or agent in busy:
            continue
        group = session.groups.get(task, (task,))
        if any(runs[g].blocked for g in group):
            continue
        if any(runs[p].status is not Status.DONE for g in group for p in session.preds[g]):
            continue
        if any(runs[g].agent in busy or session.upcoming(runs[g].agent) != g for g in group):
            continue
        key = (session.allocation.tasks[group[0]][1], session.plan.task_order[group[0]])
        if best is None or key < best[0]:
            best = (key, group)
    return None if best is None else best[1]


def _start_or_reject(session: Session, group: tuple[str, ...]) -> Event:
    """Start the group, unless the simulated worker declines one of its tasks."""
    sim = session.sim
    if sim.enabled and sim.reject_rate > 0:
        for task in group:
            run = session.runs[task]
            if session.plan.agent(run.agent).is_human and not run.accepted:
                if draw(session.seed, task, run.attempt, _drawn(session, "reject")
                        ) < sim.reject_rate:
                    return {"type": "reject", "task": task, "agent": run.agent, "by": "sim"}
    return {"type": "start", "tasks": list(group)}


def replan_event(session: Session, task: str, agent: str) -> Event:
    """Solve the rest with the refused pair forbidden; the event keeps the whole answer."""
    if session.replan is None:
        return {"t": session.clock, "type": "replan_failed", "task": task, "agent": agent,
                "message": "no solver is available to replan"}
    try:
        found = session.replan(session.replan_request())
    except NoReplan as error:  # the solver's word on an impossible request; a bug propagates
        found, why = None, str(error).splitlines()[0] if str(error) else "no feasible plan"
    else:
        why = "no plan exists without it"
    if found is None:
        return {"t": session.clock, "type": "replan_failed", "task": task, "agent": agent,
                "message": f"cannot replan without {agent} doing {task}: {why}"}
    return {"t": session.clock, "type": "replan", "task": task, "agent": agent,
            "reason": "reject", **found.to_event()}
