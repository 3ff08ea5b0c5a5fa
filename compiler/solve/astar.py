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
from collections.abc import Iterator
from dataclasses import dataclass

from compiler.solve.errors import SearchLimit
from compiler.solve.objectives import COST, OBJECTIVE_KINDS
from compiler.solve.problem import Problem
from compiler.solve.raw import Level, RawSolution
from compiler.solve.schedule import Schedule, greedy_schedule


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


def _list_schedule(problem: Problem, chosen: list[str], own: dict[str, _ArcChoice]) -> Schedule:
    """The greedy list schedule of A*'s hyperarcs: a task alone in its group may go to any agent
    as cheap as the one A* priced it with (the earliest free), a group's keep theirs."""
    graph = problem.graph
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
    return greedy_schedule(problem, chosen, candidates, fixed)


State = tuple[frozenset[str], frozenset[str]]
"""The pieces made so far (parts and subassemblies) and the forced hyperarcs applied."""


@dataclass
class _Space:
    """What the search expands: the usable hyperarcs and the lower bound of what is left."""

    problem: Problem
    own: dict[str, _ArcChoice]
    arcs: list[str]
    feeds: dict[str, float]
    """Each part's cheapest feed: a part not yet in a piece costs at least this."""
    goal_min: float
    forced: frozenset[str]

    @classmethod
    def of(cls, problem: Problem, own: dict[str, _ArcChoice]) -> _Space:
        graph = problem.graph
        usable: dict[str, list[str]] = {}
        for name, node in graph.nodes.items():
            forced = [a for a in node.hyperarcs if a in problem.forced]
            usable[name] = [a for a in (forced or node.hyperarcs) if a in own]
        feeds = {n: min(own[a].cost for a in usable[n]) for n, node in graph.nodes.items()
                 if node.is_part and usable[n]}
        goal_min = min((own[a].cost for a in usable[graph.goal]), default=math.inf)
        return cls(problem, own, [a for alts in usable.values() for a in alts], feeds, goal_min,
                   frozenset(problem.forced))

    def covered(self, pieces: frozenset[str]) -> set[str]:
        nodes = self.problem.graph.nodes
        return set().union(*(nodes[p].parts for p in pieces)) if pieces else set()

    def heuristic(self, pieces: frozenset[str]) -> float:
        """Admissible: every part not yet covered still needs its cheapest feed, and the goal
        its cheapest hyperarc."""
        covered = self.covered(pieces)
        rest = math.fsum(c for part, c in self.feeds.items() if part not in covered)
        return rest + (0.0 if self.problem.graph.goal in pieces else self.goal_min)

    def successors(self, state: State) -> Iterator[tuple[State, str]]:
        graph = self.problem.graph
        pieces, applied = state
        covered = self.covered(pieces)
        for arc_name in self.arcs:
            arc = graph.hyperarcs[arc_name]
            if arc.children:
                if not all(c in pieces for c in arc.children):
                    continue
            elif arc.makes in covered:
                continue
            yield ((pieces - set(arc.children)) | {arc.makes},
                   applied | ({arc_name} & self.forced)), arc_name


def _search(space: _Space, started: float, time_limit: float,
            max_expansions: int) -> tuple[list[str], int]:
    """The cheapest hyperarcs from the parts to the goal, and the states expanded."""
    graph = space.problem.graph
    if not math.isfinite(space.goal_min):
        raise SearchLimit("the goal has no alternative whose tasks all have an agent")
    start_pieces = frozenset(n for n, node in graph.nodes.items() if not node.hyperarcs)
    start: State = (start_pieces, frozenset())
    best_g: dict[State, float] = {start: 0.0}
    parent: dict[State, tuple[State, str]] = {}
    counter = itertools.count()
    heap = [(space.heuristic(start_pieces), 0.0, next(counter), start)]
    expansions = 0
    while heap:
        _, g, _, state = heapq.heappop(heap)
        if g > best_g[state] + 1e-12:
            continue
        if state[0] == {graph.goal} and state[1] == space.forced:
            chosen: list[str] = []
            while state in parent:
                state, arc_name = parent[state]
                chosen.append(arc_name)
            return chosen[::-1], expansions
        expansions += 1
        if expansions > max_expansions or (
            expansions % 1024 == 0 and time.perf_counter() - started > time_limit
        ):
            raise SearchLimit(
                f"A* stopped after {expansions} states and {time.perf_counter() - started:.1f} s "
                "without reaching the goal; the AND/OR graph has too many partial assemblies for "
                "it (use solver cpsat)"
            )
        for nxt, arc_name in space.successors(state):
            cost = g + space.own[arc_name].cost
            if cost < best_g.get(nxt, math.inf) - 1e-12:
                best_g[nxt] = cost
                parent[nxt] = (state, arc_name)
                heapq.heappush(heap, (cost + space.heuristic(nxt[0]), cost, next(counter), nxt))
    raise SearchLimit("A* exhausted the AND/OR graph without reaching the goal")


def solve_astar(problem: Problem, *, time_limit: float = 30.0,
                max_expansions: int = 5_000_000) -> RawSolution:
    """The cost optimum by A*; SearchLimit when the time or the state budget runs out first."""
    started = time.perf_counter()
    own = _own_costs(problem)
    chosen, expansions = _search(_Space.of(problem, own), started, time_limit, max_expansions)
    schedule = _list_schedule(problem, chosen, own)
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
