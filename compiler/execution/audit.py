"""A logged event checked against the run before it is replayed (`rolecast run --resume`).

A run log is a file, and a file can be edited. Every event a run makes by itself (a start, a
task's end, the simulated worker's gesture or warning, a cycle, the end) is a function of the
state and of the log header's seed and worker simulation (compiler.execution.clockwork), so a
replay computes it again and takes the logged one only when the two are the same event: a log
whose seed or simulation was changed, or whose times were moved, is refused at the first event
that differs, instead of resuming a run that never happened. What a person did (a key's
gesture, a decline, an adopted what-if, a stop) and a replan's answer (the solver's, which a
replay does not run again) cannot be recomputed; they are checked for what they can be: a
finite time not before the clock, a known source, a replan only where one was due.
"""

from __future__ import annotations

import json
import math
from typing import Any

from compiler.execution import clockwork, transitions
from compiler.execution.events import Event
from compiler.execution.state import RunContext, RunState

SOURCES = ("sim", "manual")
"""Who an event's `by` may name: the simulated worker, or a person at the keys."""
BY_ITSELF = frozenset({"start", "await", "done", "warn", "cycle", "end"})
"""Event types only the run itself makes."""


def _plain(event: Event) -> Any:
    """The event as its log line reads it back (JSON numbers, lists), without its number."""
    return json.loads(json.dumps({k: v for k, v in event.items() if k != "n"}))


def logged_event_problem(context: RunContext, state: RunState, event: Event) -> str | None:
    """Why the logged `event` cannot be the run's next one (None: it can)."""
    t = event.get("t")
    if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t) or t < 0:
        return f"its time {t!r} is not a finite number of seconds from 0"
    by = event.get("by")
    if by is not None and by not in SOURCES:
        return f"'by' is {by!r}, none of {', '.join(SOURCES)}"
    shape = transitions.shape_problem(event)
    if shape is not None:
        return shape
    kind = event.get("type")
    if state.replan_pending is not None:
        task, agent = state.replan_pending
        if kind in ("replan", "replan_failed") and (event.get("task"), event.get("agent")) == (
                task, agent):
            return None
        return f"a replan without {agent} doing {task} was due, not a {kind!r}"
    if kind in ("replan", "replan_failed"):
        if kind == "replan" and event.get("reason") == "what-if":
            return None
        return f"a {kind} where no task was declined"
    if kind in BY_ITSELF or by == "sim":
        expected = clockwork.next_event(context, state)
        if expected is None or _plain(expected) != _plain(event):
            return (f"the run makes {_shown(expected)} here, not {_shown(event)} (a log edited "
                    "by hand, or another seed or worker simulation)")
    return None


def _shown(event: Event | None) -> str:
    if event is None:
        return "no event by itself"
    words = [str(event.get("type"))]
    for key in ("task", "tasks", "by", "index"):
        if key in event:
            words.append(f"{key} {event[key]}")
    t = event.get("t")
    if isinstance(t, int | float) and not isinstance(t, bool):
        words.append(f"at {t:.3f} s")
    return "'" + " ".join(words) + "'"
