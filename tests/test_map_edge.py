"""Maps at a person's reach edge (issue 22): D read from a map where a worker's reach ends is
as close to the exact D as anywhere, because a cell whose corners straddle the edge is computed
exactly instead of interpolated, and the plan says which D came from where.

One map of a worker (`rolecast map worker --region ...` on a LocalCluster of one worker) over a
box across the reach edge in front of them, 5 x 2 x 5 voxels at 5 cm; 30 seeded random points
in it, D through the compile's reachability stage with the map against D computed exactly.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
LOW, HIGH = (0.85, 0.0, 0.75), (1.05, 0.05, 0.95)
"""In the worker's frame (between the soles, x ahead): at 0.85 m high a hand reaches 0.95 m
ahead fully and nothing at 1.0 m (measured), so the box runs from full reach to none."""
POINTS = 30


def _rolecast(*args: str, cache: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(cache))
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


def _spec(folder: Path, points: list[tuple[float, float, float]], map_name: str | None) -> Path:
    """A worker at the world's origin (so the world frame is theirs) holding a part at every
    point: one (agent, pose) per point."""
    poses = "\n".join(f"pose p{k} = ({x:.4f}, {y:.4f}, {z:.4f})"
                      for k, (x, y, z) in enumerate(points))
    last = len(points) - 1
    feeds = "\n".join(f"  join {'P' if k == 0 else f'S{k - 1}'}, Q{k} -> "
                      f"{'edge' if k == last else f'S{k}'} "
                      f"{{ task hold{k}: hold Q{k} at p{k} for 1 s }}"
                      for k in range(len(points)))
    parts = "\n".join(f"part Q{k} {{ mass 100 g }}" for k in range(len(points)))
    settings = f'\nsettings {{ map "{map_name}" }}\n' if map_name else ""
    spec = folder / ("mapped.asm" if map_name else "exact.asm")
    spec.write_text(f'import "worker"\n{poses}\npart P {{ mass 100 g }}\n{parts}\n'
                    f"agent operator : worker {{ base (0, 0, 0) }}\n"
                    f"assembly edge {{\n{feeds}\n}}\n{settings}")
    return spec


@pytest.fixture(scope="module")
def edge(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[tuple[float, ...]]]:
    folder = tmp_path_factory.mktemp("edge")
    region = ",".join(f"{a}:{b}" for a, b in zip(LOW, HIGH, strict=True))
    built = _rolecast("map", "worker", "--region", region, "--chunk", "2", "--workers", "1",
                      "-o", str(folder / "worker.zarr"), cache=folder / "cache")
    assert built.returncode == 0, built.stderr
    rng = np.random.default_rng(22)
    inner_low, inner_high = np.array(LOW), np.array(HIGH)
    points = [tuple(round(float(v), 4) for v in inner_low + rng.random(3)
                    * (inner_high - inner_low)) for _ in range(POINTS)]
    return folder, points


def _reach(spec: Path, cache: Path) -> dict[str, tuple[float, str, str | None]]:
    """D, its source and note per pose, from the reachability stage a compile runs."""
    from compiler.cost.analysis import analyse

    os.environ["ROLECAST_CACHE_DIR"] = str(cache)
    try:
        analysis = analyse(spec, workers=1)
    finally:
        del os.environ["ROLECAST_CACHE_DIR"]
    return {pose: (r.D, r.source.source, r.source.note)
            for (_, pose), r in analysis.reach.items()}


def test_d_at_a_worker_s_reach_edge_agrees_with_the_exact_d(
        edge: tuple[Path, list[tuple[float, float, float]]]) -> None:
    folder, points = edge
    cache = folder / "cache"
    exact = _reach(_spec(folder, points, None), cache)
    mapped = _reach(_spec(folder, points, "worker.zarr"), cache)
    exact_d = np.array([exact[f"p{k}"][0] for k in range(POINTS)])
    mapped_d = np.array([mapped[f"p{k}"][0] for k in range(POINTS)])
    assert 0 < int(np.sum((exact_d > 0) & (exact_d < 0.9))), "no point lies on the edge"
    assert np.any(exact_d == 0) and np.any(exact_d > 0.8), "the box does not cross the edge"
    error = np.abs(mapped_d - exact_d)
    assert error.mean() <= 0.02 and error.max() <= 0.05, (error.mean(), error.max())
    # Which D came from where: some from the map, the edge's computed exactly, saying why.
    sources = [mapped[f"p{k}"] for k in range(POINTS)]
    from_map = [s for s in sources if s[1] == "map"]
    at_edge = [s for s in sources if s[1] == "exact"]
    assert from_map and at_edge
    assert all(s[2] is not None and s[2].startswith("at the reach edge in the map (worker.zarr)")
               and "computed exactly" in s[2] for s in at_edge), at_edge[0][2]
