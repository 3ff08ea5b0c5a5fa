"""What a run carries out: the allocation in force (the plan's at first, a replan's after), and
what a replan is asked and answers.

An `Allocation` is the part of a plan a run can change: which hyperarcs are chosen and where and
when every one of their tasks goes. A replan event carries a whole one, so a replay never runs
the solver.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from compiler.plan.model import Plan
from compiler.solve.problem import Pin


@dataclass(frozen=True)
class Allocation:
    """Which hyperarcs are chosen and where and when every one of their tasks goes."""

    chosen: tuple[str, ...]
    tasks: Mapping[str, Pin]
    """task -> (agent, start, end), read-only (a run's frozen state holds it)"""
    cost: float | None = None
    makespan: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "tasks", MappingProxyType(dict(self.tasks)))

    def to_event(self) -> dict[str, Any]:
        return {"chosen": list(self.chosen),
                "assignment": {t: [a, s, e] for t, (a, s, e) in self.tasks.items()},
                "cost": self.cost, "makespan": self.makespan}

    @staticmethod
    def of_plan(plan: Plan) -> Allocation:
        """The allocation the plan file gives."""
        placed = {t.name: (t.agent, float(t.start), float(t.end)) for t in plan.tasks
                  if t.agent is not None and t.start is not None and t.end is not None}
        chosen = tuple(h.name for h in plan.hyperarcs if h.chosen)
        return Allocation(chosen, placed, plan.objective.cost, plan.objective.makespan)


@dataclass(frozen=True)
class ReplanRequest:
    """What a replan must respect: the work that happened, the pairs refused, the clock."""

    pinned: Mapping[str, Pin]
    forbidden: frozenset[tuple[str, str]]
    release_time: float
    costs: Mapping[str, Mapping[str, float | None]] | None = None
    """Costs to solve with instead of the plan's (the what-if panel's new weights)."""


class NoReplan(ValueError):
    """The solver's answer that no plan exists for a replan request, in its words. The one
    failure a replan turns into a `replan_failed` event: any other error is a bug, and is
    reported as one rather than as "cannot replan"."""


Replan = Callable[[ReplanRequest], Allocation | None]
"""Solve the rest of the plan; None (or NoReplan, with the reason) when no plan exists (the
session says so and waits)."""
