"""Schedules for a fixed choice of hyperarcs: a greedy list schedule, a left shift, a bound.

The greedy schedule is CP-SAT's hint and the schedule A* reports (A* minimises cost only). The left
shift is how a CP-SAT answer becomes canonical: taking the tasks in the order the answer starts
them, every task starts as early as its predecessors and a gap on its agents allow (never later
than in the answer), so two answers that differ only in idle time give the same plan.
Everything here counts in the problem's integer ticks.
"""

from __future__ import annotations

import bisect
import heapq
from collections.abc import Callable, Iterable, Mapping

from compiler.solve.problem import Problem

Schedule = dict[str, tuple[str, int]]
"""task -> (agent, start tick)"""


def units(problem: Problem, chosen: Iterable[str]) -> list[tuple[str, ...]]:
    """The groups of the chosen hyperarcs: what starts together is placed together."""
    return [g for h in chosen for stage in problem.graph.hyperarcs[h].stages for g in stage]


def predecessors(problem: Problem, chosen: Iterable[str]) -> dict[str, tuple[str, ...]]:
    """Tasks that must end before each task of the chosen hyperarcs starts."""
    return problem.graph.predecessors(chosen)


class _Timeline:
    """One agent's busy intervals, sorted; a task may go into any gap long enough for it."""

    def __init__(self) -> None:
        self.busy: list[tuple[int, int]] = []

    def next_free(self, start: int, length: int) -> int:
        """The earliest tick >= start at which the agent is free for `length` ticks."""
        if length == 0:
            return start
        i = bisect.bisect_right(self.busy, (start, start)) - 1
        i = max(i, 0)
        while i < len(self.busy):
            a, b = self.busy[i]
            if b <= start:
                i += 1
                continue
            if a >= start + length:
                break
            start = b
            i += 1
        return start

    def occupy(self, start: int, length: int) -> None:
        if length > 0:
            bisect.insort(self.busy, (start, start + length))


FitFn = Callable[[str, int, int], int]
"""(agent, earliest tick, length) -> the earliest tick the agent can start it"""


def _serial(
    problem: Problem,
    chosen: list[str],
    key: Callable[[tuple[str, ...]], tuple[int, ...]],
    pick_agents: Callable[[tuple[str, ...], int, FitFn], dict[str, str]],
) -> Schedule:
    """Place units one at a time, each at the earliest tick its predecessors allow and all its
    agents have a gap for it; among the units whose predecessors are placed, the least `key`
    goes next."""
    preds = predecessors(problem, chosen)
    schedule: Schedule = {}
    end: dict[str, int] = {}
    lines = {a: _Timeline() for a in problem.agents}
    for agent, blocks in problem.busy().items():
        for start_tick, end_tick in blocks:
            lines[agent].occupy(start_tick, end_tick - start_tick)
    for task, (agent, _, _) in problem.pinned.items():
        if task in preds:
            schedule[task] = (agent, problem.pinned_ticks[task][0])
            end[task] = problem.pinned_ticks[task][1]

    def fit(agent: str, start: int, length: int) -> int:
        return lines[agent].next_free(start, length)

    pending = [u for u in units(problem, chosen) if u[0] not in schedule]
    waiting: dict[tuple[str, ...], int] = {}
    unlocks: dict[str, list[tuple[str, ...]]] = {}
    heap: list[tuple[tuple[int, ...], tuple[str, ...]]] = []
    for unit in pending:
        before = {p for t in unit for p in preds[t] if p not in end}
        waiting[unit] = len(before)
        for p in before:
            unlocks.setdefault(p, []).append(unit)
        if not before:
            heapq.heappush(heap, (key(unit), unit))
    while heap:
        _, unit = heapq.heappop(heap)
        earliest = max([problem.release_tick] + [end[p] for t in unit for p in preds[t]])
        agents = pick_agents(unit, earliest, fit)
        lengths = {t: problem.duration_ticks(t, agents[t]) for t in unit}
        start = earliest
        while True:
            moved = max(fit(agents[t], start, lengths[t]) for t in unit)
            if moved == start:
                break
            start = moved
        for task in unit:
            schedule[task] = (agents[task], start)
            end[task] = start + lengths[task]
            lines[agents[task]].occupy(start, lengths[task])
            for after in unlocks.get(task, []):
                waiting[after] -= 1
                if waiting[after] == 0:
                    heapq.heappush(heap, (key(after), after))
    if len(schedule) != len(preds):
        raise AssertionError("the chosen hyperarcs do not form a plan: a precedence cycle")
    return schedule


def tails(
    problem: Problem, chosen: list[str], candidates: Mapping[str, list[str]]
) -> dict[str, int]:
    """Longest remaining path from each task's start to the end of the plan (shortest durations)."""
    preds = predecessors(problem, chosen)
    succs: dict[str, list[str]] = {t: [] for t in preds}
    for task, before in preds.items():
        for p in before:
            succs[p].append(task)
    tail: dict[str, int] = {}

    def visit(task: str) -> int:
        if task not in tail:
            own = min(problem.duration_ticks(task, a) for a in candidates[task])
            tail[task] = own + max((visit(s) for s in succs[task]), default=0)
        return tail[task]

    for task in sorted(preds, key=problem.task_index.__getitem__, reverse=True):
        visit(task)
    return tail


def greedy_schedule(
    problem: Problem,
    chosen: list[str],
    candidates: Mapping[str, list[str]],
    fixed: Mapping[str, str],
) -> Schedule:
    """A list schedule: the unit with the longest tail first, each single task on the candidate
    that finishes it earliest (ties to the earlier candidate), groups on their `fixed` agents."""
    tail = tails(problem, chosen, candidates)
    index = problem.task_index

    def key(unit: tuple[str, ...]) -> tuple[int, ...]:
        return (-max(tail[t] for t in unit), index[unit[0]])

    def pick_agents(unit: tuple[str, ...], earliest: int, fit: FitFn) -> dict[str, str]:
        if len(unit) > 1:
            return {t: fixed[t] for t in unit}
        task = unit[0]

        def finish(agent: str) -> int:
            length = problem.duration_ticks(task, agent)
            return fit(agent, earliest, length) + length

        return {task: min(candidates[task], key=finish)}

    return _serial(problem, chosen, key, pick_agents)


def left_shift(problem: Problem, chosen: list[str], schedule: Schedule) -> Schedule:
    """The same choices and per-agent order, every task as early as possible: a canonical form."""
    order = _topological_rank(problem, chosen)

    def key(unit: tuple[str, ...]) -> tuple[int, ...]:
        return (schedule[unit[0]][1], order[unit[0]])

    def pick_agents(unit: tuple[str, ...], earliest: int, fit: FitFn) -> dict[str, str]:
        return {t: schedule[t][0] for t in unit}

    return _serial(problem, chosen, key, pick_agents)


def _topological_rank(problem: Problem, chosen: list[str]) -> dict[str, int]:
    preds = predecessors(problem, chosen)
    index = problem.task_index
    waiting = {t: len(set(p)) for t, p in preds.items()}
    succs: dict[str, list[str]] = {t: [] for t in preds}
    for task, before in preds.items():
        for p in set(before):
            succs[p].append(task)
    heap = [(index[t], t) for t, n in waiting.items() if n == 0]
    heapq.heapify(heap)
    rank: dict[str, int] = {}
    while heap:
        _, task = heapq.heappop(heap)
        rank[task] = len(rank)
        for s in succs[task]:
            waiting[s] -= 1
            if waiting[s] == 0:
                heapq.heappush(heap, (index[s], s))
    return rank


def makespan_ticks(problem: Problem, schedule: Schedule) -> int:
    return max(
        (start + problem.duration_ticks(t, a) for t, (a, start) in schedule.items()),
        default=problem.release_tick,
    )


def critical_path_bound(
    problem: Problem, allowed: Mapping[str, list[str]], candidates: Mapping[str, list[str]]
) -> int:
    """A lower bound on the makespan: the shortest way through the graph, ignoring agents' load."""
    graph = problem.graph
    node_end: dict[str, int] = {}
    for name in graph.topological_nodes():
        arcs = [a for a in allowed.get(name, []) if all(t in candidates for t in
                                                         graph.hyperarcs[a].tasks)]
        if not graph.nodes[name].hyperarcs:
            node_end[name] = 0
            continue
        ends = []
        for arc_name in arcs:
            arc = graph.hyperarcs[arc_name]
            if any(c not in node_end for c in arc.children):
                continue
            time = max((node_end[c] for c in arc.children), default=0)
            for stage in arc.stages:
                stage_end = time
                for task in (t for group in stage for t in group):
                    if task in problem.pinned_ticks:
                        stage_end = max(stage_end, problem.pinned_ticks[task][1])
                        continue
                    start = max(time, problem.release_tick)
                    shortest = min(problem.duration_ticks(task, a) for a in candidates[task])
                    stage_end = max(stage_end, start + shortest)
                time = stage_end
            ends.append(time)
        if ends:
            node_end[name] = min(ends)
    return node_end.get(graph.goal, 0)
