"""D of one (agent, pose) read from the reachability maps that answer for it, or why not.

A map answers for a problem when its identity is the problem's own (same model, TCPs, sampling,
tolerances, ALGORITHM: compiler.reach.map_file.mismatch) and the pose, mapped into the agent's
frame exactly as the reachability stage maps it, lies inside its grid. Moving an agent's base
therefore only moves the poses within its maps. Of several maps that answer, the finest grid is
read (then the first given). An oriented pose is never read from a map: its D counts the pose's
own orientation, a map the radial frames of eq. (2), so the exact computation answers it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from compiler.bodies.ik_settings import LoopSettings, Tolerances
from compiler.reach.map_file import LOOKUP, Lookup, ReachMap, mismatch
from compiler.reach.map_grid import MapIdentity
from compiler.reach.problem import ReachProblem, ReachSource, in_agent_frame

ORIENTED = "an oriented pose: a map holds the radial frames of eq. (2) only"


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


def _point(centre: tuple[float, float, float]) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in centre) + ") m"
