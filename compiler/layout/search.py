"""The layout search: every candidate base placement compiled with the maps, on Dask.

A reachability map is in its agent's own frame, so a placement only moves the poses within it:
D at each (agent, pose) is read from the map, and the IK left for a placement is the posture at
each pose the cost stage needs (compiler.reach.pool). Each candidate is one Dask task running
the same analysis and solver as `rolecast compile` (compiler.cost.analysis.analyse_spec, then
compiler.pipeline.solve_analysis) on the spec with the base moved; the maps are read once, in
the client, and sent to the workers once. A placement with no feasible plan keeps the solver's
own explanation (NoFeasiblePlan), as `compile` prints it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from compiler.andor.graph import AndOrGraph
from compiler.bodies.agents import load_agent_models
from compiler.cost.analysis import analyse_spec
from compiler.language.spec import Spec
from compiler.layout.progress import PlacementLines, lines_wanted
from compiler.layout.vary import Vary, placed
from compiler.pipeline import solve_analysis
from compiler.reach.cache import ReachCache
from compiler.reach.map_catalog import cached_maps, spec_maps
from compiler.reach.map_file import ReachMap
from compiler.reach.map_lookup import EDGE_NOTE
from compiler.solve.errors import NoFeasiblePlan
from compiler.solve.objectives import OBJECTIVE_KINDS

if TYPE_CHECKING:
    from distributed import Client

MAX_REASONS = 3
"""Explanations kept per infeasible placement (the first ones the solver gives)."""


@dataclass(frozen=True)
class Outcome:
    """One candidate placement, compiled."""

    where: dict[str, float]
    cost: float | None
    """the plan's total cost (eq. 7 summed); None: no feasible plan"""
    makespan: float | None
    status: str | None = None
    why: tuple[str, ...] = ()
    """for an infeasible placement: the solver's explanations, with their hints"""
    from_map: int = 0
    """(agent, pose) whose D came from a map"""
    exact: int = 0
    """(agent, pose) whose D was computed (outside the maps, or oriented)"""
    outside: tuple[str, ...] = field(default_factory=tuple)
    """why D was exact where no map answered, one line each"""
    edge: int = 0
    """(agent, pose) of `exact` whose map cell straddles the reach edge: computed exactly by
    choice (compiler.reach.map_lookup.at_edge), not for want of a map"""

    @property
    def feasible(self) -> bool:
        return self.cost is not None


def layout_maps(spec: Spec, use_cache: bool = True) -> list[ReachMap]:
    """The maps a layout search reads: the spec's own (checked, errors at their setting) and,
    with the cache, the cache's that fit its agents' models and pass their check (a compile
    reads the spec's only: compiler.reach.map_catalog). Without any, every D is computed."""
    agents = load_agent_models(spec)
    cache = ReachCache() if use_cache else None
    maps = spec_maps(spec, agents, cache)
    if use_cache:
        maps = [*maps, *cached_maps(spec, agents, cache)]
    return maps


def evaluate(spec: Spec, graph: AndOrGraph, maps: Sequence[ReachMap], agent: str,
             where: dict[str, float], time_limit: float | None = None) -> Outcome:
    """One placement: the spec with the agent's base moved, analysed with the maps and solved.

    Runs inside a Dask worker (a daemonic process, which may start no processes of its own), so
    the reachability stage runs in the worker itself (`workers=1`)."""
    moved = placed(spec, agent, where)
    analysis = analyse_spec(moved, graph, workers=1, maps=maps)
    sources = [r.source for r in analysis.reach.values()]
    from_map = sum(s.source == "map" for s in sources)
    notes = [s.note for s in sources if s.source == "exact" and s.note]
    edge = sum(note.startswith(EDGE_NOTE) for note in notes)
    outside = tuple(dict.fromkeys(n for n in notes if not n.startswith(EDGE_NOTE)))
    exact = len(sources) - from_map
    try:
        solution = solve_analysis(analysis, time_limit=time_limit)
    except NoFeasiblePlan as error:
        why = tuple(_explained(d.message, d.hints) for d in error.diagnostics[:MAX_REASONS])
        return Outcome(where, None, None, None, why, from_map, exact, outside, edge)
    return Outcome(where, solution.cost, solution.makespan, solution.status, (), from_map,
                   exact, outside, edge)


def _explained(message: str, hints: Sequence[str]) -> str:
    return message + "".join(f"; {h}" for h in hints)


LayoutProgress = Callable[[int, int], None]


def search(spec: Spec, graph: AndOrGraph, vary: Vary, maps: Sequence[ReachMap],
           client: Client, *, time_limit: float | None = None,
           progress: LayoutProgress | None = None,
           lines: bool | None = None) -> list[Outcome]:
    """Every candidate of `vary` evaluated on the cluster behind `client`, in the candidates'
    order (progress counts them as they finish). `lines`: also write progress lines to
    standard error (compiler.layout.progress); default: when standard output is no terminal,
    where the command's bar draws nothing."""
    from distributed import as_completed

    if lines if lines is not None else lines_wanted():
        progress = _both(progress, PlacementLines())
    candidates = vary.candidates()
    shared = client.scatter([spec, graph, list(maps)], broadcast=True)
    futures = {client.submit(evaluate, shared[0], shared[1], shared[2], vary.agent, where,
                             time_limit, pure=False): k for k, where in enumerate(candidates)}
    found: dict[int, Outcome] = {}
    if progress is not None:
        progress(0, len(candidates))
    for future in as_completed(futures):
        found[futures[future]] = future.result()
        future.release()
        if progress is not None:
            progress(len(found), len(candidates))
    return [found[k] for k in range(len(candidates))]


def _both(first: LayoutProgress | None, second: LayoutProgress) -> LayoutProgress:
    def both(done: int, total: int) -> None:
        if first is not None:
            first(done, total)
        second(done, total)

    return both


def ranked(outcomes: Sequence[Outcome], objective: Sequence[str]) -> list[Outcome]:
    """The feasible placements, best first by the spec's objective (lexicographic), then by
    the other measure."""
    order = [*objective, *(k for k in OBJECTIVE_KINDS if k not in objective)]
    feasible = [o for o in outcomes if o.cost is not None]
    # An outcome carries each objective's value under the objective's name, as a plan does.
    return sorted(feasible, key=lambda o: tuple(getattr(o, k) or 0.0 for k in order))
