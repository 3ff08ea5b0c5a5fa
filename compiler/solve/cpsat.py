"""CP-SAT: which alternative for each needed node, which agent for each task, when it starts.

The model is compiler.solve.cpsat_model's, one function per constraint; this module runs it.

Lexicographic cost then makespan needs no weighted objective here: the dynamic programme proves the
optimal cost, the model keeps only the *tight* hyperarcs and agents (those some optimal plan uses),
fixes each group's cost, and CP-SAT minimises the makespan alone, starting from a greedy schedule of
the DP's plan. Other objective orders, and `use_dp=False` (the cross-check), use one weighted
objective in which the first level outweighs every value of the second.

Determinism: CP-SAT's parallel search is not deterministic; which of several optimal plans it
returns depends on thread timing. So it runs twice. The first pass, the plain parallel portfolio
(`num_workers` explicit, a fixed seed), proves the optimal value fast. The second builds the same
model with the objective fixed at that value, a feasibility problem, and solves it along a path
that depends on the input alone: a few one-worker searches, each stopped by a deterministic-time
budget, within a bounded share of the time limit (REPRODUCE_SHARE). The answer is then
left-shifted (schedule.left_shift). Same input, same plan, whenever the first pass proves
optimality and the second finds the plan within its share; otherwise the plan says
`reproducible: false`, and its notes say why.

A plan CP-SAT did not give (no answer in time; or INFEASIBLE on a model the greedy plan solves,
which only a bug can cause) is the greedy plan, with status HEURISTIC and the reason in its notes:
never passed off as the solver's.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from functools import partial

from ortools.sat.python import cp_model

from compiler.base.defaults import MAX_SEED
from compiler.solve.cpsat_model import AllocationModel
from compiler.solve.dp import DPResult
from compiler.solve.objectives import OBJECTIVE_KINDS, Objective, ranked
from compiler.solve.problem import Problem
from compiler.solve.raw import Level, RawSolution
from compiler.solve.schedule import Schedule, greedy_schedule, left_shift, makespan_ticks
from compiler.solve.scope import (
    Scope,
    canonical_labels,
    cost_first_scope,
    full_scope,
)


def _serial_horizon(problem: Problem, scope: Scope) -> int:
    """A horizon every plan of the scope fits in: all its tasks one after the other."""
    return problem.release_tick + sum(
        max(problem.options[t][a].ticks for a in agents)
        for t, agents in scope.candidates.items()
    ) + max((e for _, e in problem.pinned_ticks.values()), default=0)


def _longest_task_end(problem: Problem, scope: Scope) -> int:
    """Where the longest task of the scope would end if it started as early as it can."""
    longest = max((problem.options[t][a].ticks for t, agents in scope.candidates.items()
                   for a in agents), default=0)
    pinned = max((e for _, e in problem.pinned_ticks.values()), default=0)
    return max(problem.release_tick, pinned) + longest


def solve_cpsat(problem: Problem, dp: DPResult, objective: tuple[str, ...], *, time_limit: float,
                workers: int, seed: int, deterministic: bool = True, use_dp: bool = True,
                work_limit: float | None = None) -> RawSolution:
    """The allocation and schedule of `problem` (module docstring); `objective`: the levels in
    rank order (compiler.solve.objectives). `work_limit` bounds the main search in CP-SAT's
    deterministic work units too: where it stops then depends on the input alone."""
    started = time.perf_counter()
    kinds, fixed_first = _levels_to_search(objective, use_dp)
    scope, chosen, candidates, greedy = _start(problem, dp, fixed_first, use_dp)
    horizon = _fitting_horizon(problem, scope, greedy) if use_dp else _serial_horizon(
        problem, scope)
    proven = _proven_without_search(problem, dp, kinds, candidates, greedy, horizon) if (
        fixed_first) else None
    if proven is not None:
        return RawSolution(chosen, greedy, "OPTIMAL", proven, time.perf_counter() - started,
                           "dp+list-schedule", True)
    searched = kinds[1:] if fixed_first else kinds
    m, _ = _model(problem, scope, horizon, searched)
    if use_dp:
        m.hint(chosen, canonical_labels(problem, m.classes, greedy))
    remaining = partial(_remaining, started, time_limit)
    limits: dict[str, object] = {} if work_limit is None else {"max_deterministic_time": work_limit}
    solver = _solver(workers, seed, remaining(), **limits)
    name = solver.status_name(solver.solve(m.model))
    method = ("dp+" if use_dp else "") + "cpsat"
    if name in ("INFEASIBLE", "UNKNOWN") and use_dp:
        return _greedy_answer(problem, dp, chosen, greedy, time.perf_counter() - started,
                              kinds, _no_answer(name, time_limit, work_limit))
    if name not in ("OPTIMAL", "FEASIBLE"):
        raise RuntimeError(f"CP-SAT ended with status {name} without a plan to fall back on")
    optimal = name == "OPTIMAL"
    picked, raw = _read(m, solver)
    notes = [] if optimal else [
        f"CP-SAT stopped at the time limit ({time_limit:.3g} s) before proving the optimum: "
        "the plan is the best found, the bound the best proven"]
    reproducible = False
    if optimal and deterministic:
        tighter = len(searched) == 1 and searched[0].bounds_horizon
        value = int(solver.objective_value)
        again, note = _reproducible_pass(
            problem, scope, value if tighter else horizon, searched, value, chosen,
            greedy if use_dp else {}, seed, remaining, time_limit)
        if again is not None:
            (picked, raw), reproducible = again, True
            method += " (reproducible pass)"
        else:
            notes.append(note)
    elif not deterministic:
        notes.append("the reproducible pass was not asked for")
    schedule = left_shift(problem, picked, raw)
    levels = [Level(k.name, k.of_schedule(problem, schedule), _dp_optimum(k, dp), True)
              for k in kinds[:1] if fixed_first] + _searched_levels(
        m, searched, problem, schedule, int(solver.best_objective_bound), optimal, fixed_first)
    return RawSolution(picked, schedule, name, levels, time.perf_counter() - started, method,
                       reproducible, notes)


def _levels_to_search(objective: tuple[str, ...],
                      use_dp: bool) -> tuple[tuple[Objective, ...], bool]:
    """The levels, and whether the DP proves the first one's optimum (then CP-SAT searches
    only the levels after it); when it does not, every level is searched and the objectives
    not ranked break the ties."""
    kinds = ranked(objective)
    if use_dp and kinds[0].dp_optimum is not None:
        return kinds, True
    return ranked(objective + tuple(n for n in OBJECTIVE_KINDS if n not in objective)), False


def _remaining(started: float, time_limit: float) -> float:
    """Seconds CP-SAT may still use: the limit, less a margin for reading the answer."""
    margin = min(0.5, 0.02 * time_limit)
    return max(time_limit - margin - (time.perf_counter() - started), 0.01)


def _start(problem: Problem, dp: DPResult, fixed_first: bool, use_dp: bool
           ) -> tuple[Scope, list[str], Mapping[str, list[str]], Schedule]:
    """The model's scope, the DP's tree, each task's candidate agents and the list schedule of
    the tree (the hint, and the plan when CP-SAT gives none)."""
    scope = cost_first_scope(problem, dp) if fixed_first else full_scope(problem)
    chosen = dp.tree(problem)
    fixed = {t: a for h in chosen for t, a in dp.own[h].agents.items()}
    candidates: Mapping[str, list[str]] = (
        scope.candidates if use_dp else {t: [a] for t, a in fixed.items()}
    )
    return scope, chosen, candidates, greedy_schedule(problem, chosen, candidates, fixed)


def _fitting_horizon(problem: Problem, scope: Scope, greedy: Schedule) -> int:
    """The greedy plan fits in its own makespan; every other optional interval of the scope
    must at least fit on its own, or its empty domain makes the whole model infeasible even
    when the interval is absent (found by hypothesis: a long task of an alternative not taken,
    longer than the greedy plan)."""
    return max(makespan_ticks(problem, greedy), _longest_task_end(problem, scope))


def _reproducible_pass(
    problem: Problem, scope: Scope, horizon: int, levels: tuple[Objective, ...], value: int,
    chosen: list[str], greedy: Schedule, seed: int, remaining: Callable[[], float],
    time_limit: float,
) -> tuple[tuple[list[str], Schedule] | None, str]:
    """`_reproduce` within its share of the time limit; without a plan, the note saying so."""
    share = min(remaining(), max(REPRODUCE_FLOOR, REPRODUCE_SHARE * time_limit))
    until = time.perf_counter() + share

    def budget() -> float:
        return max(min(remaining(), until - time.perf_counter()), 0.01)

    found = _reproduce(problem, scope, horizon, levels, value, chosen, greedy, seed, budget)
    return found, (f"the reproducible pass found no plan of the proven value within its share "
                   f"of the time limit ({share:.1f} s): the plan is the first pass's, optimal "
                   "but not reproducible (another run may return another optimal plan)")


def _no_answer(name: str, time_limit: float, work_limit: float | None) -> str:
    """Why the plan is the list schedule of the DP's tree: the greedy plan is a solution of the
    model, so INFEASIBLE can only be a bug (ours or CP-SAT's); UNKNOWN means no plan within the
    time limit. Either way the plan says so (status HEURISTIC, and why)."""
    if name != "UNKNOWN":
        why = (f"CP-SAT answered {name} on a model that has a plan (the list schedule of the "
               "cost-optimal tree): a bug in rolecast or in OR-Tools, please report it")
    else:
        why = (f"CP-SAT found no plan within the time limit ({time_limit:.3g} s"
               + (f", work limit {work_limit:g}" if work_limit is not None else "") + ")")
    return (f"{why}; the plan is the list schedule of the DP's cost-optimal tree, its makespan "
            "not optimised")


def _dp_optimum(kind: Objective, dp: DPResult) -> int:
    assert kind.dp_optimum is not None
    return kind.dp_optimum(dp)


def _proven_without_search(
    problem: Problem, dp: DPResult, kinds: tuple[Objective, ...],
    candidates: Mapping[str, list[str]], greedy: Schedule, horizon: int,
) -> list[Level] | None:
    """The levels of the DP's plan, list-scheduled, when they are proven optimal without CP-SAT:
    the first level alone (the DP's optimum), or a second level whose bound the list schedule
    meets; None when a search is needed."""
    first = Level(kinds[0].name, _dp_optimum(kinds[0], dp), _dp_optimum(kinds[0], dp), True)
    if len(kinds) == 1:
        return [first]
    second = kinds[1]
    bound = None if second.greedy_proof is None else second.greedy_proof(
        problem, dp, candidates, horizon)
    if len(kinds) > 2 or bound is None:
        return None
    return [first, Level(second.name, second.of_schedule(problem, greedy), bound, True)]


def _searched_levels(
    m: AllocationModel, searched: tuple[Objective, ...], problem: Problem, schedule: Schedule,
    best: int, optimal: bool, after_fixed: bool,
) -> list[Level]:
    """The levels CP-SAT searched, with the bounds its answer proves: the best bound of the
    weighted objective, divided by the first searched level's weight, bounds that level; a
    later level is proven only with the whole objective (OPTIMAL). `after_fixed`: the search
    came after a level the DP fixed; its first level is then proven only by CP-SAT's OPTIMAL
    (the plan's status and notes say what CP-SAT said), else also by a bound it meets."""
    weights = _weights(m, searched)
    levels = []
    for index, kind in enumerate(searched):
        value = kind.of_schedule(problem, schedule)
        if index == 0:
            bound = best // weights[0] + kind.constant(m)
            if after_fixed:
                levels.append(Level(kind.name, value, max(bound, 0), optimal))
            else:
                levels.append(Level(kind.name, value, bound, optimal or bound == value))
        else:
            levels.append(Level(kind.name, value, value if optimal else None, optimal))
    return levels


_SET_TIMES = cp_model.FIXED_SEARCH
_RESTARTS = cp_model.PORTFOLIO_WITH_QUICK_RESTART_SEARCH
REPRODUCE_PASSES: tuple[tuple[bool, bool, dict[str, object]], ...] = (
    (True, True, {"search_branching": _SET_TIMES, "max_deterministic_time": 0.05}),
    (False, True, {"search_branching": _RESTARTS, "max_deterministic_time": 0.25}),
    (True, False, {"max_deterministic_time": 0.25}),
    (True, True, {"search_branching": _RESTARTS, "max_deterministic_time": 0.25}),
    (False, False, {"max_deterministic_time": 1.0}),
    (True, False, {"max_deterministic_time": 1.0}),
    (True, True, {"search_branching": _RESTARTS, "max_deterministic_time": 1.0}),
)
"""The reproducible pass's searches, tried in turn until one finds the known optimum: (start
from the greedy plan's hint?, set times first?, parameters). Each runs one worker with a fixed
seed and stops on a deterministic-time budget (CP-SAT's work units: the same on every machine,
though one unit took from 4 to 13 s of wall time on the instances of bench/), so which pass
succeeds, and the plan it returns, depend on the input alone. The hint is the greedy plan, longer
than the optimum: on 200-hyperarc instances it led most searches to a plan at once, on the
Brandimarte job shop (bench/brandimarte.py) it misled every one, where the same search without it
took 0.1 s; so the passes alternate. Measured on bench/'s instances, the first success came at
most 0.7 work units and 6 s in (docs/performance.md)."""
REPRODUCE_SHARE = 0.25
"""The reproducible pass gets at most this share of the time limit (at least REPRODUCE_FLOOR s,
at most what is left): past it, an optimal plan that is not reproducible is the better answer
than one that arrives at the time limit."""
REPRODUCE_FLOOR = 2.0


def _weights(m: AllocationModel, levels: tuple[Objective, ...]) -> list[int]:
    """Each level's weight in one weighted objective: a level outweighs every value the levels
    after it can take together (the last weighs 1)."""
    weights = [1] * len(levels)
    for i in range(len(levels) - 2, -1, -1):
        weights[i] = weights[i + 1] * (levels[i + 1].largest(m) + 1)
    return weights


def _model(problem: Problem, scope: Scope, horizon: int,
           levels: tuple[Objective, ...]) -> tuple[AllocationModel, cp_model.LinearExprT]:
    """The model and its objective: the searched levels as one weighted sum whose each level
    outweighs every value of the ones after it (one level: that level alone)."""
    m = AllocationModel(problem, scope, horizon)
    goal: cp_model.LinearExpr | None = None
    for kind, weight in zip(levels, _weights(m, levels), strict=True):
        term = kind.expression(m) if weight == 1 else kind.expression(m) * weight
        goal = term if goal is None else goal + term
    assert goal is not None
    m.model.minimize(goal)
    return m, goal


def _solver(workers: int, seed: int, seconds: float, **params: object) -> cp_model.CpSolver:
    if not 0 <= seed <= MAX_SEED:
        # CP-SAT takes a 32-bit seed (a TypeError deep inside it otherwise); the language and
        # the plan's verifier bound it, so this is a caller's bug, said plainly.
        raise ValueError(f"the solver's seed must be 0 to {MAX_SEED}, not {seed}")
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = workers
    solver.parameters.random_seed = seed
    solver.parameters.max_time_in_seconds = seconds
    for key, value in params.items():
        setattr(solver.parameters, key, value)
    return solver


def _read(m: AllocationModel, solver: cp_model.CpSolver) -> tuple[list[str], Schedule]:
    picked = [a for a in m.scope.hyperarcs
              if a in m.scope.mandatory or solver.boolean_value(m.vars.chosen[a])]
    raw: Schedule = {}
    for arc in picked:
        for task in m.problem.graph.hyperarcs[arc].tasks:
            if task in m.vars.assign:
                agent = next(a for a, lit in m.vars.assign[task].items()
                             if solver.boolean_value(lit))
            else:
                agent = m.scope.candidates[task][0]
            raw[task] = (agent, solver.value(m.vars.start[task]))
    return picked, raw


def _reproduce(
    problem: Problem, scope: Scope, horizon: int, levels: tuple[Objective, ...], value: int,
    chosen: list[str], greedy: Schedule, seed: int, budget: Callable[[], float],
) -> tuple[list[str], Schedule] | None:
    """The same optimum found again by a search whose path depends on the input alone.

    The fast parallel search proves the optimal value, but which of the optimal plans it returns
    depends on thread timing. With the value known, a fresh model that demands it is a pure
    feasibility problem, and the searches of REPRODUCE_PASSES find a plan that depends on the
    input alone: some with the scheduling heuristic "set times" (each task, in task order, at its
    earliest start), the others CP-SAT's own. None if the budget (wall clock) ran out first (the
    caller then keeps the first answer, which is not reproducible).
    """
    # One worker each: the search path then depends on the input alone.
    for hinted, set_times, params in REPRODUCE_PASSES:
        m, goal = _model(problem, scope, horizon, levels)
        m.model.add(goal == value)
        if greedy and hinted:
            m.hint(chosen, canonical_labels(problem, m.classes, greedy))
        if set_times:
            order = sorted((t for t in m.vars.start if t not in problem.pinned),
                           key=problem.task_index.__getitem__)
            m.model.add_decision_strategy([m.vars.start[t] for t in order],
                                          cp_model.CHOOSE_LOWEST_MIN, cp_model.SELECT_MIN_VALUE)
        solver = _solver(1, seed, budget(), **params)
        name = solver.status_name(solver.solve(m.model))
        if name in ("OPTIMAL", "FEASIBLE"):
            return _read(m, solver)
        if solver.wall_time >= solver.parameters.max_time_in_seconds * 0.99:
            return None
    return None


def _greedy_answer(
    problem: Problem, dp: DPResult, chosen: list[str], greedy: Schedule, wall: float,
    kinds: tuple[Objective, ...], why: str,
) -> RawSolution:
    """The list schedule of the DP's tree, each level bounded only where the DP proves it."""
    levels = []
    for kind in kinds:
        value = kind.of_schedule(problem, greedy)
        bound = None if kind.dp_optimum is None else kind.dp_optimum(dp)
        levels.append(Level(kind.name, value, bound, bound == value))
    return RawSolution(chosen, greedy, "HEURISTIC", levels, wall, "dp+list-schedule", False,
                       [why])
