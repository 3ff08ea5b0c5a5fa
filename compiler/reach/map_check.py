"""A map's values checked against the exact computation at a few of its voxel centres, when it is
read and before any D of it is used.

A map's metadata says what it is of (its identity and grid), but nothing in the file shows that
R at a voxel is what the reachability stage computes there: a grid whose resolution was edited
to 1e300 m still fits its identity, and so does R = N written everywhere (issue 25: those two
compiled silently to costs 5.48 and 1.03 where the exact one is 2.43). A map's value at a voxel
centre is by construction the exact R there (compiler.reach.map_grid: the build runs
`sphere_reached` on a job at that centre, the sampling seed derived from it), so a few voxel
centres computed here the same way must give the same numbers.

Which voxels: the corners of the trilinear cells the compile will read (the poses of the agents
the map serves, in their frames), one pose after another so that every pose's cell is sampled
before a second corner of any; where no pose lies in the map (a layout's map of other
placements), voxels of the map drawn at random among the built ones. The order is seeded from
the map's identity and grid, so the same map is checked at the same voxels on every read and a
compile stays reproducible. Each sample is cached (compiler.reach.cache) under its job's key.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from compiler.bodies.agents import LoadedAgent
from compiler.bodies.ik_settings import LoopSettings, Tolerances
from compiler.reach.cache import ReachCache
from compiler.reach.map_file import ReachMap
from compiler.reach.map_grid import Grid
from compiler.reach.problem import Job, sampling_seed
from compiler.reach.search import sphere_reached

SAMPLES = 4
"""Voxel centres computed per map read: with one per pose first, a resolution edited by any
factor or values written by hand show at the first pose whose cell they change (an exact voxel
of a Panda is 20-30 ms, of a worker's two hands about 0.25 s, measured; cached after)."""

TOLERANCE = 0.05
"""|D(map) - D(exact)| allowed at a voxel centre. The same computation on the same model gives
the same R (the sampling is seeded from the centre); 0.05 is 5 of the default 100 points,
room for an IK that converges a step differently on another BLAS, far below what an edited map
shows."""

RANDOM_DRAWS = 256
"""Random voxels tried for built ones when no pose lies in the map."""


class MapWarning(UserWarning):
    """A map in the cache that fails its check: not used (`rolecast` prints it in one line)."""


@dataclass(frozen=True)
class Disagreement:
    """A sampled voxel where the map's R is not the exact one."""

    voxel: tuple[int, int, int]
    centre: tuple[float, float, float]
    tcp: str
    mapped: float
    exact: float

    def reason(self) -> str:
        where = ", ".join(f"{v:.3f}" for v in self.centre)
        return (f"it holds D {self.mapped:.2f} for {self.tcp} at its voxel centre ({where}) m, "
                f"where the exact computation gives {self.exact:.2f}: its values are not what "
                "its identity and grid say (edited, or built by something else)")


def seed_of(reach_map: ReachMap) -> int:
    """The map's own seed: its identity and grid, so the same file is sampled alike."""
    text = json.dumps([reach_map.identity.digest, reach_map.grid.as_attributes()],
                      sort_keys=True)
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little")


Voxel = tuple[int, int, int]


def _built(reach_map: ReachMap, voxel: Voxel, tcps: Sequence[int]) -> bool:
    return all(int(reach_map.R[(t, *voxel)]) >= 0 for t in tcps)


def sample_voxels(reach_map: ReachMap, centres: Iterable[tuple[float, float, float]],
                  tcps: Sequence[int], count: int = SAMPLES) -> list[Voxel]:
    """Up to `count` built voxels to compute: a corner of each pose's cell in turn, then random
    ones of the map (both in an order seeded by the map)."""
    rng = np.random.default_rng(seed_of(reach_map))
    grid = reach_map.grid
    per_pose: list[list[Voxel]] = []
    for centre in centres:
        cell = grid.cell(centre)
        if cell is None:
            continue
        corners = sorted({_voxel([min(v + d, n - 1) for v, d, n in
                                  zip(cell[0], corner, grid.shape, strict=True)])
                          for corner in itertools.product((0, 1), repeat=3)})
        order = [corners[k] for k in rng.permutation(len(corners))]
        per_pose.append([c for c in order if _built(reach_map, c, tcps)])
    chosen: list[Voxel] = []
    for rank in range(8):
        for corners in per_pose:
            if rank < len(corners) and corners[rank] not in chosen and len(chosen) < count:
                chosen.append(corners[rank])
    for _ in range(RANDOM_DRAWS):
        if len(chosen) >= count:
            break
        voxel = _voxel([int(rng.integers(n)) for n in grid.shape])
        if voxel not in chosen and _built(reach_map, voxel, tcps):
            chosen.append(voxel)
    return chosen


def _voxel(index: Sequence[int]) -> Voxel:
    return (int(index[0]), int(index[1]), int(index[2]))


def _centre(grid: Grid, voxel: tuple[int, int, int]) -> tuple[float, float, float]:
    return (float(grid.axis(0)[voxel[0]]), float(grid.axis(1)[voxel[1]]),
            float(grid.axis(2)[voxel[2]]))


def exact_r(job: Job, cache: ReachCache | None) -> int:
    """R of eq. (2) at a voxel centre, as the map build computes it (cached by the job)."""
    key = hashlib.sha256(f"{job.key}/R".encode()).hexdigest()
    if cache is not None:
        stored = cache.get(key)
        if stored is not None and isinstance(stored.get("R"), int):
            return int(stored["R"])
    r = len(sphere_reached(job))
    if cache is not None:
        cache.put(key, {"R": r})
    return r


def disagreement(reach_map: ReachMap, entry: LoadedAgent,
                 centres: Iterable[tuple[float, float, float]],
                 cache: ReachCache | None) -> Disagreement | None:
    """The first sampled voxel where the map's R is not the exact one (beyond TOLERANCE), or
    None: the map is what it says. `entry` is an agent whose model the map is of; the TCPs
    checked are the ones it uses."""
    i = reach_map.identity
    tcps = [t for t in entry.tcps if t in i.tcps]
    columns = [i.tcps.index(t) for t in tcps]
    tolerances = Tolerances(**i.tolerances)
    loop = LoopSettings(**i.loop)  # type: ignore[arg-type]
    for voxel in sample_voxels(reach_map, centres, columns):
        centre = _centre(reach_map.grid, voxel)
        seed = sampling_seed(i.seed, centre, i.radius, i.samples)
        for tcp, column in zip(tcps, columns, strict=True):
            job = Job(entry.urdf, entry.agent.kind, entry.source, tcp, centre, None, i.radius,
                      i.samples, i.step, seed, tolerances, loop)
            mapped = int(reach_map.R[(column, *voxel)]) / i.samples
            exact = exact_r(job, cache) / i.samples
            if abs(mapped - exact) > TOLERANCE:
                return Disagreement(voxel, centre, tcp, mapped, exact)
    return None


def warn_refused(label: str, found: Disagreement) -> None:
    """A cached map that fails its check, said once in one line; the map is not used."""
    warnings.warn(MapWarning(f"map '{label}' not used: {found.reason()} (`rolecast map` "
                             "builds it again)"), stacklevel=3)
