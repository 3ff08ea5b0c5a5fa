"""What a `rolecast map` builds: for an agent type or each model of a spec, the grid and the
chunks to compute, and where the map goes.

An agent type's default region is its reach bound: every TCP chain's first joint plus the
chain's length and the sphere's radius, a box that holds every point the model can reach. A
spec's default is what its compile reads: around every pose its tasks use, mapped into each
agent's frame, the chunks that hold the eight voxel centres a trilinear lookup reads (so the
Panda of the paper's example needs a few hundred voxels, not 101,614).
"""

from __future__ import annotations

import hashlib
import itertools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from compiler.bodies.agents import LoadedAgent
from compiler.bodies.ik_settings import LoopSettings, Tolerances
from compiler.language.spec import Spec
from compiler.reach.map_build import ChunkIndex, ModelRef
from compiler.reach.map_catalog import maps_directory
from compiler.reach.map_grid import CHUNK, Grid, MapIdentity
from compiler.reach.problem import in_agent_frame, reach_problems

Box = tuple[tuple[float, float, float], tuple[float, float, float]]


@dataclass(frozen=True)
class MapTarget:
    """One map to build: its model, identity, grid and the chunks to compute (None: all)."""

    model: ModelRef
    identity: MapIdentity
    grid: Grid
    chunks: frozenset[ChunkIndex] | None
    agents: tuple[str, ...]
    """The spec's agents it serves (empty for an agent type on its own)."""

    @property
    def cache_path(self) -> Path:
        """Its file in the cache's folder of maps: named by type, identity and grid."""
        g = self.grid
        grid_text = f"{g.origin}{g.shape}{g.chunk}{g.resolution}"
        grid_digest = hashlib.sha256(grid_text.encode()).hexdigest()[:8]
        name = f"{self.model.type_name}-{self.identity.digest}-{g.resolution * 1000:g}mm-" \
               f"{grid_digest}.zarr"
        return maps_directory() / name

    @property
    def voxels(self) -> int:
        if self.chunks is None:
            return self.grid.size
        return sum(_count(self.grid, c) for c in self.chunks)


def reach_bound(entry: LoadedAgent, radius: float) -> Box:
    """The box, in the agent's frame, outside which no TCP of the model reaches a sphere point."""
    lows, highs = [], []
    for tcp in entry.tcps:
        chain = entry.model.chain(tcp)
        extent = chain.reach + radius
        lows.append([float(v) - extent for v in chain.root_origin])
        highs.append([float(v) + extent for v in chain.root_origin])
    low = tuple(min(v[k] for v in lows) for k in range(3))
    high = tuple(max(v[k] for v in highs) for k in range(3))
    return low, high  # type: ignore[return-value]


def around(grid: Grid, points: Iterable[tuple[float, float, float]]) -> frozenset[ChunkIndex]:
    """The chunks holding the voxel centres next to each point (the trilinear cell's eight
    corners, and the nearest one)."""
    found: set[ChunkIndex] = set()
    for point in points:
        cell = grid.cell(point)
        if cell is None:
            continue
        low = cell[0]
        for corner in itertools.product((0, 1), repeat=3):
            index = [min(v + d, n - 1) for v, d, n in zip(low, corner, grid.shape, strict=True)]
            found.add(tuple(i // c for i, c in  # type: ignore[arg-type]
                            zip(index, grid.chunk, strict=True)))
    return frozenset(found)


def box_of(points: list[tuple[float, float, float]], margin: float) -> Box:
    low = tuple(min(p[k] for p in points) - margin for k in range(3))
    high = tuple(max(p[k] for p in points) + margin for k in range(3))
    return low, high  # type: ignore[return-value]


def model_ref(entry: LoadedAgent) -> ModelRef:
    return ModelRef(entry.urdf, entry.agent.kind, entry.source, entry.tcps, entry.agent.type)


def spec_targets(spec: Spec, loaded: Mapping[str, LoadedAgent], resolution: float,
                 region: Box | None = None, reach: bool = False,
                 chunk: int = CHUNK, placements: Sequence[Spec] = ()) -> list[MapTarget]:
    """One map per distinct model of the spec's agents (agents sharing a model share a map):
    over `region`, the reach bound (`reach`), or the chunks around the spec's poses, and around
    them as seen from each of `placements` (the spec with agents' bases moved, as a layout
    search moves them)."""
    s = spec.settings
    by_identity: dict[str, tuple[MapIdentity, LoadedAgent, list[str]]] = {}
    for name, entry in loaded.items():
        identity = MapIdentity.of(entry.agent.kind, entry.urdf, entry.tcps, s.reach_radius,
                                  s.samples, s.step, s.seed, Tolerances(), LoopSettings())
        by_identity.setdefault(identity.digest, (identity, entry, []))[2].append(name)
    points: dict[str, list[tuple[float, float, float]]] = {}
    seen = [loaded, *({name: replace(entry, agent=moved.agents[name])
                       for name, entry in loaded.items()} for moved in placements)]
    problems = [p for each in seen for p in reach_problems(spec, each)]
    for problem in problems:
        if problem.rpy is None:  # an oriented pose is never read from a map
            points.setdefault(problem.agent, []).append(in_agent_frame(problem)[0])
    targets: list[MapTarget] = []
    for identity, entry, agents in by_identity.values():
        model = model_ref(entry)
        if region is not None or reach:
            low, high = region if region is not None else reach_bound(entry, s.reach_radius)
            grid = Grid.of_region(low, high, resolution, chunk)
            targets.append(MapTarget(model, identity, grid, None, tuple(agents)))
            continue
        mine = [p for a in agents for p in points.get(a, [])]
        if not mine:
            continue
        low, high = box_of(mine, resolution)
        grid = Grid.of_region(low, high, resolution, chunk)
        targets.append(MapTarget(model, identity, grid, around(grid, mine), tuple(agents)))
    return targets


def _count(grid: Grid, index: ChunkIndex) -> int:
    n = 1
    for s in grid.slices(index):
        n *= s.stop - s.start
    return n


def type_spec(type_name: str, folder: Path) -> Path:
    """A spec of one agent of a shipped type at the origin, written into `folder`: how `rolecast
    map panda` loads the model and its default settings exactly as a spec naming it does."""
    path = folder / "map-of-type.asm"
    path.write_text(f'import "{type_name}"\nagent {type_name} : {type_name} '
                    "{ base (0, 0, 0) }\n", encoding="utf-8")
    return path
