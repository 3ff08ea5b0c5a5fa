"""What a reachability map is of: its model and sampling (`MapIdentity`) and its voxel grid.

A map holds, at every voxel centre of a grid in the agent's own frame, R of eq. (2) for each TCP:
the very number the reachability stage computes for a pose at that point (compiler.reach.search.
sphere_reached, with the centre rounded and the sampling seed derived from it as for a pose), so
a map's value at a voxel centre is the exact D there. `MapIdentity` is everything that answer
depends on besides the point; a map is used only for a model and settings equal to its own.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import asdict, dataclass

import numpy as np

from compiler.base.choices import AgentKind
from compiler.base.models import Model
from compiler.bodies.ik_settings import LoopSettings, Tolerances
from compiler.reach.problem import ALGORITHM, KEY_DIGITS

CHUNK = 8
"""Voxels along each axis of a chunk: 512 voxels, the unit of work, of storage and of resuming
(a Panda chunk inside its reach is about 10 s on one core, so a killed build loses little and
a progress bar moves)."""


class MapIdentity(Model):
    """Everything a map's values depend on besides the voxel: a map answers for a model and
    sampling only when this is equal (compiler.reach.map_file.mismatch says what differs)."""

    kind: AgentKind
    model_sha256: str
    """sha256 of the URDF text (a human's generated model: of its stature and mass)"""
    tcps: tuple[str, ...]
    radius: float
    samples: int
    step: float
    seed: int
    tolerances: dict[str, float]
    loop: dict[str, int | float]
    algorithm: int = ALGORITHM

    @classmethod
    def of(cls, kind: AgentKind, urdf: str, tcps: tuple[str, ...], radius: float, samples: int,
           step: float, seed: int, tolerances: Tolerances | None = None,
           loop: LoopSettings | None = None) -> MapIdentity:
        return cls(kind=kind, model_sha256=hashlib.sha256(urdf.encode()).hexdigest(),
                   tcps=tcps, radius=radius, samples=samples, step=step, seed=seed,
                   tolerances=asdict(tolerances or Tolerances()),
                   loop=asdict(loop or LoopSettings()))

    @property
    def digest(self) -> str:
        text = json.dumps(self.model_dump(mode="json"), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def rounded(value: float) -> float:
    """As compiler.reach.problem rounds a pose in the agent frame before it is solved."""
    return round(float(value), KEY_DIGITS) + 0.0


@dataclass(frozen=True)
class Grid:
    """Voxel centres origin + index * resolution (agent frame, m), `shape` of them per axis."""

    origin: tuple[float, float, float]
    resolution: float
    shape: tuple[int, int, int]
    chunk: tuple[int, int, int] = (CHUNK, CHUNK, CHUNK)

    @classmethod
    def of_region(cls, low: tuple[float, float, float], high: tuple[float, float, float],
                  resolution: float, chunk: int = CHUNK) -> Grid:
        """The voxel centres on multiples of the resolution that cover [low, high] per axis."""
        start = [math.floor(lo / resolution + 1e-9) for lo in low]
        stop = [math.ceil(hi / resolution - 1e-9) for hi in high]
        shape = tuple(max(1, b - a + 1) for a, b in zip(start, stop, strict=True))
        origin = tuple(rounded(a * resolution) for a in start)
        return cls(origin, resolution, shape, (chunk, chunk, chunk))  # type: ignore[arg-type]

    @property
    def size(self) -> int:
        # Python integers: numpy's int64 product wraps for an absurd resolution and a huge grid
        # would pass for a small one.
        return math.prod(int(n) for n in self.shape)

    @property
    def high(self) -> tuple[float, float, float]:
        return tuple(rounded(o + (n - 1) * self.resolution)  # type: ignore[return-value]
                     for o, n in zip(self.origin, self.shape, strict=True))

    def axis(self, k: int) -> np.ndarray:
        """The centres along axis k, rounded as a pose is."""
        return np.array([rounded(self.origin[k] + i * self.resolution)
                         for i in range(self.shape[k])])

    def cell(self, point: tuple[float, float, float]
             ) -> tuple[tuple[int, int, int], tuple[float, float, float]] | None:
        """The trilinear cell around a point: its lowest voxel's index and the point's
        fractions towards the next voxel per axis, or None outside the grid. The one rule the
        lookup (map_file.ReachMap.d_at) and the choice of chunks to build (map_targets.around)
        share, so a spec's map holds every voxel its lookups read."""
        low: list[int] = []
        weights: list[float] = []
        for p, o, n in zip(point, self.origin, self.shape, strict=True):
            v = (p - o) / self.resolution
            if v < -1e-9 or v > n - 1 + 1e-9:
                return None
            i = min(max(int(math.floor(v + 1e-9)), 0), max(n - 2, 0))
            low.append(i)
            weights.append(min(max(v - i, 0.0), 1.0) if n > 1 else 0.0)
        return (low[0], low[1], low[2]), (weights[0], weights[1], weights[2])

    def chunks(self) -> list[tuple[int, int, int]]:
        """Every chunk's index in the chunk grid, in C order (the build's order)."""
        counts = [math.ceil(n / c) for n, c in zip(self.shape, self.chunk, strict=True)]
        return list(itertools.product(*(range(c) for c in counts)))  # type: ignore[arg-type]

    def slices(self, index: tuple[int, int, int]) -> tuple[slice, slice, slice]:
        return tuple(slice(i * c, min((i + 1) * c, n))  # type: ignore[return-value]
                     for i, c, n in zip(index, self.chunk, self.shape, strict=True))

    def centres(self, index: tuple[int, int, int]) -> np.ndarray:
        """(M, 3) voxel centres of one chunk, in C order of its (x, y, z) indices."""
        axes = [self.axis(k)[s] for k, s in enumerate(self.slices(index))]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1)

    def as_attributes(self) -> dict[str, object]:
        return {"origin": list(self.origin), "resolution": self.resolution,
                "shape": list(self.shape), "chunk": list(self.chunk)}

    @classmethod
    def from_attributes(cls, data: dict[str, object]) -> Grid:
        origin = tuple(float(v) for v in data["origin"])  # type: ignore[attr-defined]
        shape = tuple(int(v) for v in data["shape"])  # type: ignore[attr-defined]
        chunk = tuple(int(v) for v in data["chunk"])  # type: ignore[attr-defined]
        if len(origin) != 3 or len(shape) != 3 or len(chunk) != 3:
            raise ValueError("a grid has three axes")
        resolution = float(data["resolution"])  # type: ignore[arg-type]
        if not (math.isfinite(resolution) and resolution > 0.0):
            raise ValueError(f"a grid's resolution must be a length above zero, not {resolution}")
        if not all(math.isfinite(v) for v in origin):
            raise ValueError(f"a grid's origin must be finite, not {list(origin)}")
        if min(shape) < 1 or min(chunk) < 1:
            raise ValueError("a grid has at least one voxel and one voxel per chunk per axis")
        return cls(origin, resolution, shape, chunk)
