"""The solver's answer in the units of the spec: seconds, and the true costs of the cost table.

A `Solution` is what `solve()` returns and what the plan is built from (compiler.plan.build): the
chosen hyperarcs, every task's agent and times, the objective with each level's bound, and the
numbers behind the choice (each hyperarc's own and subtree cost, why one is blocked).
"""

from __future__ import annotations

from collections.abc import Callable

from compiler.base.choices import FatigueMode, Objective, PlanStatus, SolverName
from compiler.base.levels import ObjectiveLevel
from compiler.base.models import Model
from compiler.cost.table import CostTable
from compiler.solve.problem import COST_RESOLUTION

TimedSequence = dict[str, list[tuple[str, float, float]]]
"""agent -> (task, start, end) of the tasks it does, by start time (s)."""
Recost = Callable[[TimedSequence], CostTable]


class Assignment(Model):
    """One task's agent and times in a solution."""

    agent: str
    start: float
    """s"""
    end: float
    """s"""
    pinned: bool = False
    """Done or running when this plan was made: kept as it happened."""


class Solution(Model):
    solver: SolverName
    status: PlanStatus
    """OPTIMAL: every level of the objective is proven optimal. FEASIBLE: a plan, not proven
    optimal (`notes` says why). HEURISTIC: CP-SAT gave no plan; this is the greedy list schedule
    of the DP's cost-optimal tree (`notes` says why), its makespan not optimised."""
    method: str
    chosen: list[str]
    """The chosen hyperarcs, in the graph's order."""
    assignment: dict[str, Assignment]
    """Every task of a chosen hyperarc."""
    cost: float
    makespan: float
    objective: list[Objective]
    levels: list[ObjectiveLevel]
    wall_s: float
    reproducible: bool
    """Same input, same plan: the solve ended with a proof before the time limit."""
    workers: int
    seed: int
    costs: CostTable
    """The costs this solution is measured with (with accumulated fatigue: the recomputed ones)."""
    hyperarc_cost: dict[str, float | None]
    """Own tasks' cost: as assigned if chosen, at their cheapest if not; None if blocked."""
    subtree_cost: dict[str, float | None]
    """The cheapest plan for the hyperarc's node that uses this hyperarc (own + children)."""
    blocked: dict[str, str]
    """Why a hyperarc cannot be used (its cost is None)."""
    fatigue: FatigueMode = "independent"
    iterations: int = 1
    converged: bool = True
    converged_reason: str | None = None
    """With accumulated fatigue and converged False: why the plan and its costs may not agree."""
    time_resolution: float
    cost_resolution: float = COST_RESOLUTION
    notes: list[str] = []
    """Why the plan is less than proven optimal and reproducible, in words (empty: it is both)."""

    @property
    def bound(self) -> float | None:
        return self.levels[0].bound if self.levels else None

    @property
    def gap(self) -> float | None:
        return self.levels[0].gap if self.levels else None

    def timed_sequences(self) -> TimedSequence:
        """agent -> (task, start, end) by start time (the argument recost() receives)."""
        order = {t: i for i, t in enumerate(self.costs.costs)}
        result: TimedSequence = {}
        for task, a in sorted(self.assignment.items(),
                              key=lambda kv: (kv[1].start, order.get(kv[0], 0))):
            result.setdefault(a.agent, []).append((task, a.start, a.end))
        return result

    def schedule_key(self) -> tuple[tuple[str, tuple[tuple[str, int, int], ...]], ...]:
        """The plan's choices as a comparable value: every agent's tasks with their times."""
        tick = self.time_resolution
        return tuple(sorted(
            (agent, tuple((t, round(start / tick), round(end / tick)) for t, start, end in rows))
            for agent, rows in self.timed_sequences().items()))
