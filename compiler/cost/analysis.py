"""The analysis of a spec: everything the cost stage knows, computed stage after stage.

spec and graph (compiler.andor.load) -> the agents' models (compiler.bodies.agents) ->
reachability (compiler.reach) -> the cost table of eq. (7) (compiler.cost.builder). The solver
and the plan are built from an `Analysis`; `rolecast costs` prints one, `verify --spec` compares
a plan with one.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from compiler.andor.graph import AndOrGraph
from compiler.andor.load import Loaded, load
from compiler.base.progress import Progress
from compiler.bodies.agents import LoadedAgent, load_agent_models
from compiler.cost.agent_bodies import AgentBodies
from compiler.cost.builder import CostBuilder, build_costs
from compiler.cost.table import CostTable
from compiler.language.spec import Spec
from compiler.reach.cache import ReachCache
from compiler.reach.map_catalog import spec_maps
from compiler.reach.map_file import ReachMap
from compiler.reach.pool import reachability
from compiler.reach.problem import ReachResult, reach_problems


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
    source: str | os.PathLike[str] | Loaded,
    *,
    workers: int | None = None,
    use_cache: bool = True,
    progress: Progress | None = None,
    include: Iterable[str | os.PathLike[str]] = (),
    maps: Sequence[ReachMap] | None = None,
) -> Analysis:
    """Parse, check, load the agents' models, compute reachability and the cost table.

    `include`: folders besides the spec's own that its imports may come from (--include). D
    is read from the maps the spec names and from no other (compiler.reach.map_catalog: a
    map in the cache never changes a compile's numbers); elsewhere it is computed. `maps`
    given: exactly these (an empty list: every D computed, as a plan without maps had it).
    `source` already loaded (the CLI checks it is an assembly first): it is not read again,
    so a compile parses its spec once."""
    loaded = source if isinstance(source, Loaded) else load(source, include)
    return analyse_spec(loaded.spec, loaded.graph, workers=workers, use_cache=use_cache,
                        progress=progress, maps=maps)


def analyse_spec(
    spec: Spec,
    graph: AndOrGraph,
    *,
    workers: int | None = None,
    use_cache: bool = True,
    progress: Progress | None = None,
    maps: Sequence[ReachMap] | None = None,
) -> Analysis:
    """`analyse` of a spec already loaded; `maps` given: exactly these maps are read (the
    layout search reads its maps once for every placement it tries)."""
    agents = load_agent_models(spec)
    problems = reach_problems(spec, agents)
    cache = ReachCache() if use_cache else None
    if maps is None:
        maps = spec_maps(spec, agents, cache)

    def reach_progress(done: int, total: int) -> None:
        if progress is not None:
            progress("reachability", done, total)

    reach = reachability(problems, workers=workers, cache=cache, progress=reach_progress,
                         maps=maps)
    bodies = AgentBodies(spec, agents, reach)
    if progress is not None:
        progress("costs", 0, 1)
    costs, builder = build_costs(spec, graph, bodies)
    if progress is not None:
        progress("costs", 1, 1)
    return Analysis(spec, graph, agents, reach, costs, builder)
