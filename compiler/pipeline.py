"""The whole pipeline, stage after stage: spec -> graph -> models -> dexterity -> costs -> plan.

Each stage is its own module; this one only runs them in order and reports progress, so the CLI,
the dashboard and the tests all compile a spec the same way.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from compiler.agents import AgentBodies
from compiler.andor.graph import AndOrGraph, build_graph
from compiler.andor.load import load_spec
from compiler.bodies.agents import LoadedAgent, load_agent_models
from compiler.cost import CostBuilder, build_costs
from compiler.cost_table import CostTable
from compiler.language.spec import Spec
from compiler.plan import Plan, build_plan
from compiler.reach.cache import ReachCache
from compiler.reach.pool import reachability
from compiler.reach.problem import ReachResult, reach_problems
from compiler.solve import Pin, Recost, Solution, TimedSequence, solve

Progress = Callable[[str, int, int], None]
"""progress(stage, done, total)"""


@dataclass
class Analysis:
    """Everything the cost stage knows: what the solver and the plan are built from."""

    spec: Spec
    graph: AndOrGraph
    agents: dict[str, LoadedAgent]
    reach: dict[tuple[str, str], ReachResult]
    costs: CostTable
    builder: CostBuilder


def analyse(
    path: str | os.PathLike[str],
    *,
    workers: int | None = None,
    use_cache: bool = True,
    progress: Progress | None = None,
    include: Iterable[str | os.PathLike[str]] = (),
) -> Analysis:
    """Parse, check, load the agents' models, compute reachability and the cost table.

    `include`: folders besides the spec's own that its imports may come from (--include)."""
    spec = load_spec(path, include)
    graph = build_graph(spec)
    agents = load_agent_models(spec)
    problems = reach_problems(spec, agents)
    cache = ReachCache() if use_cache else None

    def reach_progress(done: int, total: int) -> None:
        if progress is not None:
            progress("reachability", done, total)

    reach = reachability(problems, workers=workers, cache=cache, progress=reach_progress)
    bodies = AgentBodies(spec, agents, reach)
    if progress is not None:
        progress("costs", 0, 1)
    costs, builder = build_costs(spec, graph, bodies)
    if progress is not None:
        progress("costs", 1, 1)
    return Analysis(spec, graph, agents, reach, costs, builder)


def default_plan_path(spec_path: str | os.PathLike[str]) -> Path:
    """`NAME.plan.json` next to the spec."""
    path = Path(spec_path)
    return path.with_name(path.name.removesuffix(".asm") + ".plan.json")


def _recost(analysis: Analysis) -> Recost | None:
    """With accumulated fatigue, a task's cost depends on what its agent did before it, and on
    how long it rested in between.

    The solver calls this with each agent's tasks and their times in the plan it found; V is
    carried from task to task and recovers while the agent waits (eq. 4), so the costs are the
    plan's own. The solver iterates until the plan it finds is its answer to those costs
    (compiler.solve.api.solve).
    """
    if analysis.spec.settings.fatigue != "accumulated":
        return None

    def recost(sequences: TimedSequence) -> CostTable:
        return analysis.builder.recost(analysis.costs, sequences)

    return recost


def solve_analysis(
    analysis: Analysis,
    *,
    solver: str | None = None,
    time_limit: float | None = None,
    pinned: Mapping[str, Pin] | None = None,
    forbidden: Iterable[tuple[str, str]] | None = None,
    release_time: float = 0.0,
    costs: CostTable | None = None,
) -> Solution:
    """The allocation and schedule of an analysed spec (CP-SAT unless told otherwise)."""
    chosen_solver = solver or analysis.spec.settings.solver
    assert chosen_solver in ("cpsat", "astar")
    return solve(
        analysis.graph,
        costs or analysis.costs,
        analysis.spec.settings,
        solver=chosen_solver,  # type: ignore[arg-type]
        time_limit=time_limit,
        pinned=pinned,
        forbidden=forbidden,
        release_time=release_time,
        recost=_recost(analysis),
    )


def compile_spec(
    path: str | os.PathLike[str],
    *,
    workers: int | None = None,
    use_cache: bool = True,
    solver: str | None = None,
    time_limit: float | None = None,
    progress: Progress | None = None,
    include: Iterable[str | os.PathLike[str]] = (),
) -> tuple[Analysis, Solution, Plan]:
    """The whole pipeline: the analysis, the solver's answer and the plan built from them."""
    analysis = analyse(path, workers=workers, use_cache=use_cache, progress=progress,
                       include=include)
    if progress is not None:
        progress("allocation", 0, 1)
    solution = solve_analysis(analysis, solver=solver, time_limit=time_limit)
    if progress is not None:
        progress("allocation", 1, 1)
    plan = build_plan(analysis.spec, analysis.graph, analysis.costs, solution,
                      analysis.builder)
    return analysis, solution, plan
