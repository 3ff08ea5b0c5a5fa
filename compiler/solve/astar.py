"""The paper's reference: A* over the AND/OR graph, minimising the total cost only.

A state is the set of nodes built so far that have not been used yet (the pieces on the bench);
the start holds the parts already in place, and applying a hyperarc whose children are all on the
bench replaces them with the node it makes (a feed brings a part). The goal state holds the goal
node alone. The step cost is the hyperarc's own cost: each task on its cheapest agent, a `together`
group on its cheapest distinct agents (found here by enumeration, independently of the Hungarian
method the DP uses, so that the two check each other).

The heuristic is admissible and consistent: every part not on the bench yet still needs one of its
feeds, and the goal, until it is built, needs one of its joins; the cheapest of each is a lower
bound on what remains, and applying a hyperarc lowers it by at most that hyperarc's cost.

A* knows nothing of time; the plan it returns gets the greedy list schedule.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass

from compiler.solve.errors import SearchLimit
from compiler.solve.objectives import COST, OBJECTIVE_KINDS
from compiler.solve.problem import Problem
from compiler.solve.raw import Level, RawSolution
from compiler.solve.schedule import greedy_schedule


@dataclass(frozen=True)
class _ArcChoice:
    """A hyperarc's own tasks at their cheapest: the cost, and the agent of each task."""

    cost: float
    agents: dict[str, str]


def _group_cost(problem: Problem, group: tuple[str, ...]) -> tuple[float, list[str]] | None:
    rows = [problem.options[t] for t in group]
    if len(group) == 1:
        if not rows[0]:
            return None
        agent = min(rows[0], key=lambda a: (rows[0][a].cost, problem.agents.index(a)))
        return rows[0][agent].cost, [agent]
    able = [a for a in problem.agents if any(a in row for row in rows)]
    best: tuple[float, list[str]] | None = None
    for agents in itertools.permutations(able, len(group)):
        if all(a in row for a, row in zip(agents, rows, strict=True)):
            total = math.fsum(row[a].cost for a, row in zip(agents, rows, strict=True))
            if best is None or total < best[0] - 1e-12:
                best = (total, list(agents))
    return best


def _own_costs(problem: Problem) -> dict[str, _ArcChoice]:
    steps: dict[str, _ArcChoice] = {}
    for name, arc in problem.graph.hyperarcs.items():
        total, agents = 0.0, dict[str, str]()
        for group in (g for stage in arc.stages for g in stage):
            found = _group_cost(problem, group)
            if found is None:
                break
            total += found[0]
            agents.update(zip(group, found[1], strict=True))
        else:
            steps[name] = _ArcChoice(total, agents)
    return steps


def solve_astar(problem: Problem, *, time_limit: float = 30.0,
                max_expansions: int = 5_000_000) -> RawSolution:
    """The cost optimum by A*; SearchLimit when the time or the state budget runs out first."""
    started = time.perf_counter()
    graph = problem.graph
    own = _own_costs(problem)
    usable: dict[str, list[str]] = {}
    for name, node in graph.nodes.items():
        forced = [a for a in node.hyperarcs if a in problem.forced]
        usable[name] = [a for a in (forced or node.hyperarcs) if a in own]
    arcs = [a for alternatives in usable.values() for a in alternatives]
    feeds = {n: min(own[a].cost for a in usable[n]) for n, node in graph.nodes.items()
             if node.is_part and usable[n]}
    goal_min = min((own[a].cost for a in usable[graph.goal]), default=math.inf)
    forced_all = frozenset(problem.forced)

    start_pieces = frozenset(n for n, node in graph.nodes.items() if not node.hyperarcs)
    State = tuple[frozenset[str], frozenset[str]]

    def heuristic(pieces: frozenset[str]) -> float:
        covered = set().union(*(graph.nodes[p].parts for p in pieces)) if pieces else set()
        rest = math.fsum(c for part, c in feeds.items() if part not in covered)
        return rest + (0.0 if graph.goal in pieces else goal_min)

    start: State = (start_pieces, frozenset())
    if not math.isfinite(goal_min):
        raise SearchLimit("the goal has no alternative whose tasks all have an agent")
    best_g: dict[State, float] = {start: 0.0}
    parent: dict[State, tuple[State, str]] = {}
    counter = itertools.count()
    heap = [(heuristic(start_pieces), 0.0, next(counter), start)]
    expansions = 0
    found: State | None = None
    while heap:
        _, g, _, state = heapq.heappop(heap)
        if g > best_g[state] + 1e-12:
            continue
        pieces, applied = state
        if pieces == {graph.goal} and applied == forced_all:
            found = state
            break
        expansions += 1
        if expansions > max_expansions or (
            expansions % 1024 == 0 and time.perf_counter() - started > time_limit
        ):
            raise SearchLimit(
                f"A* stopped after {expansions} states and {time.perf_counter() - started:.1f} s "
                "without reaching the goal; the AND/OR graph has too many partial assemblies for "
                "it (use solver cpsat)"
            )
        covered = set().union(*(graph.nodes[p].parts for p in pieces)) if pieces else set()
        for arc_name in arcs:
            arc = graph.hyperarcs[arc_name]
            if arc.children:
                if not all(c in pieces for c in arc.children):
                    continue
            elif arc.makes in covered:
                continue
            nxt: State = (
                (pieces - set(arc.children)) | {arc.makes},
                applied | ({arc_name} & forced_all),
            )
            cost = g + own[arc_name].cost
            if cost < best_g.get(nxt, math.inf) - 1e-12:
                best_g[nxt] = cost
                parent[nxt] = (state, arc_name)
                heapq.heappush(heap, (cost + heuristic(nxt[0]), cost, next(counter), nxt))
    if found is None:
        raise SearchLimit("A* exhausted the AND/OR graph without reaching the goal")

    chosen: list[str] = []
    state = found
    while state in parent:
        state, arc_name = parent[state]
        chosen.append(arc_name)
    chosen.reverse()
    fixed = {t: a for h in chosen for t, a in own[h].agents.items()}
    candidates: dict[str, list[str]] = {}
    for task, agent in fixed.items():
        least = problem.options[task][agent].cost
        arc = graph.hyperarcs[graph.tasks[task].hyperarc]
        alone = any(group == (task,) for stage in arc.stages for group in stage)
        candidates[task] = (
            [a for a in problem.agents if a in problem.options[task]
             and abs(problem.options[task][a].cost - least) <= 1e-12] if alone else [agent]
        )
    schedule = greedy_schedule(problem, chosen, candidates, fixed)
    steps = sum(problem.options[t][a].steps for t, (a, _) in schedule.items())
    # A* minimises the cost alone: the other objectives are what its schedule happens to give.
    levels = [Level(COST.name, steps, steps, True)] + [
        Level(kind.name, kind.of_schedule(problem, schedule), None, False)
        for kind in OBJECTIVE_KINDS.values() if kind is not COST]
    return RawSolution(chosen, schedule, "OPTIMAL", levels, time.perf_counter() - started,
                       f"astar ({expansions} states expanded)", True,
                       ["A* minimises the cost only: the start times are a greedy list schedule "
                        "of its plan (each task at its earliest start, in task order), not "
                        "optimised, and the makespan is that schedule's"])
