"""CP-SAT: which alternative for each needed node, which agent for each task, when it starts.

The model, in the paper's words: a Boolean per hyperarc, exactly one alternative for each needed
node (the goal is needed, and so is every child of a chosen hyperarc); per task a start and an end,
and an optional interval per (task, agent) for the pairs of finite cost, exactly one present when
the task's hyperarc is chosen; no overlap per agent; stages in order, children before the first
stage of the join that uses them, the tasks of a `together` group at one start on distinct agents.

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
from dataclasses import dataclass, field

from ortools.sat.python import cp_model

from compiler.solve.dp import DPResult
from compiler.solve.problem import Problem
from compiler.solve.schedule import (
    Schedule,
    critical_path_bound,
    greedy_schedule,
    left_shift,
    makespan_ticks,
)
from compiler.solve.scope import (
    Scope,
    canonical_labels,
    cost_first_scope,
    full_scope,
    identical_agents,
)

Lit = cp_model.IntVar


@dataclass
class Level:
    name: str
    """'cost' (integer steps) or 'makespan' (ticks)"""
    value: int
    bound: int | None
    optimal: bool


@dataclass
class RawSolution:
    chosen: list[str]
    schedule: Schedule
    status: str
    levels: list[Level]
    wall_s: float
    method: str
    reproducible: bool
    notes: list[str] = field(default_factory=list)
    """Why the answer is less than a proven, reproducible optimum, in words for the user."""


class _Variables:
    """The solver variables, by the names the paper gives their meaning."""

    def __init__(self) -> None:
        self.chosen: dict[str, Lit] = {}
        self.start: dict[str, Lit] = {}
        self.end: dict[str, Lit] = {}
        self.assign: dict[str, dict[str, Lit]] = {}
        self.intervals: dict[str, list[cp_model.IntervalVar]] = {}
        """agent -> what it does: the (task, agent) intervals and its busy blocks."""
        self.does: dict[str, list[cp_model.IntervalVar]] = {}
        """task -> its (task, agent) intervals, one present when its hyperarc is chosen."""
        self.makespan: Lit | None = None
        self.needed: dict[str, Lit] = {}
        self.used: list[tuple[Lit, str, list[str]]] = []
        """(literal, agent, tasks): the agent does one of these tasks (symmetry breaking)."""


class AllocationModel:
    def __init__(self, problem: Problem, scope: Scope, horizon: int) -> None:
        self.problem = problem
        self.scope = scope
        self.horizon = horizon
        self.model = cp_model.CpModel()
        self.vars = _Variables()
        self._cost_terms: list[tuple[Lit, int]] = []
        self.cost_constant = 0
        """The integer cost of the tasks whose agent no choice can change (cost_expr omits it)."""
        _add_hyperarc_choice(self)
        _add_task_variables(self)
        _add_no_overlap(self)
        _add_stage_order(self)
        _add_children_first(self)
        _add_together(self)
        _add_makespan(self)
        _add_group_costs(self)
        _add_shared_capacity(self)
        self.classes = identical_agents(problem, scope)
        _add_agent_symmetry(self)

    def enforce(self, constraint: cp_model.Constraint, hyperarc: str) -> None:
        if hyperarc not in self.scope.mandatory:
            constraint.only_enforce_if(self.vars.chosen[hyperarc])

    def cost_expr(self) -> cp_model.LinearExpr:
        """The plan's integer cost, less the constant part (fixed tasks) no choice can change."""
        lits = [x for x, _ in self._cost_terms]
        return cp_model.LinearExpr.weighted_sum(lits, [c for _, c in self._cost_terms])

    def max_cost(self) -> int:
        return sum(
            max(self.problem.options[t][a].steps for a in agents)
            for t, agents in self.scope.candidates.items()
        )

    def hint(self, chosen: list[str], schedule: Schedule) -> None:
        """A complete hint: the plan, and the tasks it does not use parked at its end."""
        v, problem, chosen_set = self.vars, self.problem, set(chosen)
        span = makespan_ticks(problem, schedule)
        for arc, lit in v.chosen.items():
            self.model.add_hint(lit, arc in chosen_set)
        made = {problem.graph.hyperarcs[a].makes for a in chosen}
        for node, lit in v.needed.items():
            self.model.add_hint(lit, node in made)
        for task, by_agent in v.assign.items():
            agent = schedule[task][0] if task in schedule else None
            for a, lit in by_agent.items():
                self.model.add_hint(lit, a == agent)
        for task, start_var in v.start.items():
            if task in problem.pinned:
                continue
            if task in schedule:
                agent, start = schedule[task]
                end = start + problem.duration_ticks(task, agent)
            else:
                start = end = span
            self.model.add_hint(start_var, start)
            self.model.add_hint(v.end[task], end)
        for lit, agent, tasks in v.used:
            self.model.add_hint(lit, any(schedule.get(t, ("", 0))[0] == agent for t in tasks))
        assert v.makespan is not None
        self.model.add_hint(v.makespan, span)


def _add_hyperarc_choice(m: AllocationModel) -> None:
    """Exactly one alternative per needed node; the goal is needed; children of chosen arcs too."""
    graph, scope, v = m.problem.graph, m.scope, m.vars
    for arc in scope.hyperarcs:
        if arc not in scope.mandatory:
            v.chosen[arc] = m.model.new_bool_var(f"chosen[{arc}]")
    for arc in sorted(m.problem.forced):
        if arc in v.chosen:
            m.model.add(v.chosen[arc] == 1)
    in_scope = set(scope.hyperarcs)
    parents: dict[str, list[str]] = {}
    for arc in scope.hyperarcs:
        for child in graph.hyperarcs[arc].children:
            parents.setdefault(child, []).append(arc)
    for name, node in graph.nodes.items():
        alternatives = [a for a in node.hyperarcs if a in in_scope]
        if not alternatives or all(a in scope.mandatory for a in alternatives):
            continue
        picked = sum(1 if a in scope.mandatory else v.chosen[a] for a in alternatives)
        users = parents.get(name, [])
        if name == graph.goal or any(p in scope.mandatory for p in users):
            m.model.add(picked == 1)
            continue
        needed = v.needed[name] = m.model.new_bool_var(f"needed[{name}]")
        m.model.add(picked == needed)
        for parent in users:
            m.model.add_implication(v.chosen[parent], needed)
        m.model.add(needed <= sum(v.chosen[p] for p in users))


def _add_task_variables(m: AllocationModel) -> None:
    """Start and end per task, one optional interval per allowed agent, one agent if chosen.

    An optional interval is built as start + fixed size (its end an expression of its start), never
    with the task's end variable: OR-Tools 9.15 proves models infeasible that have a solution when
    an optional interval with an end variable of its own sits in a no-overlap or a cumulative
    after two precedences (the minimal model is tests/test_cpsat_bug.py). The task's end is tied
    to the present interval by one linear equation instead, which says the same.
    """
    problem, scope, v = m.problem, m.scope, m.vars
    for agent in problem.agents:
        v.intervals[agent] = []
    for arc in scope.hyperarcs:
        for task in problem.graph.hyperarcs[arc].tasks:
            agents = scope.candidates[task]
            if task in problem.pinned:
                start, end = problem.pinned_ticks[task]
                v.start[task] = m.model.new_constant(start)
                v.end[task] = m.model.new_constant(end)
                m.cost_constant += problem.options[task][agents[0]].steps
                continue
            v.start[task] = m.model.new_int_var(problem.release_tick, m.horizon, f"start[{task}]")
            v.end[task] = m.model.new_int_var(problem.release_tick, m.horizon, f"end[{task}]")
            ticks = {a: problem.options[task][a].ticks for a in agents}
            if arc in scope.mandatory and len(agents) == 1:
                (agent,) = agents
                interval = m.model.new_interval_var(
                    v.start[task], ticks[agent], v.end[task], f"do[{task},{agent}]")
                v.intervals[agent].append(interval)
                v.does[task] = [interval]
                m.cost_constant += problem.options[task][agent].steps
                continue
            v.assign[task] = {a: m.model.new_bool_var(f"assign[{task},{a}]") for a in agents}
            lits = v.assign[task]
            v.does[task] = []
            for agent in agents:
                interval = m.model.new_optional_fixed_size_interval_var(
                    v.start[task], ticks[agent], lits[agent], f"do[{task},{agent}]")
                v.intervals[agent].append(interval)
                v.does[task].append(interval)
                m._cost_terms.append((lits[agent], problem.options[task][agent].steps))
            m.model.add(sum(lits.values()) == (1 if arc in scope.mandatory else v.chosen[arc]))
            m.model.add(v.end[task] == v.start[task] + sum(ticks[a] * lits[a] for a in agents))


def _add_no_overlap(m: AllocationModel) -> None:
    """One task at a time per agent; pinned work enters as the agent's busy blocks."""
    for agent, blocks in m.problem.busy().items():
        for start, end in blocks:
            m.vars.intervals[agent].append(
                m.model.new_fixed_size_interval_var(start, end - start, f"busy[{agent},{start}]"))
    for intervals in m.vars.intervals.values():
        if len(intervals) > 1:
            m.model.add_no_overlap(intervals)


def _add_stage_order(m: AllocationModel) -> None:
    """Stage i+1 of a hyperarc starts after all of stage i has ended (unconditional: when the
    hyperarc is not chosen its tasks have no agent, no length, and may sit anywhere)."""
    graph, v, pinned = m.problem.graph, m.vars, m.problem.pinned
    for arc in m.scope.hyperarcs:
        stages = graph.hyperarcs[arc].stages
        for earlier, later in zip(stages, stages[1:], strict=False):
            for before in (t for g in earlier for t in g):
                for after in (t for g in later for t in g):
                    if not (before in pinned and after in pinned):
                        m.model.add(v.end[before] <= v.start[after])


def _add_children_first(m: AllocationModel) -> None:
    """The last tasks of a child's chosen alternative end before the join's first stage starts."""
    graph, v, pinned = m.problem.graph, m.vars, m.problem.pinned
    in_scope = set(m.scope.hyperarcs)
    for arc in m.scope.hyperarcs:
        parent = graph.hyperarcs[arc]
        for child in parent.children:
            for alternative in graph.nodes[child].hyperarcs:
                if alternative not in in_scope:
                    continue
                for before in graph.hyperarcs[alternative].last_tasks:
                    for after in parent.first_tasks:
                        if before in pinned and after in pinned:
                            continue
                        m.enforce(m.model.add(v.end[before] <= v.start[after]), alternative)


def _add_together(m: AllocationModel) -> None:
    """One start for the whole group, and no agent twice in it."""
    graph, v = m.problem.graph, m.vars
    for arc in m.scope.hyperarcs:
        for stage in graph.hyperarcs[arc].stages:
            for group in stage:
                if len(group) < 2 or all(t in m.problem.pinned for t in group):
                    continue
                for task in group[1:]:
                    m.model.add(v.start[task] == v.start[group[0]])
                for agent in m.problem.agents:
                    lits = [v.assign[t][agent] for t in group if agent in v.assign.get(t, {})]
                    fixed = sum(
                        1 for t in group
                        if t not in v.assign and m.scope.candidates[t] == [agent]
                    )
                    if len(lits) + fixed > 1:
                        m.model.add(sum(lits) + fixed <= 1)


def _add_makespan(m: AllocationModel) -> None:
    """The makespan is the end of the goal's join: every other task of a plan precedes it."""
    graph, v, problem = m.problem.graph, m.vars, m.problem
    low = max([problem.release_tick] + [e for _, e in problem.pinned_ticks.values()])
    v.makespan = m.model.new_int_var(min(low, m.horizon), m.horizon, "makespan")
    for arc in graph.nodes[graph.goal].hyperarcs:
        if arc not in v.chosen and arc not in m.scope.mandatory:
            continue
        for task in graph.hyperarcs[arc].last_tasks:
            m.enforce(m.model.add(v.makespan >= v.end[task]), arc)


def _add_group_costs(m: AllocationModel) -> None:
    """Cost first: each group of a chosen hyperarc at its least cost (singles are tight already)."""
    v, options = m.vars, m.problem.options
    for group, least in m.scope.group_cost.items():
        arc = m.problem.graph.tasks[group[0]].hyperarc
        terms: list[cp_model.LinearExprT] = []
        constant = 0
        for task in group:
            if task in v.assign:
                terms.extend(options[task][a].steps * lit for a, lit in v.assign[task].items())
            else:
                constant += options[task][m.scope.candidates[task][0]].steps
        if arc in m.scope.mandatory:
            m.model.add(sum(terms) + constant == least)
        else:
            m.model.add(sum(terms) + constant == least * v.chosen[arc])


def _add_shared_capacity(m: AllocationModel) -> None:
    """Redundant: tasks that only a set S of agents can do never run more than |S| at a time.

    No-overlap per agent with optional intervals does not see that two identical cobots share
    one queue of work; this cumulative does, and gives CP-SAT the load bound it needs to prove a
    makespan (measured: without it the bound stalls far below the load of the busiest pair).
    One interval per task, whatever agent does it, is what makes the bound strong (one optional
    interval per agent instead left 11-19 % gaps on the 200-hyperarc pairs of bench/). Built so
    that CP-SAT 9.15's bug (_add_task_variables) cannot bite: a task of one duration on all its
    agents gets start + that size; a task of a hyperarc that must be chosen gets its length as a
    variable (a mandatory interval may end on a variable); only a task of an optional hyperarc
    whose agents differ in duration enters through its per-agent intervals, exactly one of which
    is present when its hyperarc is chosen.
    """
    v, graph = m.vars, m.problem.graph
    sets = {frozenset(c) for c in m.scope.candidates.values() if len(c) > 1}
    for agents in sorted(sets, key=lambda s: sorted(s)):
        members = [t for t, c in m.scope.candidates.items()
                   if set(c) <= agents and t not in m.problem.pinned]
        if len(members) <= len(agents):
            continue
        intervals: list[cp_model.IntervalVar] = []
        for task in members:
            arc = graph.tasks[task].hyperarc
            lengths = {m.problem.options[task][a].ticks for a in m.scope.candidates[task]}
            mandatory = arc in m.scope.mandatory
            if len(lengths) == 1:
                size = lengths.pop()
                intervals.append(
                    m.model.new_fixed_size_interval_var(v.start[task], size, f"share[{task}]")
                    if mandatory else m.model.new_optional_fixed_size_interval_var(
                        v.start[task], size, v.chosen[arc], f"share[{task}]"))
            elif mandatory:
                length = m.model.new_int_var(min(lengths), max(lengths), f"length[{task}]")
                m.model.add(length == v.end[task] - v.start[task])
                intervals.append(m.model.new_interval_var(v.start[task], length, v.end[task],
                                                          f"share[{task}]"))
            else:
                intervals.extend(v.does[task])
        m.model.add_cumulative(intervals, [1] * len(intervals), len(agents))


def _add_agent_symmetry(m: AllocationModel) -> None:
    """Of two identical agents, the first to get a task (in task order) is the earlier one.

    Value precedence (Law and Lee): it keeps one plan of every set of plans that differ only by
    swapping identical agents, which the search would otherwise have to refute one by one.
    """
    v = m.vars
    order = m.problem.task_index
    for agents in m.classes:
        for first, second in zip(agents, agents[1:], strict=False):
            tasks = sorted((t for t, lits in v.assign.items() if first in lits and second in lits),
                           key=order.__getitem__)
            if not tasks:
                continue
            m.model.add(v.assign[tasks[0]][second] == 0)
            used = v.assign[tasks[0]][first]
            for previous, task in zip(tasks, tasks[1:], strict=False):
                if previous != tasks[0]:
                    grown = m.model.new_bool_var(f"used[{first},{previous}]")
                    v.used.append((grown, first, tasks[: tasks.index(previous) + 1]))
                    m.model.add_bool_or([~grown, used, v.assign[previous][first]])
                    m.model.add_implication(used, grown)
                    m.model.add_implication(v.assign[previous][first], grown)
                    used = grown
                m.model.add_implication(v.assign[task][second], used)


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


def solve_cpsat(
    problem: Problem,
    dp: DPResult,
    objective: tuple[str, ...],
    *,
    time_limit: float,
    workers: int,
    seed: int,
    deterministic: bool = True,
    use_dp: bool = True,
    work_limit: float | None = None,
) -> RawSolution:
    """The allocation and schedule of `problem` (module docstring).

    `work_limit` bounds the main search in CP-SAT's deterministic work units as well as in
    seconds: where it stops then depends on the input alone, not on the machine's load (the
    benchmarks and the tests that need a search cut short use it)."""
    started = time.perf_counter()
    cost_first = objective[0] == "cost"
    scope = full_scope(problem) if not (use_dp and cost_first) else cost_first_scope(problem, dp)
    chosen = dp.tree(problem)
    fixed = {t: a for h in chosen for t, a in dp.own[h].agents.items()}
    candidates: Mapping[str, list[str]] = (
        scope.candidates if use_dp else {t: [a] for t, a in fixed.items()}
    )
    greedy = greedy_schedule(problem, chosen, candidates, fixed)
    if use_dp:
        # The greedy plan fits in its own makespan; every other optional interval of the scope
        # must at least fit on its own, or its empty domain makes the whole model infeasible
        # even when the interval is absent (found by hypothesis: a long task of an alternative
        # not taken, longer than the greedy plan).
        horizon = max(makespan_ticks(problem, greedy), _longest_task_end(problem, scope))
        if objective == ("cost",):
            return RawSolution(chosen, greedy, "OPTIMAL",
                               [Level("cost", dp.optimum, dp.optimum, True)],
                               time.perf_counter() - started, "dp+list-schedule", True)
        if cost_first:
            bound = critical_path_bound(problem, dp.allowed, candidates)
            if bound >= horizon:
                return RawSolution(
                    chosen, greedy, "OPTIMAL",
                    [Level("cost", dp.optimum, dp.optimum, True),
                     Level("makespan", horizon, bound, True)],
                    time.perf_counter() - started, "dp+list-schedule", True,
                )
    else:
        horizon = _serial_horizon(problem, scope)
    mode = "makespan" if use_dp and cost_first else ("cost" if cost_first else "weighted")
    m, goal = _model(problem, scope, horizon, mode)
    if use_dp:
        m.hint(chosen, canonical_labels(problem, m.classes, greedy))

    def remaining() -> float:
        """Seconds CP-SAT may still use: the limit, less a margin for reading the answer."""
        margin = min(0.5, 0.02 * time_limit)
        return max(time_limit - margin - (time.perf_counter() - started), 0.01)

    limits: dict[str, object] = {} if work_limit is None else {"max_deterministic_time": work_limit}
    solver = _solver(workers, seed, remaining(), **limits)
    name = solver.status_name(solver.solve(m.model))
    method = ("dp+" if use_dp else "") + "cpsat"
    if name in ("INFEASIBLE", "UNKNOWN") and use_dp:
        # The greedy plan is a solution of this model, so INFEASIBLE can only be a bug (ours or
        # CP-SAT's); UNKNOWN means no plan within the time limit. Either way the plan is the
        # greedy one, and it says so: status HEURISTIC, and why.
        why = (f"CP-SAT answered {name} on a model that has a plan (the list schedule of the "
               "cost-optimal tree): a bug in rolecast or in OR-Tools, please report it"
               if name != "UNKNOWN" else
               f"CP-SAT found no plan within the time limit ({time_limit:.3g} s"
               + (f", work limit {work_limit:g}" if work_limit is not None else "") + ")")
        return _greedy_answer(problem, dp, chosen, greedy, time.perf_counter() - started,
                              cost_first, f"{why}; the plan is the list schedule of the "
                              "DP's cost-optimal tree, its makespan not optimised")
    if name not in ("OPTIMAL", "FEASIBLE"):
        raise RuntimeError(f"CP-SAT ended with status {name} without a plan to fall back on")
    optimal = name == "OPTIMAL"
    best = int(solver.best_objective_bound)
    picked, raw = _read(m, solver)
    notes: list[str] = []
    if not optimal:
        notes.append(f"CP-SAT stopped at the time limit ({time_limit:.3g} s) before proving the "
                     "optimum: the plan is the best found, the bound the best proven")
    reproducible = False
    if optimal and deterministic:
        value = int(solver.objective_value)
        share = min(remaining(), max(REPRODUCE_FLOOR, REPRODUCE_SHARE * time_limit))
        until = time.perf_counter() + share

        def budget() -> float:
            return max(min(remaining(), until - time.perf_counter()), 0.01)

        again = _reproduce(problem, scope, value if mode == "makespan" else horizon, mode,
                           value, chosen, greedy if use_dp else {}, workers, seed, budget)
        if again is not None:
            picked, raw = again
            reproducible = True
            method += " (reproducible pass)"
        else:
            notes.append(f"the reproducible pass found no plan of the proven value within its "
                         f"share of the time limit ({share:.1f} s): the plan is the first "
                         "pass's, optimal but not reproducible (another run may return another "
                         "optimal plan)")
    elif not deterministic:
        notes.append("the reproducible pass was not asked for")
    schedule = left_shift(problem, picked, raw)
    span = makespan_ticks(problem, schedule)
    cost = sum(problem.options[t][a].steps for t, (a, _) in schedule.items())
    if mode == "makespan":
        levels = [Level("cost", cost, dp.optimum, True),
                  Level("makespan", span, max(best, 0), optimal)]
    elif mode == "cost":
        cost_bound = best // (horizon + 1) + m.cost_constant
        levels = [Level("cost", cost, cost_bound, optimal or cost_bound == cost),
                  Level("makespan", span, span if optimal else None, optimal)]
    else:
        span_bound = best // (m.max_cost() + 1)
        levels = [Level("makespan", span, span_bound, optimal or span_bound == span),
                  Level("cost", cost, cost if optimal else None, optimal)]
    return RawSolution(picked, schedule, name, levels, time.perf_counter() - started, method,
                       reproducible, notes)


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


def _model(problem: Problem, scope: Scope, horizon: int,
           mode: str) -> tuple[AllocationModel, cp_model.LinearExprT]:
    """The model and its objective: the makespan alone (cost fixed by the DP), or one weighted
    sum whose first level outweighs every value of the second."""
    m = AllocationModel(problem, scope, horizon)
    assert m.vars.makespan is not None
    makespan = m.vars.makespan
    goal: cp_model.LinearExprT
    if mode == "makespan":
        goal = makespan
    elif mode == "cost":
        goal = m.cost_expr() * (horizon + 1) + makespan
    else:
        goal = makespan * (m.max_cost() + 1) + m.cost_expr()
    m.model.minimize(goal)
    return m, goal


def _solver(workers: int, seed: int, seconds: float, **params: object) -> cp_model.CpSolver:
    if not 0 <= seed <= 2**31 - 1:
        # CP-SAT takes a 32-bit seed (a TypeError deep inside it otherwise); the language and
        # the plan's verifier bound it, so this is a caller's bug, said plainly.
        raise ValueError(f"the solver's seed must be 0 to {2**31 - 1}, not {seed}")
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
    problem: Problem, scope: Scope, horizon: int, mode: str, value: int, chosen: list[str],
    greedy: Schedule, workers: int, seed: int, budget: Callable[[], float],
) -> tuple[list[str], Schedule] | None:
    """The same optimum found again by a search whose path depends on the input alone.

    The fast parallel search proves the optimal value, but which of the optimal plans it returns
    depends on thread timing. With the value known, a fresh model that demands it is a pure
    feasibility problem, and the searches of REPRODUCE_PASSES find a plan that depends on the
    input alone: some with the scheduling heuristic "set times" (each task, in task order, at its
    earliest start), the others CP-SAT's own. None if the budget (wall clock) ran out first (the
    caller then keeps the first answer, which is not reproducible).
    """
    del workers  # one worker: the search path then depends on the input alone
    for hinted, set_times, params in REPRODUCE_PASSES:
        m, goal = _model(problem, scope, horizon, mode)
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
    cost_first: bool, why: str,
) -> RawSolution:
    span = makespan_ticks(problem, greedy)
    cost = sum(problem.options[t][a].steps for t, (a, _) in greedy.items())
    levels = [Level("cost", cost, dp.optimum, cost == dp.optimum),
              Level("makespan", span, None, False)]
    if not cost_first:
        levels.reverse()
    return RawSolution(chosen, greedy, "HEURISTIC", levels, wall, "dp+list-schedule", False,
                       [why])
