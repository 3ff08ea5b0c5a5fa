"""Replanning during a run: the rest of the plan solved again, with the work that happened pinned.

`SolverReplan` re-solves with CP-SAT from the plan file alone: the plan carries its whole AND/OR
graph and cost table (`Plan.graph`, `Plan.cost_table`). Its imports happen in `prepare()`, on
the first call at the latest: a run that never replans never loads OR-Tools, and a dashboard can
prepare in a background thread.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from compiler.base.defaults import REPLAN_TIME_LIMIT
from compiler.cost.table import AgentTaskCost, CostTable
from compiler.execution.allocation import Allocation, NoReplan, ReplanRequest
from compiler.plan.model import Plan


class SolverReplan:
    """A `Replan` that re-solves with CP-SAT from the plan file alone (no spec needed)."""

    def __init__(self, plan: Plan, *, time_limit: float = REPLAN_TIME_LIMIT) -> None:
        self.plan = plan
        self.time_limit = time_limit
        self._ready: tuple[Any, CostTable] | None = None

    def prepare(self) -> tuple[Any, CostTable]:
        """The plan's graph and cost table, and the solver loaded (the slow part)."""
        if self._ready is None:
            from compiler.solve import api  # noqa: F401  (the import is the slow part)

            self._ready = (self.plan.graph(), self.plan.cost_table())
        return self._ready

    def __call__(self, request: ReplanRequest) -> Allocation | None:
        from compiler.solve.api import solve
        from compiler.solve.errors import NoFeasiblePlan

        graph, costs = self.prepare()
        if request.costs is not None:
            costs = with_totals(costs, request.costs)
        solver = self.plan.solver
        try:
            found = solve(
                graph, costs, objective=tuple(solver.objective), time_limit=self.time_limit,
                workers=solver.workers, seed=solver.seed, pinned=dict(request.pinned),
                forbidden=set(request.forbidden), release_time=request.release_time,
            )
        except NoFeasiblePlan as error:
            first = error.diagnostics[0].message if error.diagnostics else "no feasible plan"
            raise NoReplan(first) from None
        return Allocation(
            tuple(found.chosen),
            {t: (a.agent, a.start, a.end) for t, a in found.assignment.items()},
            found.cost, found.makespan,
        )


def with_totals(costs: CostTable, totals: Mapping[str, Mapping[str, float | None]]
                ) -> CostTable:
    """The cost table with other totals (a what-if's re-weighted costs), each infinite one with
    a reason."""
    rows: dict[str, dict[str, AgentTaskCost]] = {}
    for task, row in costs.costs.items():
        rows[task] = {}
        for agent, entry in row.items():
            total = totals.get(task, {}).get(agent, entry.total)
            rows[task][agent] = entry if total == entry.total else entry.model_copy(
                update={"total": total, "reason": entry.reason or (
                    "infinite with the what-if weights" if total is None else None)})
    return CostTable(costs=rows)
