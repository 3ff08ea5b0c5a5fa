"""The allocation problem as the solvers see it: integer costs and durations, pins, forbidden pairs.

Every solver (the dynamic programme, CP-SAT, A*) reads the same `Problem`, so that they disagree
only because of how they search, never because of how they read the input. Costs are reals in the
cost table; CP-SAT needs integers, so a cost is counted in steps of `COST_RESOLUTION` and a duration
in ticks of `TIME_RESOLUTION` seconds (rounded up, so a schedule that is feasible in ticks is
feasible in seconds). The true, unscaled costs are what every solution reports.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import reduce

from compiler.andor.graph import AndOrGraph
from compiler.cost.table import CostTable

COST_RESOLUTION = 1e-4
"""Cost units per integer step in CP-SAT and the DP: two plans whose totals differ by less than
about (number of tasks) x COST_RESOLUTION / 2 may be ranked as equal."""
TIME_RESOLUTION = 0.01
"""Seconds per tick of the schedule model; durations are rounded up to a whole tick."""

Pin = tuple[str, float, float]
"""(agent, start, end) of a task that is done or running: the plan keeps it as it happened."""


def cost_steps(cost: float) -> int:
    return int(round(cost / COST_RESOLUTION))


def _ticks_up(seconds: float) -> int:
    return int(math.ceil(round(seconds / TIME_RESOLUTION, 6)))


def _ticks_down(seconds: float) -> int:
    return int(math.floor(round(seconds / TIME_RESOLUTION, 6)))


@dataclass(frozen=True)
class Option:
    """One agent that may do one task: its integer cost, its true cost and its duration in ticks."""

    agent: str
    steps: int
    cost: float
    ticks: int


@dataclass
class Problem:
    graph: AndOrGraph
    costs: CostTable
    agents: tuple[str, ...]
    options: dict[str, dict[str, Option]]
    """task -> agent -> option, only finite, allowed pairs (a pinned task: only its agent)."""
    pinned: dict[str, Pin]
    pinned_ticks: dict[str, tuple[int, int]]
    release: float
    release_tick: int
    tick: float
    """Seconds per model tick (TIME_RESOLUTION times the gcd of every duration and pinned time)."""
    forced: frozenset[str]
    """Hyperarcs that must be chosen: those with a pinned task."""
    forbidden: frozenset[tuple[str, str]] = frozenset()
    task_index: dict[str, int] = field(default_factory=dict)

    def busy(self) -> dict[str, list[tuple[int, int]]]:
        """Per agent, the ticks its pinned work occupies, merged into disjoint blocks.

        Pinned times are history, rounded outwards to ticks; two tasks done back to back can then
        share a tick, which must not make the remaining problem look infeasible.
        """
        spans: dict[str, list[tuple[int, int]]] = {}
        for task, (agent, _, _) in self.pinned.items():
            spans.setdefault(agent, []).append(self.pinned_ticks[task])
        blocks: dict[str, list[tuple[int, int]]] = {}
        for agent, items in spans.items():
            merged: list[tuple[int, int]] = []
            for start, end in sorted(items):
                if merged and start <= merged[-1][1]:
                    merged[-1] = (merged[-1][0], max(merged[-1][1], end))
                else:
                    merged.append((start, end))
            blocks[agent] = merged
        return blocks

    def duration_ticks(self, task: str, agent: str) -> int:
        if task in self.pinned_ticks:
            start, end = self.pinned_ticks[task]
            return end - start
        return self.options[task][agent].ticks

    def seconds(self, ticks: int) -> float:
        return round(ticks * self.tick, 9)


def build_problem(
    graph: AndOrGraph,
    costs: CostTable,
    *,
    pinned: Mapping[str, Pin] | None = None,
    forbidden: Iterable[tuple[str, str]] | None = None,
    release_time: float = 0.0,
    agents: Iterable[str] | None = None,
) -> Problem:
    """Read the graph and cost table once; raises ValueError for a caller's inconsistent input.

    Pins and forbidden pairs come from a running execution, not from a spec, so a bad one is a bug
    in the caller and gets a ValueError rather than a diagnostic.
    """
    pinned = dict(pinned or {})
    forbidden_set = frozenset(forbidden or ())
    agent_names = tuple(agents) if agents is not None else _agents_of(costs)
    _check_input(graph, costs, pinned, forbidden_set, agent_names)
    raw: dict[str, dict[str, tuple[str, int, float, int]]] = {}
    for task in graph.tasks:
        row = costs.costs[task]
        raw[task] = {}
        for agent in agent_names:
            entry = row.get(agent)
            if entry is None or entry.total is None or (task, agent) in forbidden_set:
                continue
            if task in pinned and pinned[task][0] != agent:
                continue
            raw[task][agent] = (agent, cost_steps(entry.total), entry.total,
                                _ticks_up(entry.duration))
    pinned_raw = {t: (_ticks_down(s), _ticks_up(e)) for t, (_, s, e) in pinned.items()}
    release_raw = _ticks_up(release_time)
    values = [o[3] for row in raw.values() for o in row.values()]
    values += [v for pair in pinned_raw.values() for v in pair] + [release_raw]
    unit = reduce(math.gcd, (v for v in values if v > 0), 0) or 1
    options = {
        task: {a: Option(a, steps, cost, ticks // unit)
               for a, (_, steps, cost, ticks) in row.items()}
        for task, row in raw.items()
    }
    problem = Problem(
        graph=graph,
        costs=costs,
        agents=agent_names,
        options=options,
        pinned=pinned,
        pinned_ticks={t: (s // unit, e // unit) for t, (s, e) in pinned_raw.items()},
        release=release_time,
        release_tick=release_raw // unit,
        tick=TIME_RESOLUTION * unit,
        forced=frozenset(graph.tasks[t].hyperarc for t in pinned),
        forbidden=forbidden_set,
        task_index={t: i for i, t in enumerate(graph.tasks)},
    )
    _check_pins(problem)
    return problem


def _check_input(graph: AndOrGraph, costs: CostTable, pinned: Mapping[str, Pin],
                 forbidden_set: frozenset[tuple[str, str]], agent_names: tuple[str, ...]) -> None:
    """ValueError for a cost table without a task's row, or a pin or a forbidden pair that
    names what the graph and the team do not have."""
    for task in graph.tasks:
        if task not in costs.costs:
            raise ValueError(f"the cost table has no row for task '{task}'")
    for task, _agent in forbidden_set:
        if task not in graph.tasks:
            raise ValueError(f"forbidden pair names an unknown task '{task}'")
    for task, (agent, start, end) in pinned.items():
        if task not in graph.tasks:
            raise ValueError(f"pinned task '{task}' is not a task of the graph")
        if agent not in agent_names:
            raise ValueError(f"pinned task '{task}' names an unknown agent '{agent}'")
        if (task, agent) in forbidden_set:
            raise ValueError(f"task '{task}' is pinned to '{agent}' and forbidden for it")
        if costs.costs[task][agent].total is None:
            raise ValueError(f"task '{task}' is pinned to '{agent}', who cannot do it")
        if end < start:
            raise ValueError(f"pinned task '{task}' ends before it starts")


def _agents_of(costs: CostTable) -> tuple[str, ...]:
    seen: dict[str, None] = {}
    for row in costs.costs.values():
        for agent in row:
            seen.setdefault(agent, None)
    return tuple(seen)


def _check_pins(problem: Problem) -> None:
    """Work that has happened must be a possible start of a plan: predecessors done, one choice."""
    graph, pinned = problem.graph, problem.pinned
    if not pinned:
        return
    for node in graph.nodes.values():
        chosen = [h for h in node.hyperarcs if h in problem.forced]
        if len(chosen) > 1:
            raise ValueError(
                f"tasks of two alternatives for '{node.name}' are pinned: {', '.join(chosen)}"
            )
    for group in graph.together_groups():
        if 0 < sum(t in pinned for t in group) < len(group):
            raise ValueError(f"the together group ({', '.join(group)}) is only partly pinned")
    for before, after in graph.stage_precedence():
        if after in pinned and before not in pinned:
            raise ValueError(f"task '{after}' is pinned but '{before}', which comes first, is not")
    for name in problem.forced:
        arc = graph.hyperarcs[name]
        if not any(t in pinned for t in arc.first_tasks):
            continue
        for child in arc.children:
            alternatives = graph.nodes[child].hyperarcs
            if alternatives and not any(
                all(t in pinned for t in graph.hyperarcs[alt].last_tasks) for alt in alternatives
            ):
                raise ValueError(
                    f"hyperarc '{name}' has started but its child '{child}' is not finished"
                )


def min_cost_assignment(
    rows: list[dict[str, int]], agents: tuple[str, ...]
) -> tuple[int, list[str]] | None:
    """Distinct agents for the tasks of a `together` group at least total cost (Hungarian method).

    rows[i] maps the agents that may do task i to their integer cost. Ties go to the earlier agent
    in `agents`, so the answer is a function of the input alone. None when no distinct assignment
    exists (Hall's condition fails).
    """
    k, n = len(rows), len(agents)
    if k == 0:
        return 0, []
    if k > n:
        return None
    finite = [c for row in rows for c in row.values()]
    if any(not row for row in rows):
        return None
    big = (max(finite) + 1) * (k + 1) + 1
    cost = [[row.get(a, big) for a in agents] for row in rows]
    inf = big * (k + 2) * 4
    u = [0] * (k + 1)
    v = [0] * (n + 1)
    match = [0] * (n + 1)  # match[j] = row (1-based) assigned to column j
    way = [0] * (n + 1)
    for i in range(1, k + 1):
        match[0] = i
        j0 = 0
        minv = [inf] * (n + 1)
        used = [False] * (n + 1)
        while True:
            used[j0] = True
            i0 = match[j0]
            delta, j1 = inf, 0
            for j in range(1, n + 1):
                if not used[j]:
                    reduced = cost[i0 - 1][j - 1] - u[i0] - v[j]
                    if reduced < minv[j]:
                        minv[j], way[j] = reduced, j0
                    if minv[j] < delta:
                        delta, j1 = minv[j], j
            for j in range(n + 1):
                if used[j]:
                    u[match[j]] += delta
                    v[j] -= delta
                else:
                    minv[j] -= delta
            j0 = j1
            if match[j0] == 0:
                break
        while j0:
            j1 = way[j0]
            match[j0] = match[j1]
            j0 = j1
    chosen = [""] * k
    for j in range(1, n + 1):
        if match[j]:
            chosen[match[j] - 1] = agents[j - 1]
    if any(a not in rows[i] for i, a in enumerate(chosen)):
        return None
    return sum(rows[i][a] for i, a in enumerate(chosen)), chosen
