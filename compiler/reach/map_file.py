"""A reachability map on disk: a Zarr (v3) store, and D read from it at a point.

Why Zarr rather than HDF5: a Zarr store is a directory with one file per chunk, so a build
writes each chunk by itself (zarr writes a file to a temporary name and renames it, so a killed
build leaves every chunk whole or absent, never half a file), the build resumes by looking at
which chunks are there, and nothing has to hold one file open across a kill, which a single HDF5
file does not survive safely. Readers: zarr-python (`zarr.open_group(path)`), xarray
(`xarray.open_zarr`), TensorStore, or the JSON metadata and chunk files with any tool.

The store holds:
- `R` (int16, TCP x X x Y x Z): R of eq. (2) per TCP at each voxel centre; -1 where not built
  yet;
- `D` (float32, X x Y x Z): the larger R / N of the TCPs (a human's better hand), NaN where not
  built yet;
- `x`, `y`, `z`: the voxel centres per axis, m, in the agent's frame;
- the group's attribute `rolecast_map`: the identity (model hash, TCPs, sampling, tolerances,
  ALGORITHM), the grid, the agent type and model (its URDF's file name, no folder), rolecast's
  version.

A map is read (`read_attributes`, `read_map`) bounded, regular files only, through
compiler.reach.zarr_bounded rather than zarr-python: a map may sit in a cache others can write.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass
from pathlib import Path, PurePath
from typing import Any, Literal

import numpy as np

from compiler.base.version import __version__
from compiler.reach.map_grid import Grid, MapIdentity

FORMAT = "rolecast-reach-map"
VERSION = 1
ATTRIBUTE = "rolecast_map"
MAX_VOXELS = 20_000_000
"""A map larger than this is refused when read: 20 M voxels of two hands is 80 MB in memory
(a Panda's whole reach at 1 cm is about 10 M)."""

Lookup = Literal["nearest", "trilinear"]
LOOKUP: Lookup = "trilinear"
"""How D at a pose is read from a map: trilinear, from the eight voxel centres around it
(docs/performance.md: its mean |D - exact D| over 200 random Panda poses was a third to a half
of the nearest voxel's, measured at 5 cm and 2.5 cm)."""


class MapError(Exception):
    """A map that cannot be used, with the reason in words."""


@dataclass(frozen=True)
class ReachMap:
    """A map read into memory: small (a Panda's reach at 5 cm is 101,614 voxels)."""

    path: str
    identity: MapIdentity
    grid: Grid
    R: np.ndarray
    """(TCP, X, Y, Z) int16, -1 where the build did not reach"""
    type_name: str
    source: str

    def d_at(self, tcp: str, centre: tuple[float, float, float],
             method: Lookup = LOOKUP) -> float | None:
        """D with this TCP at a point of the agent's frame, or None where the map has no
        answer (outside its grid, or next to a voxel not built)."""
        t = self.identity.tcps.index(tcp)
        f = [(c - o) / self.grid.resolution
             for c, o in zip(centre, self.grid.origin, strict=True)]
        if method == "nearest":
            index = tuple(int(math.floor(v + 0.5)) for v in f)
            if not all(0 <= i < n for i, n in zip(index, self.grid.shape, strict=True)):
                return None
            r = int(self.R[(t, *index)])
            return None if r < 0 else r / self.identity.samples
        cell = self.grid.cell(centre)
        if cell is None:
            return None
        low, weights = cell
        block = self.R[t, low[0]:low[0] + 2, low[1]:low[1] + 2, low[2]:low[2] + 2]
        if np.any(block < 0):
            return None
        w = [np.array([1.0 - a, a])[: block.shape[k]] for k, a in enumerate(weights)]
        value = np.einsum("i,j,k,ijk->", w[0], w[1], w[2], block.astype(float))
        return float(value) / self.identity.samples

    @property
    def built(self) -> int:
        """Voxels built (every TCP)."""
        return int(np.sum(np.all(self.R >= 0, axis=0)))


def model_name(source: str) -> str:
    """How a map names its model: a URDF's file name, never its folder (a map is shared, and
    the folder is someone's home); the model itself is identified by its text's sha256
    (`identity.model_sha256`). A generated human model is named by its stature and mass."""
    return PurePath(source).name if "/" in source or "\\" in source else source


def attributes(identity: MapIdentity, grid: Grid, type_name: str, source: str) -> dict[str, Any]:
    return {ATTRIBUTE: {
        "format": FORMAT, "version": VERSION, "rolecast": __version__,
        "identity": identity.model_dump(mode="json"), "grid": grid.as_attributes(),
        "agent_type": type_name, "model": model_name(source),
        "frame": "the agent's own frame (a robot's base link; a person's point between the "
                 "soles), m",
        "R": "R of eq. (2): sphere points reached of N = identity.samples, per TCP "
             "(identity.tcps), at each voxel centre; -1 not built",
        "D": "max over the TCPs of R / N; NaN not built",
    }}


def read_attributes(path: str | Path) -> dict[str, Any]:
    """The map's own attribute, or MapError saying why this is not a map. Its `zarr.json` is
    read as any input is (compiler.reach.zarr_bounded): a FIFO or a device there is an error,
    never a hang."""
    from compiler.reach.zarr_bounded import StoreError, metadata

    if not Path(path).is_dir():
        raise MapError(f"no such map: {path}" if not Path(path).exists()
                       else f"{path} is not a map (a map is a Zarr directory)")
    try:
        meta = metadata(Path(path) / "zarr.json")
    except StoreError as error:
        raise MapError(f"{path} is not a readable Zarr store ({error})") from None
    attributes = meta.get("attributes")
    data = attributes.get(ATTRIBUTE) if isinstance(attributes, dict) else None
    if meta.get("zarr_format") != 3 or meta.get("node_type") != "group" \
            or not isinstance(data, dict) or data.get("format") != FORMAT:
        raise MapError(f"{path} is a Zarr store but not a rolecast reachability map")
    if data.get("version") != VERSION:
        raise MapError(f"{path} is a map of format version {data.get('version')!r}; this "
                       f"rolecast reads version {VERSION}: build it again")
    return data


def read_map(path: str | Path) -> ReachMap:
    """The whole map, checked: MapError for anything that is not a complete, well-formed map.
    Its files are read bounded (compiler.reach.zarr_bounded): a chunk that is a FIFO, a device,
    larger than its data can compress to, or that decompresses to more than its chunk holds,
    is a damaged map, said as one."""
    from compiler.reach.zarr_bounded import StoreError, read_array

    data = read_attributes(path)
    try:
        identity = MapIdentity.model_validate(data["identity"])
        grid = Grid.from_attributes(data["grid"])
    except (KeyError, TypeError, ValueError) as error:
        raise MapError(f"{path}: its metadata is damaged ({error})") from None
    shape = (len(identity.tcps), *grid.shape)
    if grid.size * len(identity.tcps) > MAX_VOXELS or min(grid.shape) < 1:
        raise MapError(f"{path}: a grid of {grid.shape} voxels is beyond what rolecast reads")
    try:
        values = read_array(Path(path), "R", shape, "int16").astype(np.int64)
    except StoreError as error:
        raise MapError(f"{path}: array R cannot be read ({error})") from None
    if np.any(values > identity.samples) or np.any(values < -1):
        raise MapError(f"{path}: R holds values outside -1..{identity.samples}")
    return ReachMap(str(path), identity, grid, values.astype(np.int16),
                    str(data.get("agent_type", "")), str(data.get("model", "")))


def array_of(group: Any, name: str) -> Any:
    """An array of the store, or MapError when the store has a group or nothing there."""
    import zarr

    if name not in group:
        raise MapError(f"{group.store} has no array {name}")
    array = group[name]
    if not isinstance(array, zarr.Array):
        raise MapError(f"{group.store}: {name} is not an array")
    return array


def mismatch(have: MapIdentity, want: MapIdentity) -> str | None:
    """What differs between a map's identity and what a compile needs, in words (None: it
    fits). The map may hold more TCPs than the agent uses."""
    if have.kind != want.kind or have.model_sha256 != want.model_sha256:
        return (f"it is a map of another model (model sha256 {have.model_sha256[:12]}, "
                f"{have.kind}); this one's is {want.model_sha256[:12]}")
    missing = [t for t in want.tcps if t not in have.tcps]
    if missing:
        return f"it has no TCP {', '.join(missing)} (its TCPs: {', '.join(have.tcps)})"
    if have.algorithm != want.algorithm:
        return (f"it was built by reachability algorithm {have.algorithm}; this rolecast "
                f"computes {want.algorithm}: build it again")
    for name, label in (("radius", "reach radius"), ("samples", "samples"), ("step", "step"),
                        ("seed", "seed"), ("tolerances", "IK tolerances"),
                        ("loop", "IK loop settings")):
        a, b = getattr(have, name), getattr(want, name)
        if a != b:
            return f"it was built with {label} {_show(name, a)}; this spec has {_show(name, b)}"
    return None


def _show(name: str, value: object) -> str:
    if name == "radius" and isinstance(value, float):
        return f"{value * 1000:g} mm"
    if name == "step" and isinstance(value, float):
        return f"{math.degrees(value):g} deg"
    return str(value)


def prepare_store(path: str | Path, identity: MapIdentity, grid: Grid, type_name: str,
                  source: str, stored: tuple[int, int, int]) -> list[Path]:
    """Ready an existing store of this very map for a build to continue (its lock held,
    compiler.base.lock): R and D must be laid out as this grid's (`stored` voxels a side per
    chunk), else MapError, said once before any work starts; a chunk file that cannot be read
    bounded (a FIFO, a device, a bomb, damaged) is removed, to be built again, as are the
    temporary folders of builds killed before they renamed theirs into place. The removed
    chunk files."""
    from compiler.reach.zarr_bounded import StoreError, read_array

    target = Path(path)
    for stray in target.parent.glob(f".{target.name}.*.new"):
        if stray.name[len(target.name) + 2:-4].isdigit() and stray.is_dir() \
                and not stray.is_symlink():
            shutil.rmtree(stray, ignore_errors=True)
    if not target.exists():
        return []
    if read_attributes(target) != attributes(identity, grid, type_name, source)[ATTRIBUTE]:
        return []  # another map: the build refuses it, saying so
    damaged: list[Path] = []
    tcps = len(identity.tcps)
    try:
        read_array(target, "R", (tcps, *grid.shape), "int16", damaged, chunk=(tcps, *stored))
        read_array(target, "D", grid.shape, "float32", damaged, chunk=stored)
    except StoreError as error:
        raise MapError(f"{path} cannot be built on ({error}): remove it or write to another "
                       "file") from None
    for file in damaged:
        file.unlink(missing_ok=True)
    return damaged
