"""The whole pipeline, stage after stage: spec -> graph -> models -> dexterity -> costs -> plan.

Each stage is its own package; this module only runs them in order and reports progress, so the
CLI, the dashboard and the tests all compile a spec the same way: `analyse` (the cost stage's
analysis, compiler.cost.analysis) then `solve_analysis` then the plan (compiler.plan.build).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path

from compiler.andor.load import Loaded
from compiler.base.choices import SolverName
from compiler.cost.accumulated import FatigueState
from compiler.cost.accumulated import recost as recost_along
from compiler.cost.analysis import Analysis, Progress, analyse
from compiler.cost.table import CostTable
from compiler.plan.build import build_plan
from compiler.plan.model import Plan
from compiler.solve.api import solve
from compiler.solve.problem import Pin
from compiler.solve.solution import Recost, Solution, TimedSequence


def default_plan_path(spec_path: str | os.PathLike[str]) -> Path:
    """`NAME.plan.json` next to the spec."""
    path = Path(spec_path)
    return path.with_name(path.name.removesuffix(".asm") + ".plan.json")


def _recost(analysis: Analysis, initial: FatigueState | None = None) -> Recost | None:
    """With accumulated fatigue, a task's cost depends on what its agent did before it, and on
    how long it rested in between.

    The solver calls this with each agent's tasks and their times in the plan it found; V is
    carried from task to task and recovers while the agent waits (eq. 4), so the costs are the
    plan's own. The solver iterates until the plan it finds is its answer to those costs
    (compiler.solve.api.solve). `initial`: the fatigue each agent starts with (a cycle of a
    shift), instead of rest.
    """
    if initial is None and analysis.spec.settings.fatigue != "accumulated":
        return None

    def recost(sequences: TimedSequence) -> CostTable:
        return recost_along(analysis.builder, analysis.costs, sequences, initial)

    return recost


def solve_analysis(
    analysis: Analysis,
    *,
    solver: SolverName | None = None,
    time_limit: float | None = None,
    pinned: Mapping[str, Pin] | None = None,
    forbidden: Iterable[tuple[str, str]] | None = None,
    release_time: float = 0.0,
    costs: CostTable | None = None,
    initial_fatigue: FatigueState | None = None,
) -> Solution:
    """The allocation and schedule of an analysed spec (CP-SAT unless told otherwise).

    `initial_fatigue`: every agent's fatigue joints at time 0 (a cycle of a shift). The costs
    are then carried along the plan's own schedule from that state, whatever the spec's
    `fatigue` setting (a state to start from means fatigue is carried), and the first round
    prices every task as if its agent started it in that state."""
    settings = analysis.spec.settings
    if initial_fatigue is not None:
        settings = settings.model_copy(update={"fatigue": "accumulated"})
        if costs is None:
            costs = recost_along(analysis.builder, analysis.costs, {}, initial_fatigue)
    return solve(
        analysis.graph,
        costs or analysis.costs,
        settings,
        solver=solver or settings.solver,
        time_limit=time_limit,
        pinned=pinned,
        forbidden=forbidden,
        release_time=release_time,
        recost=_recost(analysis, initial_fatigue),
    )


def compile_spec(
    source: str | os.PathLike[str] | Loaded,
    *,
    workers: int | None = None,
    use_cache: bool = True,
    solver: SolverName | None = None,
    time_limit: float | None = None,
    progress: Progress | None = None,
    include: Iterable[str | os.PathLike[str]] = (),
) -> tuple[Analysis, Solution, Plan]:
    """The whole pipeline: the analysis, the solver's answer and the plan built from them.

    `source`: the spec's path, or the spec already loaded (then not read again)."""
    analysis = analyse(source, workers=workers, use_cache=use_cache, progress=progress,
                       include=include)
    if progress is not None:
        progress("allocation", 0, 1)
    solution = solve_analysis(analysis, solver=solver, time_limit=time_limit)
    if progress is not None:
        progress("allocation", 1, 1)
    plan = build_plan(analysis.spec, analysis.graph, analysis.costs, solution,
                      analysis.builder)
    return analysis, solution, plan


__all__ = ["Analysis", "Progress", "analyse", "compile_spec", "default_plan_path", "solve_analysis"]
