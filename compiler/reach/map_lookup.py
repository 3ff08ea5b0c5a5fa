"""D of one (agent, pose) read from the reachability maps that answer for it, or why not.

A map answers for a problem when its identity is the problem's own (same model, TCPs, sampling,
tolerances, ALGORITHM: compiler.reach.map_file.mismatch) and the pose, mapped into the agent's
frame exactly as the reachability stage maps it, lies inside its grid. Moving an agent's base
therefore only moves the poses within its maps. Of several maps that answer, the finest grid is
read (then the first given). An oriented pose is never read from a map: its D counts the pose's
own orientation, a map the radial frames of eq. (2), so the exact computation answers it.

Nor is a pose at the reach edge. D falls from near 1 to 0 within a few centimetres where an arm
runs out of reach (a worker's hand: 0.99, 0.92, 0.80, 0.48, 0 at 2.5 cm steps, measured), so a
cell with that cliff inside it is no smooth function to interpolate: over 30 points at a
worker's reach edge trilinear D was off by 0.053 on average and 0.17 at worst (issue 22; one
task of 30 changed agent). A cell whose corners include a D below EDGE (at the edge, or beyond
it), or whose corners differ by more than SPREAD for a TCP, is therefore computed exactly, by
the reachability stage's own computation (compiler.reach.pool runs the pose's jobs as it does
without maps), and the plan's `reach_sources` says so with the map and the corners' D.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from compiler.bodies.ik_settings import LoopSettings, Tolerances
from compiler.reach.map_file import LOOKUP, Lookup, ReachMap, mismatch
from compiler.reach.map_grid import MapIdentity
from compiler.reach.problem import ReachProblem, ReachSource, in_agent_frame

ORIENTED = "an oriented pose: a map holds the radial frames of eq. (2) only"

EDGE_NOTE = "at the reach edge"
"""How the note of a pose computed exactly at the reach edge starts (the plan's reach_sources)."""

EDGE = 0.05
"""A corner of a pose's cell with D below this is at the reach edge or beyond it: the pose is
computed exactly (an unreachable point is the cheapest to compute: its position alone is
refused before any orientation is tried)."""

SPREAD = 0.15
"""Corners of one cell whose D differ by more than this hold a cliff of D: computed exactly.
Just inside the edge D is concave (0.99, 0.92, 0.80 across one 5 cm cell of a worker's hand), so
interpolation reads it low by about a quarter of the corners' spread at mid-cell: 0.15 keeps
that under 0.04. Over 200 seeded points in a 30 x 20 x 30 cm box across a worker's reach edge
(a 5 cm map), |D - exact| was at most 0.29 interpolated everywhere, 0.13 with EDGE alone, 0.036
with SPREAD 0.3 or 0.15 (70 and 83 of the 200 points exact); 30 points nearer the edge
(tests/test_map_edge.py) read 0.056 at 0.3 (measured)."""


@dataclass(frozen=True)
class MapAnswer:
    """D per TCP at one (agent, pose), from one map."""

    d: dict[str, float]
    source: ReachSource


def problem_identity(problem: ReachProblem, tcps: tuple[str, ...],
                     tolerances: Tolerances) -> MapIdentity:
    return MapIdentity.of(problem.kind, problem.urdf, tcps, problem.radius, problem.samples,
                          problem.step, problem.seed, tolerances, LoopSettings())


def fitting(maps: Sequence[ReachMap], identity: MapIdentity) -> list[ReachMap]:
    """The maps that answer for this identity, finest grid first (then in the order given)."""
    found = [m for m in maps if mismatch(m.identity, identity) is None]
    return sorted(found, key=lambda m: m.grid.resolution)


def answer(problem: ReachProblem, tcps: tuple[str, ...], maps: Sequence[ReachMap],
           tolerances: Tolerances, method: Lookup = LOOKUP) -> MapAnswer | ReachSource:
    """D per TCP from the first fitting map that holds the pose, else where D must come from
    (the exact computation) and why."""
    if problem.rpy is not None:
        return ReachSource(note=ORIENTED)
    candidates = fitting(maps, problem_identity(problem, tcps, tolerances))
    if not candidates:
        return ReachSource(note="no map of this model and sampling")
    centre, _ = in_agent_frame(problem)
    for reach_map in candidates:
        values = {tcp: reach_map.d_at(tcp, centre, method) for tcp in tcps}
        if all(v is not None for v in values.values()):
            steep = at_edge(reach_map, tcps, centre)
            if steep is not None:
                return ReachSource(note=f"{EDGE_NOTE} in the map ({reach_map.path}): "
                                   f"{steep} at {_point(centre)} in the agent's frame, "
                                   f"{reach_map.grid.resolution * 100:g} cm grid: computed "
                                   "exactly")
            return MapAnswer({t: float(v) for t, v in values.items() if v is not None},
                             ReachSource(source="map", map=reach_map.path,
                                         note=f"{method} at {_point(centre)} in the agent's "
                                         f"frame, {reach_map.grid.resolution * 100:g} cm grid"))
    names = ", ".join(m.path for m in candidates)
    if any(m.grid.cell(centre) is not None for m in candidates):
        # Inside a grid, but next to a voxel its build has not reached (killed, or a region
        # that stopped short): say so, the remedy is to resume the build, not a larger region.
        return ReachSource(note=f"not built in the map ({names}) around {_point(centre)} in "
                           "the agent's frame: a partial build (run the same `rolecast map` "
                           "again to finish it)")
    return ReachSource(note=f"outside the map ({names}): {_point(centre)} in the agent's frame")


def at_edge(reach_map: ReachMap, tcps: tuple[str, ...],
            centre: tuple[float, float, float]) -> str | None:
    """Why the cell around `centre` is not to be interpolated for one of the TCPs (its
    corners' D, in words), or None: smooth enough (EDGE, SPREAD)."""
    cell = reach_map.grid.cell(centre)
    if cell is None:
        return None
    low = cell[0]
    samples = reach_map.identity.samples
    for tcp in tcps:
        t = reach_map.identity.tcps.index(tcp)
        block = reach_map.R[t, low[0]:low[0] + 2, low[1]:low[1] + 2, low[2]:low[2] + 2]
        least, most = float(np.min(block)) / samples, float(np.max(block)) / samples
        if least < EDGE or most - least > SPREAD:
            return f"the corners of its cell read D {least:.2f} to {most:.2f} for {tcp}"
    return None


def _point(centre: tuple[float, float, float]) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in centre) + ") m"
