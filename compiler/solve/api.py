"""`solve()`: the one entry point the compiler, the CLI and the execution stage call.

It reads the problem once, proves feasibility (or explains why not) with the dynamic programme,
runs the chosen solver, and returns a `Solution` in the units of the spec: seconds and the true,
unscaled costs of the cost table. It never prints.

Accumulated fatigue (settings.fatigue == 'accumulated'): a task's cost then depends on what its
agent did before, and on how long it rested since, which no cost table can hold in advance. The
caller supplies `recost(sequence) -> CostTable`, where `sequence` maps every agent to the tasks it
does, in the order it does them, each with the start and end the plan gives it; the table it
returns must give, for those (task, agent) pairs, the costs with the fatigue carried along that
schedule (recovery while the agent waits, eq. 4), and for every other pair the cost the caller
wants the next round to assume (the effort stage's choice: the independent cost).
The solver iterates to a consistent plan: solve with a table, recompute the costs of the plan found
along its own times, solve again with the recomputed table, until a round returns the plan it was
given (converged: the plan is the solver's answer to the very costs that describe it) or a plan
comes back or `max_iterations` rounds have run (not converged, with the reason in
`Solution.converged_reason`; the plan returned is then the best of the rounds by the recomputed
costs). Either way every cost the returned plan reports is recomputed along its own schedule.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from functools import partial
from typing import NamedTuple

from compiler.andor.graph import AndOrGraph
from compiler.base import defaults
from compiler.base.choices import SOLVERS, Objective, PlanStatus, SolverName
from compiler.base.diagnostics import Diagnostic
from compiler.base.levels import ObjectiveLevel
from compiler.cost.table import CostTable
from compiler.language.spec import Settings
from compiler.solve.astar import solve_astar
from compiler.solve.cpsat import solve_cpsat
from compiler.solve.dp import DPResult, explain, run_dp
from compiler.solve.errors import NoFeasiblePlan
from compiler.solve.objectives import Objective as ObjectiveKind
from compiler.solve.objectives import objective as objective_kind
from compiler.solve.objectives import ranked, with_tie_breaks
from compiler.solve.problem import Pin, Problem, build_problem
from compiler.solve.raw import RawSolution
from compiler.solve.solution import Assignment, Recost, Solution


def solve(
    graph: AndOrGraph,
    costs: CostTable,
    settings: Settings | None = None,
    *,
    objective: Sequence[Objective] | None = None,
    solver: SolverName | None = None,
    time_limit: float | None = None,
    workers: int = defaults.CPSAT_WORKERS,
    seed: int | None = None,
    pinned: Mapping[str, Pin] | None = None,
    forbidden: Iterable[tuple[str, str]] | None = None,
    release_time: float = 0.0,
    recost: Recost | None = None,
    deterministic: bool = True,
    use_dp: bool = True,
    max_iterations: int = 8,
    work_limit: float | None = None,
) -> Solution:
    """Choose alternatives, agents and start times; keyword arguments override `settings`.

    pinned: tasks done or running, (agent, start, end), kept as they are; forbidden: (task, agent)
    pairs never to use (a worker rejected the task); release_time: nothing new starts before it.
    use_dp=False solves the plain CP-SAT model without the DP's help (for cross-checks).
    work_limit bounds CP-SAT's main search in its deterministic work units too, so that where a
    search cut short stops depends on the input, not on the machine's load.
    Raises NoFeasiblePlan (with explanations), ValueError for inconsistent pins.
    """
    order = tuple(objective or (settings.objective if settings else defaults.OBJECTIVE))
    kinds = ranked(order)
    name = solver or (settings.solver if settings else defaults.SOLVER)
    if name not in SOLVERS:
        raise ValueError(f"unknown solver '{name}'")
    limit = time_limit if time_limit is not None else (
        settings.time_limit if settings else defaults.TIME_LIMIT)
    rng = seed if seed is not None else (settings.seed if settings else defaults.SEED)
    fatigue = settings.fatigue if settings else "independent"

    once = partial(_once, graph, name=name, order=order, workers=workers, seed=rng,
                   pinned=pinned, forbidden=forbidden, release_time=release_time,
                   deterministic=deterministic, use_dp=use_dp, work_limit=work_limit)
    if fatigue != "accumulated":
        return once(costs, limit)
    if recost is None:
        raise ValueError("accumulated fatigue needs a recost(sequence) callback")

    return _converge(once, costs, recost, graph, kinds, limit, pinned, release_time,
                     max_iterations)


def _once(
    graph: AndOrGraph, table: CostTable, budget: float, *, name: str, order: tuple[str, ...],
    workers: int, seed: int, pinned: Mapping[str, Pin] | None,
    forbidden: Iterable[tuple[str, str]] | None, release_time: float, deterministic: bool,
    use_dp: bool, work_limit: float | None,
) -> Solution:
    """One solve of one cost table within `budget` seconds."""
    begun = time.perf_counter()
    problem = build_problem(graph, table, pinned=pinned, forbidden=forbidden,
                            release_time=release_time)
    dp = run_dp(problem)
    if not dp.feasible:
        raise NoFeasiblePlan(explain(problem, dp))
    left = max(budget - (time.perf_counter() - begun), 0.05)
    if name == "astar":
        raw = solve_astar(problem, time_limit=left)
    else:
        raw = solve_cpsat(problem, dp, with_tie_breaks(order), time_limit=left, workers=workers,
                          seed=seed, deterministic=deterministic, use_dp=use_dp,
                          work_limit=work_limit)
    found = _solution(problem, dp, raw, order, name, workers, seed)
    return found.model_copy(update={"wall_s": time.perf_counter() - begun})


def _converge(
    once: Callable[[CostTable, float], Solution], costs: CostTable, recost: Recost,
    graph: AndOrGraph, kinds: tuple[ObjectiveKind, ...], limit: float,
    pinned: Mapping[str, Pin] | None, release_time: float, max_iterations: int,
) -> Solution:
    """Accumulated fatigue: solve, recompute the costs along the plan found, solve again, until
    a round returns the plan it was given (module docstring)."""
    started = time.perf_counter()
    table = costs
    keys: list[tuple[tuple[str, tuple[tuple[str, int, int], ...]], ...]] = []
    measured: list[Solution] = []
    reason: str | None = None
    repeatable = True
    """every round's solve was reproducible, so the best of the rounds is too"""
    for iteration in range(1, max_iterations + 1):
        found = once(table, max(limit - (time.perf_counter() - started), 0.1))
        repeatable = repeatable and found.reproducible
        key = found.schedule_key()
        if keys and keys[-1] == key:
            # The solver's answer to the costs of the plan it was given is that plan: its costs
            # (this round's table, recomputed along its own times) describe it.
            return found.model_copy(update={
                "fatigue": "accumulated", "iterations": iteration, "converged": True,
                "wall_s": time.perf_counter() - started,
            })
        cycled = key in keys
        keys.append(key)
        table = recost(found.timed_sequences())
        again = _recosted(graph, table, found, pinned, release_time)
        if again is not None:
            measured.append(again)
        if cycled:
            reason = (f"the solve came back to a plan of an earlier round after {iteration} "
                      "rounds: the recomputed costs of each plan favour another; the plan kept "
                      "is the best of the rounds by its costs recomputed along its own times")
            break
    else:
        reason = (f"{max_iterations} rounds without a plan that is the solver's answer to its own "
                  "recomputed costs; the plan kept is the best of the rounds by its costs "
                  "recomputed along its own times")
    if not measured:
        raise NoFeasiblePlan([Diagnostic(
            graph.nodes[graph.goal].span,
            "with accumulated fatigue every plan found asks some agent for a task it can no "
            "longer do",
            ("lower the loads or durations, or add agents",),
        )])
    best = min(measured, key=lambda s: tuple(kind.of(s) for kind in kinds))
    why = (f"with accumulated fatigue the costs depend on the plan, and the rounds of solving and "
           f"recomputing them did not converge: {reason}; no solver bounded these recomputed "
           "costs, so no bound or gap is proven")
    return best.model_copy(update={
        "fatigue": "accumulated", "iterations": len(keys), "converged": False,
        "converged_reason": reason, "wall_s": time.perf_counter() - started,
        "notes": [why], "reproducible": repeatable,
    })


class _Totals(NamedTuple):
    cost: float
    makespan: float


def _solution(
    problem: Problem, dp: DPResult, raw: RawSolution, order: tuple[str, ...], name: str,
    workers: int, seed: int,
) -> Solution:
    graph, table = problem.graph, problem.costs
    assignment: dict[str, Assignment] = {}
    for task in graph.tasks:
        if task not in raw.schedule:
            continue
        agent, tick = raw.schedule[task]
        if task in problem.pinned:
            _, start, end = problem.pinned[task]
            assignment[task] = Assignment(agent=agent, start=start, end=end, pinned=True)
        else:
            start = problem.seconds(tick)
            assignment[task] = Assignment(agent=agent, start=start,
                                          end=start + table.duration(task, agent))
    cost = math.fsum(table.cost(t, a.agent) for t, a in assignment.items())
    makespan = max((a.end for a in assignment.values()), default=problem.release)
    chosen = set(raw.chosen)
    levels = _levels(problem, raw, order, _Totals(cost, makespan))
    own_cost, blocked = _hyperarc_costs(problem, dp, set(raw.chosen), assignment)
    if raw.status == "HEURISTIC":
        status: PlanStatus = "HEURISTIC"
    else:
        status = "OPTIMAL" if all(lv.optimal for lv in levels) else "FEASIBLE"
    return Solution(
        solver="astar" if name == "astar" else "cpsat",
        status=status,
        method=raw.method,
        chosen=[a for a in graph.hyperarcs if a in chosen],
        assignment=assignment,
        cost=cost,
        makespan=makespan,
        objective=[objective_kind(o).name for o in order],
        levels=levels,
        wall_s=raw.wall_s,
        reproducible=raw.reproducible,
        workers=workers,
        seed=seed,
        costs=table,
        hyperarc_cost=own_cost,
        subtree_cost={a: dp.arc_cost.get(a) for a in graph.hyperarcs},
        blocked=blocked,
        time_resolution=problem.tick,
        notes=list(raw.notes),
    )


def _levels(problem: Problem, raw: RawSolution, order: tuple[str, ...],
            totals: _Totals) -> list[ObjectiveLevel]:
    """The ranked levels in the spec's units, each with its proven bound and gap."""
    levels = []
    for level in raw.levels:
        if level.name not in order:
            continue
        kind = objective_kind(level.name)
        value = kind.of(totals)
        if level.optimal:
            bound: float | None = value
        elif level.bound is None:
            bound = None
        else:
            bound = min(level.bound * kind.resolution(problem), value)
        gap = None if bound is None else (0.0 if value == 0 else (value - bound) / abs(value))
        levels.append(ObjectiveLevel(name=kind.name, value=value, bound=bound, gap=gap,
                                     optimal=level.optimal))
    return levels


def _hyperarc_costs(
    problem: Problem, dp: DPResult, chosen: set[str], assignment: Mapping[str, Assignment],
) -> tuple[dict[str, float | None], dict[str, str]]:
    """Each hyperarc's own cost (as assigned where chosen, the DP's best elsewhere) and why
    each one that cannot be chosen cannot."""
    graph, table = problem.graph, problem.costs
    own_cost: dict[str, float | None] = {}
    blocked: dict[str, str] = {}
    for arc_name, arc in graph.hyperarcs.items():
        if arc_name in chosen:
            own_cost[arc_name] = math.fsum(table.cost(t, assignment[t].agent) for t in arc.tasks)
        else:
            own_cost[arc_name] = dp.own[arc_name].cost
        if dp.own[arc_name].blocked:
            blocked[arc_name] = "; ".join(d.message for d in dp.own[arc_name].blocked)
        elif dp.arc_cost.get(arc_name) is None:
            blocked[arc_name] = "a child cannot be made, or the choice would discard done work"
    return own_cost, blocked


def _recosted(
    graph: AndOrGraph, table: CostTable, found: Solution, pinned: Mapping[str, Pin] | None,
    release_time: float,
) -> Solution | None:
    """The same plan at the same times measured with the table recomputed along those times, no
    longer proven optimal; None when the recomputed costs make one of its assignments impossible.

    A table that changed a duration would move the times the costs were recomputed along, so
    that is refused rather than re-timed silently."""
    if any(table.cost(t, a.agent) == math.inf for t, a in found.assignment.items()):
        return None
    for task, a in found.assignment.items():
        if not a.pinned and abs(table.duration(task, a.agent) - (a.end - a.start)) > 1e-9:
            raise ValueError(f"recost changed the duration of '{task}' on '{a.agent}'")
    problem = build_problem(graph, table, pinned=pinned, release_time=release_time)
    schedule = {t: (a.agent, round(a.start / problem.tick)) for t, a in found.assignment.items()}
    raw = RawSolution(found.chosen, schedule, "FEASIBLE", [], found.wall_s, found.method, False)
    fresh = _solution(problem, run_dp(problem), raw, tuple(found.objective), found.solver,
                      found.workers, found.seed)
    levels = [
        ObjectiveLevel(name=lv.name, value=objective_kind(lv.name).of(fresh), bound=None,
                       gap=None, optimal=False)
        for lv in found.levels
    ]
    return fresh.model_copy(update={"status": "FEASIBLE", "levels": levels})
