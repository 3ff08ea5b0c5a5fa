"""What a run is made of: its events, the state of each task, and the simulated worker.

Every change of a run's state is an event, one line of the run log: `n` (its number), `t`
(simulated s), `type`, and what it concerns. The simulated worker's randomness is drawn from a
hash of (seed, task, attempt, purpose), never from a sequential generator, so a run resumed from
any prefix of its log produces exactly the events the uninterrupted run would.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from typing import Any, Protocol

Event = dict[str, Any]
"""One line of the run log: `n` (its number), `t` (simulated s), `type`, and what it concerns."""


class EventSink(Protocol):
    """Where a Session writes each event before applying it (the run log)."""

    def append(self, event: Mapping[str, Any]) -> None: ...


class Status(str, Enum):
    PENDING = "pending"
    """not started: waiting for its predecessors, its agent, or its turn"""
    RUNNING = "running"
    AWAITING = "awaiting"
    """its duration is over; it waits for a worker's gesture"""
    DONE = "done"


@dataclass(frozen=True)
class WorkerSim:
    """The simulated worker: gestures after the nominal duration, sometimes late, sometimes not.

    Part of a run's identity (written in the log's header), because it decides the events.
    """

    enabled: bool = True
    """False with --manual: a person acknowledges."""
    delay: float = 2.0
    """s: a gesture comes up to this long after the task's nominal end (uniform)."""
    miss_rate: float = 0.05
    """Chance that a gesture is not recognised; the worker repeats it after the warning."""
    reject_rate: float = 0.0
    """Chance that the worker declines a task when it is presented."""
    timeout: float = 15.0
    """s without a gesture before the session warns."""

    def to_dict(self) -> dict[str, Any]:
        return {"enabled": self.enabled, "delay": self.delay, "miss_rate": self.miss_rate,
                "reject_rate": self.reject_rate, "timeout": self.timeout}

    @staticmethod
    def from_dict(data: Mapping[str, Any]) -> WorkerSim:
        """A simulation read back from a log's header, within the bounds a run can end with
        (ValueError otherwise): a worker who misses every gesture never finishes a headless run,
        a delay of 1e300 s never comes."""
        if not isinstance(data, Mapping):
            raise ValueError("not an object")
        sim = WorkerSim(**{k: data[k] for k in ("enabled", "delay", "miss_rate", "reject_rate",
                                                 "timeout") if k in data})
        if not isinstance(sim.enabled, bool):
            raise ValueError(f"enabled {sim.enabled!r} is not true or false")
        for name, (low, high) in SIM_BOUNDS.items():
            value = getattr(sim, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not (
                    low <= value <= high) or (name == "timeout" and value == 0):
                raise ValueError(f"{name} {value!r} is not from {low:g} to {high:g}")
        return sim


SIM_BOUNDS: dict[str, tuple[float, float]] = {
    "delay": (0.0, 600.0), "miss_rate": (0.0, 0.9), "reject_rate": (0.0, 0.9),
    "timeout": (0.0, 3600.0),
}
"""What a log's worker simulation may hold: s for the delay and the timeout (more than zero);
chances below 1 for a missed gesture and a declined task, so that a simulated run ends."""


class ActionError(ValueError):
    """A person's action that does not fit the state (acknowledging a task nobody waits for)."""


class ReplayError(ValueError):
    """A logged event that does not fit the state: the log is not this plan's run."""


@dataclass(frozen=True)
class TaskRun:
    """Where one task of the allocation being run stands (a transition replaces it whole)."""

    agent: str
    duration: float
    status: Status = Status.PENDING
    start: float | None = None
    end: float | None = None
    attempt: int = 0
    gestures: int = 0
    """gestures tried and missed in the current wait (warnings given)"""
    gesture_base: float | None = None
    blocked: bool = False
    accepted: bool = False


PRIORITY = {"replan": 0, "replan_failed": 0, "done": 1, "await": 1, "ack": 1, "warn": 2,
            "reject": 3, "start": 3, "cycle": 4, "end": 4}
"""Which of several events due at one time comes first (then the task's place in the plan)."""


def draw(seed: int, task: str, attempt: int, purpose: str) -> float:
    """A uniform number in [0, 1) that depends on its arguments only (no generator state)."""
    digest = hashlib.sha256(f"{seed}\x1f{task}\x1f{attempt}\x1f{purpose}".encode()).digest()
    return int.from_bytes(digest[:8], "big") / 2.0**64


def number(value: object) -> str:
    """A cost or a makespan in a message: three decimals, `-` when there is none."""
    return f"{float(value):.3f}" if isinstance(value, int | float) else "-"
