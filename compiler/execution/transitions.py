"""The one transition function of a run: what each event does to the state, for a live event and
for a logged one replayed alike (so a resumed run is the uninterrupted one).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from compiler.execution.allocation import Allocation
from compiler.execution.events import Event, ReplayError, Status, TaskRun, number

if TYPE_CHECKING:
    from compiler.execution.session import Session


def apply(session: Session, event: Event) -> None:
    """Move the clock to the event, integrating fatigue up to it, then let it change the state."""
    t = float(event["t"])
    if t < session.clock - 1e-9:
        raise ReplayError(f"event {event.get('n')} goes back in time ({t} < {session.clock})")
    session.fatigue_track.commit(t)
    session.clock = t
    session.now = max(session.now, t)
    session.forget_next()
    kind = event["type"]
    handler = _HANDLERS.get(kind)
    if handler is None:
        raise ReplayError(f"unknown event type '{kind}'")
    handler(session, event)


def _run(session: Session, event: Event, *allowed: Status) -> TaskRun:
    task = event.get("task")
    run = session.runs.get(task) if isinstance(task, str) else None
    if run is None or (allowed and run.status not in allowed):
        state = "not in the plan" if run is None else run.status.value
        raise ReplayError(f"event {event.get('n')} ({event['type']}) on {task}: {state}")
    return run


def _on_start(session: Session, event: Event) -> None:
    for task in event["tasks"]:
        run = _run(session, {**event, "task": task}, Status.PENDING)
        run.status, run.start, run.attempt = Status.RUNNING, session.clock, run.attempt + 1
        run.gestures, run.gesture_base, run.end = 0, None, None


def _on_done(session: Session, event: Event) -> None:
    run = _run(session, event, Status.RUNNING, Status.AWAITING)
    run.status, run.end = Status.DONE, session.clock


def _on_await(session: Session, event: Event) -> None:
    run = _run(session, event, Status.RUNNING)
    run.status, run.end, run.gesture_base = Status.AWAITING, session.clock, session.clock


def _on_ack(session: Session, event: Event) -> None:
    run = _run(session, event, Status.RUNNING, Status.AWAITING)
    run.status, run.end = Status.DONE, session.clock


def _on_warn(session: Session, event: Event) -> None:
    run = _run(session, event, Status.AWAITING)
    run.gestures += 1
    run.gesture_base = session.clock
    session.messages.append(f"⚠ {event['message']}")


def _on_reject(session: Session, event: Event) -> None:
    run = _run(session, event, Status.PENDING, Status.RUNNING, Status.AWAITING)
    task = event["task"]
    if run.status is not Status.PENDING:  # the group it started with goes back, too
        for peer in session.groups.get(task, (task,)):
            peer_run = session.runs[peer]
            peer_run.status, peer_run.start, peer_run.end = Status.PENDING, None, None
    else:
        run.attempt += 1
    session.forbidden.add((task, event["agent"]))
    session.replan_pending = (task, event["agent"])
    session.messages.append(f"✗ {event['agent']} declined {task}")


def _on_replan(session: Session, event: Event) -> None:
    session.replan_pending = None
    for agent, betas in (event.get("weights") or {}).items():
        session.weights[agent] = dict(betas)
    session.set_allocation(Allocation.from_event(event))
    session.messages.append(f"↻ replanned ({event.get('reason', 'reject')}): cost "
                            f"{number(event.get('cost'))}, makespan "
                            f"{number(event.get('makespan'))}")


def _on_replan_failed(session: Session, event: Event) -> None:
    session.replan_pending = None
    task, agent = event["task"], event["agent"]
    session.forbidden.discard((task, agent))
    session.runs[task].blocked = True
    session.messages.append(f"⚠ {event['message']}; {task} waits for {agent} (press a to accept)")


def _on_accept(session: Session, event: Event) -> None:
    run = _run(session, event, Status.PENDING)
    run.blocked, run.accepted = False, True


def _on_end(session: Session, event: Event) -> None:
    session.finished = True
    shift = f" (the shift's {session.cycles} cycles)" if session.cycles > 1 else ""
    session.messages.append(f"✓ assembly done at {session.clock:.1f} s{shift}")


def _on_cycle(session: Session, event: Event) -> None:
    """A cycle of a shift is done and the next starts (Session.next_cycle)."""
    index = event.get("index")
    if index != session.cycle + 1 or session.cycle >= session.cycles or not all(
            r.status is Status.DONE for r in session.runs.values()):
        raise ReplayError(f"event {event.get('n')} starts cycle {index} while cycle "
                          f"{session.cycle} of {session.cycles} is under way")
    session.messages.append(f"✓ cycle {session.cycle} of {session.cycles} done at "
                            f"{session.clock:.1f} s; cycle {index} starts")
    session.next_cycle()


def _on_stop(session: Session, event: Event) -> None:
    """The run was stopped here: nothing changes but the clock (set by `apply`)."""


_HANDLERS: dict[str, Callable[[Session, Event], None]] = {
    "start": _on_start, "done": _on_done, "await": _on_await, "ack": _on_ack, "warn": _on_warn,
    "reject": _on_reject, "replan": _on_replan, "replan_failed": _on_replan_failed,
    "accept": _on_accept, "end": _on_end, "stop": _on_stop, "cycle": _on_cycle,
}
"""Every event type a run log holds, and what it does."""
