"""What a key means for the task under the cursor: pure functions of a Session and the selection.

`a` acknowledges the selected task when it waits for a gesture (or a worker's running task, or
a blocked one), else the oldest gesture awaited; `r` declines the selected task when it is a
worker's still to do, else the worker's current or next task; tab walks the tasks in the order
they run. The app only forwards the answer to the Session.
"""

from __future__ import annotations

from compiler.execution.events import Status
from compiler.execution.session import Session

SPEEDS = (0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0)
"""The speeds `+` and `-` step through (simulated seconds per real second)."""


def _is_workers(session: Session, task: str) -> bool:
    agent = session.agent_of(task)
    return agent is not None and session.plan.agent(agent).is_human


def ack_target(session: Session, selected: str | None) -> str | None:
    """The task `a` acknowledges (None: whichever the Session waits for first)."""
    task = selected
    wants = task is not None and (session.is_blocked(task) or (
        session.status(task) is Status.AWAITING and session.gesture_by.get(task)) or (
        session.status(task) is Status.RUNNING and _is_workers(session, task)))
    return task if wants else None


def reject_target(session: Session, selected: str | None) -> str | None:
    """The task `r` declines (None: the worker's current or next task)."""
    task = selected
    mine = task is not None and session.status(task) not in (None, Status.DONE) and (
        _is_workers(session, task))
    return task if mine else None


def task_after(session: Session, selected: str | None, direction: int) -> str:
    """The task tab (1) or shift+tab (-1) moves to: by planned start, then plan order."""
    placed = session.allocation.tasks
    order = sorted(session.plan.task_order, key=lambda t: (
        placed[t][1] if t in placed else float("inf"), session.plan.task_order[t]))
    at = order.index(selected) if selected in order else -1
    return order[(at + direction) % len(order)]


def faster(speed: float) -> float:
    return next((s for s in SPEEDS if s > speed), speed)


def slower(speed: float) -> float:
    return next((s for s in reversed(SPEEDS) if s < speed), speed)
