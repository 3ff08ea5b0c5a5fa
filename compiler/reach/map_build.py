"""Building a reachability map: R of eq. (2) at every voxel centre, chunk by chunk, on Dask.

Section III.B of the paper: "the best approach would be to compute the map offline once, then
save the values for future use". A voxel's value is computed exactly as the reachability stage
computes a pose's (compiler.reach.search.sphere_reached on a Job whose centre is the voxel
centre and whose sampling seed is derived from it), so the map at a voxel centre is the exact D
there. Each chunk of the grid is one Dask task (`compute_chunk`); the client that submitted it
writes its answer into the store as it arrives, so the workers need no access to the file and
a LocalCluster and a remote `--scheduler` run the same code. A chunk is written whole (R, then
D); a build that finds a store of its own identity and grid computes only the chunks it lacks,
so a killed build continues where it stopped and ends with the same bytes as one never killed.
"""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from compiler.base.atomic import WriteError
from compiler.base.choices import AgentKind
from compiler.bodies.ik_settings import LoopSettings, Tolerances
from compiler.reach.map_file import (
    ATTRIBUTE,
    MapError,
    array_of,
    attributes,
    read_attributes,
)
from compiler.reach.map_grid import Grid, MapIdentity
from compiler.reach.problem import Job, sampling_seed
from compiler.reach.search import sphere_reached

if TYPE_CHECKING:
    from distributed import Client
    from zarr import Group

ChunkIndex = tuple[int, int, int]
STORED = 8
"""Voxels a side of a stored Zarr chunk, at least (`storage_chunk`)."""
MapProgress = Callable[[int, int, int], None]
"""progress(chunks done, chunks in all, voxels done)"""


@dataclass(frozen=True)
class ModelRef:
    """The model a map is of, as a task carries it to a worker (the URDF text itself)."""

    urdf: str
    kind: AgentKind
    source: str
    tcps: tuple[str, ...]
    type_name: str


@dataclass(frozen=True)
class ChunkTask:
    """One chunk's work: what a Dask worker needs, and nothing of the client."""

    model: ModelRef
    identity: MapIdentity
    centres: np.ndarray
    """(M, 3) voxel centres, agent frame, rounded as a pose is"""


def compute_chunk(task: ChunkTask) -> np.ndarray:
    """(TCP, M) R at each voxel centre of the chunk: the reachability stage's own computation."""
    i = task.identity
    tolerances, loop = Tolerances(**i.tolerances), LoopSettings(**i.loop)  # type: ignore[arg-type]
    out = np.zeros((len(task.model.tcps), len(task.centres)), dtype=np.int16)
    for m, point in enumerate(task.centres):
        centre = (float(point[0]), float(point[1]), float(point[2]))
        seed = sampling_seed(i.seed, centre, i.radius, i.samples)
        for t, tcp in enumerate(task.model.tcps):
            job = Job(task.model.urdf, task.model.kind, task.model.source, tcp, centre, None,
                      i.radius, i.samples, i.step, seed, tolerances, loop)
            out[t, m] = len(sphere_reached(job))
    return out


@dataclass(frozen=True)
class BuildSummary:
    path: str
    chunks: int
    resumed: int
    """chunks found built when the build started"""
    voxels: int
    resumed_voxels: int
    """voxels of the chunks found built"""
    seconds: float

    @property
    def rate(self) -> float:
        """Voxels computed (not found built) per second of this build."""
        computed = self.voxels - self.resumed_voxels
        return computed / self.seconds if self.seconds > 0 else 0.0


def open_store(path: str | Path, identity: MapIdentity, grid: Grid, model: ModelRef) -> Group:
    """The store at `path`: created when absent, reopened when it is this very map (same
    identity and grid), refused (MapError) when it is anything else."""
    import zarr
    from zarr.codecs import ZstdCodec

    wanted = attributes(identity, grid, model.type_name, model.source)
    target = Path(path)
    if target.exists():
        have = read_attributes(target)
        if have != wanted[ATTRIBUTE]:
            raise MapError(f"{path} is another map (other model, settings or grid): remove it "
                           "or write to another file")
        _remove_partial(target)
        return zarr.open_group(str(target), mode="r+")
    # Made under a temporary name and renamed whole: a kill while the arrays are being laid out
    # leaves no store that looks like this map but lacks an array.
    staging = target.with_name(f".{target.name}.{os.getpid()}.new")
    shutil.rmtree(staging, ignore_errors=True)
    try:
        group = zarr.open_group(str(staging), mode="w-", zarr_format=3)
    except OSError as error:  # a folder missing or not writable: the user's to fix
        raise WriteError(target, (error.strerror or str(error)).lower()) from None
    group.attrs.update(wanted)
    shape = grid.shape
    codec = ZstdCodec(level=3, checksum=True)
    stored = storage_chunk(grid)
    group.create_array("R", shape=(len(model.tcps), *shape), chunks=(len(model.tcps), *stored),
                       dtype="int16", fill_value=-1, compressors=codec,
                       dimension_names=("tcp", "x", "y", "z"))
    group.create_array("D", shape=shape, chunks=stored, dtype="float32",
                       fill_value=float("nan"), compressors=codec,
                       dimension_names=("x", "y", "z"))
    for k, name in enumerate("xyz"):
        axis = group.create_array(name, shape=(shape[k],), chunks=(shape[k],), dtype="float64",
                                  fill_value=0.0, compressors=codec, dimension_names=(name,))
        axis[...] = grid.axis(k)
    os.rename(staging, target)
    return zarr.open_group(str(target), mode="r+")


def _remove_partial(target: Path) -> None:
    """Temporary files of chunk writes a kill interrupted (zarr renames a whole one in place)."""
    for stray in target.rglob("*.partial"):
        stray.unlink(missing_ok=True)


def storage_chunk(grid: Grid) -> tuple[int, int, int]:
    """The Zarr chunk of a map's arrays: at least STORED voxels a side, whatever the unit of
    work (`grid.chunk`), so a map built one voxel at a time is still a few files to read. Only
    the client writes, one unit after another, so units that share a stored chunk rewrite it in
    turn (each write a whole file renamed into place)."""
    return tuple(max(c, STORED) for c in grid.chunk)  # type: ignore[return-value]


def built_chunks(group: Group, grid: Grid) -> set[ChunkIndex]:
    """Units whose D and R are both complete (a unit unreadable or partly filled is not)."""
    r_array, d_array = array_of(group, "R"), array_of(group, "D")
    try:
        whole: tuple[np.ndarray, np.ndarray] | None = (np.asarray(d_array[...]),
                                                        np.asarray(r_array[...]))
    except Exception:  # noqa: BLE001 - a damaged chunk: look unit by unit below
        whole = None
    done: set[ChunkIndex] = set()
    for index in grid.chunks():
        where = grid.slices(index)
        try:
            if whole is not None:
                d, r = whole[0][where], whole[1][(slice(None), *where)]
            else:
                d = np.asarray(d_array[where])
                r = np.asarray(r_array[(slice(None), *where)])
        except Exception:  # noqa: BLE001,S112 - a damaged chunk is one to build again
            continue
        if np.all(np.isfinite(d)) and np.all(r >= 0):
            done.add(index)
    return done


def _write(group: Group, grid: Grid, index: ChunkIndex, values: np.ndarray,
           samples: int) -> None:
    where = grid.slices(index)
    sizes = tuple(s.stop - s.start for s in where)
    r = values.reshape((values.shape[0], *sizes))
    array_of(group, "R")[(slice(None), *where)] = r
    array_of(group, "D")[where] = (r.max(axis=0) / samples).astype(np.float32)


def build_map(path: str | Path, model: ModelRef, identity: MapIdentity, grid: Grid,
              client: Client, progress: MapProgress | None = None,
              chunks: Iterable[ChunkIndex] | None = None) -> BuildSummary:
    """Compute every chunk the store at `path` lacks (of `chunks`, default all) on the cluster
    behind `client`, writing each as it arrives."""
    from distributed import as_completed

    started = time.perf_counter()
    group = open_store(path, identity, grid, model)
    every = grid.chunks() if chunks is None else sorted(set(chunks))
    done = built_chunks(group, grid) & set(every)
    resumed = len(done)
    voxels = resumed_voxels = sum(_count(grid, c) for c in done)
    if progress is not None:
        progress(len(done), len(every), voxels)
    todo = [c for c in every if c not in done]
    futures = {client.submit(compute_chunk, ChunkTask(model, identity, grid.centres(c)),
                             key=f"reach-map-{identity.digest}-{c[0]}-{c[1]}-{c[2]}",
                             pure=False): c for c in todo}
    for future in as_completed(futures):
        index = futures[future]
        _write(group, grid, index, future.result(), identity.samples)
        future.release()
        done.add(index)
        voxels += _count(grid, index)
        if progress is not None:
            progress(len(done), len(every), voxels)
    return BuildSummary(str(path), len(every), resumed, sum(_count(grid, c) for c in every),
                        resumed_voxels, time.perf_counter() - started)


def _count(grid: Grid, index: ChunkIndex) -> int:
    return int(np.prod([s.stop - s.start for s in grid.slices(index)]))


def serial_chunks(model: ModelRef, identity: MapIdentity,
                  grid: Grid) -> Iterator[tuple[ChunkIndex, np.ndarray]]:
    """Every chunk computed here, one after another: the reference a distributed build is
    measured and tested against (bench/bench_maps.py, tests/test_maps.py)."""
    for index in grid.chunks():
        yield index, compute_chunk(ChunkTask(model, identity, grid.centres(index)))
