"""A map built again over a larger grid keeps what it holds: `rolecast map SPEC --vary ...` into a
folder (or the cache) that already has the spec's maps.

A `--vary` build maps the voxels around the spec's poses as seen from every placement, so the
moved agent's grid grows and no longer equals the stored one: the build refused the store
("another map"), and a new one recomputed every voxel the old one held. Grids are laid on
multiples of their resolution (map_grid.Grid.of_region), so two grids of one identity,
resolution and chunk share their voxel centres: the store is grown instead, to a grid that holds
both and whose chunks are the old grid's own (its origin moved by whole chunks), its values
copied, and the build then computes only the chunks it lacks. A grid that already holds every
voxel needed is used as it is.
"""

from __future__ import annotations

import math
import os
import shutil
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from compiler.reach.map_build import ChunkIndex, ModelRef, array_of, open_store
from compiler.reach.map_file import ATTRIBUTE, attributes, read_attributes
from compiler.reach.map_grid import Grid, MapIdentity, rounded
from compiler.reach.zarr_bounded import read_array


def _index(grid: Grid) -> tuple[int, int, int]:
    """The grid's first voxel as multiples of its resolution."""
    return tuple(int(round(o / grid.resolution)) for o in grid.origin)  # type: ignore[return-value]


def same_but_grid(have: dict[str, Any], identity: MapIdentity, grid: Grid, model: ModelRef
                  ) -> Grid | None:
    """The stored map's grid when it is this map but for where its grid lies (same identity,
    resolution, chunk, agent type and model): None when it is another map."""
    wanted = attributes(identity, grid, model.type_name, model.source)[ATTRIBUTE]
    try:
        stored = Grid.from_attributes(have["grid"])
    except (KeyError, TypeError, ValueError):
        return None
    if stored.resolution != grid.resolution or stored.chunk != grid.chunk:
        return None
    if {k: v for k, v in have.items() if k != "grid"} != \
            {k: v for k, v in wanted.items() if k != "grid"}:
        return None
    origin = [v / grid.resolution for v in stored.origin]
    if any(abs(v - round(v)) > 1e-6 for v in origin):
        return None  # not on the lattice of multiples of the resolution
    return stored


def merged(old: Grid, new: Grid) -> Grid:
    """The grid holding both, its chunks the old grid's own (origin moved by whole chunks)."""
    o_old, o_new = _index(old), _index(new)
    start: list[int] = []
    shape: list[int] = []
    for k in range(3):
        c = old.chunk[k]
        low = min(o_old[k], o_new[k])
        high = max(o_old[k] + old.shape[k], o_new[k] + new.shape[k]) - 1
        first = o_old[k] - math.ceil((o_old[k] - low) / c) * c
        start.append(first)
        shape.append(high - first + 1)
    origin = tuple(rounded(s * old.resolution) for s in start)
    return Grid(origin, old.resolution, tuple(shape), old.chunk)  # type: ignore[arg-type]


def chunks_in(grid: Grid, new: Grid, chunks: Iterable[ChunkIndex] | None) -> frozenset[ChunkIndex]:
    """The chunks of `grid` that hold the voxels of these chunks of `new` (all of `new`:
    None)."""
    start, o_new = _index(grid), _index(new)
    found: set[ChunkIndex] = set()
    for index in (new.chunks() if chunks is None else chunks):
        spans = []
        for k, s in enumerate(new.slices(index)):
            a = o_new[k] + s.start - start[k]
            b = o_new[k] + s.stop - 1 - start[k]
            spans.append(range(a // grid.chunk[k], b // grid.chunk[k] + 1))
        found.update((i, j, m) for i in spans[0] for j in spans[1] for m in spans[2])
    return frozenset(found)


def covers(grid: Grid, new: Grid) -> bool:
    """Whether every voxel of `new` is a voxel of `grid`."""
    a, b = _index(grid), _index(new)
    return all(a[k] <= b[k] and b[k] + new.shape[k] <= a[k] + grid.shape[k] for k in range(3))


def grow(old_path: Path, path: Path, identity: MapIdentity, old: Grid, grid: Grid,
         model: ModelRef) -> None:
    """The map at `old_path` copied into a new store of `grid` at `path` (the two may be one
    path: the new store then replaces the old one), the old one removed. Its locks are the
    caller's."""
    tcps = len(identity.tcps)
    damaged: list[Path] = []
    r = read_array(old_path, "R", (tcps, *old.shape), "int16", damaged)
    staging = path.with_name(f".{path.name}.{os.getpid()}.new")
    shutil.rmtree(staging, ignore_errors=True)
    group = open_store(staging, identity, grid, model)
    offset = [b - a for a, b in zip(_index(grid), _index(old), strict=True)]
    where = tuple(slice(offset[k], offset[k] + old.shape[k]) for k in range(3))
    array_of(group, "R")[(slice(None), *where)] = r
    built = np.all(r >= 0, axis=0)
    d = np.where(built, r.max(axis=0) / identity.samples, np.nan).astype(np.float32)
    array_of(group, "D")[where] = d
    aside = old_path.with_name(f".{old_path.name}.{os.getpid()}.old")
    os.rename(old_path, aside)
    os.rename(staging, path)
    shutil.rmtree(aside, ignore_errors=True)


def existing(path: Path) -> dict[str, Any] | None:
    """The stored map's attribute at `path`, or None where there is none or it is unreadable
    (the build then says what is wrong)."""
    from compiler.reach.map_file import MapError

    if not path.exists():
        return None
    try:
        return read_attributes(path)
    except MapError:
        return None
