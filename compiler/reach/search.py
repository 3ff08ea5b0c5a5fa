"""One reachability index: R of N points of eq. (2) for one TCP at one pose, searched in a few
batched rounds, and the configurations at the pose itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from compiler.bodies.ik_precheck import FULL, POSITION, BatchIK
from compiler.reach.problem import Job, TcpReach
from compiler.reach.sampling import about_z, oriented_frames, sphere_frames, turns
from compiler.reach.solvers import ChainSolvers, candidates, chain_solvers


def solve_job(job: Job) -> TcpReach:
    """R for one TCP at one pose, and the configurations at the pose itself."""
    solved = sphere_reached(job)
    # With no point of the sphere reached the cost stage never asks for a posture here (D = 0
    # makes the cost infinite), so the multi-start at the pose itself is not run.
    return pose_answer(job, len(solved), sorted(solved))


def sphere_reached(job: Job) -> list[int]:
    """The points of the sphere of eq. (2) around the job's centre that the TCP reaches, as
    indices into its N points: R is their count. The one per-point computation of D, which a
    reachability map (compiler.reach.map_build) runs at every voxel centre."""
    s = chain_solvers(job.urdf, job.kind, job.source, job.tcp, job.tolerances, job.loop)
    points, frames = sphere_frames(np.asarray(job.centre), job.radius, job.samples, job.seed)
    if job.orientation is not None:
        frames = oriented_frames(np.reshape(job.orientation, (3, 3)), len(points))
    # A point further from the chain's first joint than the chain is long is out for sure.
    inside = np.flatnonzero(np.linalg.norm(points - s.chain.root_origin, axis=1)
                            <= s.chain.reach + job.tolerances.position)
    spins = np.stack([about_z(k * job.step) for k in range(turns(job.step))])
    solved = _solve_turning(s, np.asarray(job.centre), points, frames, inside,
                            Turns.of(s, spins, job.step))
    return sorted(solved)


def pose_answer(job: Job, r: int, reached: list[int]) -> TcpReach:
    """A job's answer given its R: the configurations at the pose itself when R > 0 (the
    cost stage's candidates for the posture held there), none when R = 0 (D = 0 makes the cost
    infinite, so no posture is asked for). `reached` may be empty when R comes from a map."""
    s = chain_solvers(job.urdf, job.kind, job.source, job.tcp, job.tolerances, job.loop)
    solutions, reachable = _at_pose(s, job) if r > 0 else ([], False)
    names = [joint.name for joint in s.chain.joints]
    return TcpReach(tcp=job.tcp, R=r, N=job.samples, reachable=reachable, reached=reached,
                    solutions=[{name: float(v) for name, v in zip(names, q[s.chain.q_indices],
                                                                  strict=True)}
                               for q in solutions])


def pose_only(job: Job) -> TcpReach:
    """The configurations at the pose alone, for a job whose D a map gives (R here is a
    placeholder the caller replaces with the map's)."""
    return pose_answer(job, 1, [])


Solved = dict[int, tuple[np.ndarray, np.ndarray]]
"""point index -> (placo's validated configuration, the target frame it reaches)"""


SEED_ROUNDS = 2
"""The seeds after the first are tried in this many batched rounds, each on the points the
rounds before left open: one round carries rows for points a few seeds would have solved,
many rounds pay the fixed cost of a batched step many times (2 was the cheapest of 1-3 for 12
seeds at six Panda poses, by 2-5 %, measured)."""


@dataclass(frozen=True)
class Turns:
    """How the turns of eq. (2) are tried for one chain at one step.

    `sign` != 0: the TCP's z axis lies on the last joint's axis
    (compiler.bodies.ik_precheck.BatchIK.turn_sign), so the frame turned by k steps is reached at q
    exactly when the unturned one is reached with that joint at q - sign * k * step. One pre-check
    row per (point, seed), in a pre-check whose last joint's range is widened by (T - 1) steps to
    take in every turn, then stands for all T turns; its answer maps back to the turn that puts that
    joint inside its real range, and placo validates that turned frame with the real limits. Exact
    when the step is no wider than the joint's range (then the widened range has no gap); else
    `sign` is 0 and the turns are tried one by one. On the Panda this makes an attempt one row
    instead of six: with 12 seeds, half the work of trying the turns one by one for 9 fewer points
    of 3000 over 30 spheres (2095 vs 2104, measured)."""

    spins: np.ndarray
    """(T, 3, 3): the turns about z"""
    step: float
    sign: int
    batch: BatchIK
    """The pre-check the rows run in: the chain's own, or the one with the widened range."""

    @classmethod
    def of(cls, s: ChainSolvers, spins: np.ndarray, step: float) -> Turns:
        sign, lower, upper = s.batch.turn_sign, s.chain.lower, s.chain.upper
        if not sign or len(spins) < 2 or step > upper[-1] - lower[-1]:
            return cls(spins, step, 0, s.batch)
        span = (len(spins) - 1) * step
        if sign > 0:
            lower = lower.copy()
            lower[-1] -= span
        else:
            upper = upper.copy()
            upper[-1] += span
        return cls(spins, step, sign, s.batch.with_limits(lower, upper))

    def unturn(self, s: ChainSolvers, rot: np.ndarray,
               q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(frame, chain values) of the attempt a pre-check row stands for, for placo."""
        if not self.sign:
            return rot, q
        lower, upper = s.chain.lower[-1], s.chain.upper[-1]
        bound = lower if self.sign > 0 else upper
        k = max(0, math.ceil(self.sign * (bound - q[-1]) / self.step - 1e-9))
        k = min(k, len(self.spins) - 1)
        q = q.copy()
        q[-1] = min(max(q[-1] + self.sign * k * self.step, lower), upper)
        return rot @ self.spins[k], q


def _placed_seeds(turns: Turns, centre: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """The seeds (K, n) moved by the position-only pre-check to put the TCP at the centre.

    Every attempt then starts 25 mm from its target instead of anywhere in the workspace, so it
    needs fewer steps and the first seed leaves fewer points open: over 30 Panda spheres
    more D (2095 vs 2085 points of 3000) for about 20 % less work (measured). One short
    batched solve of K rows; where the centre is out of reach the seeds end as near as they
    get, which is still a start.
    """
    count = len(seeds)
    q, _, _ = turns.batch.solve(np.tile(centre, (count, 1)), np.tile(np.eye(3), (count, 1, 1)),
                                np.full(count, POSITION), seeds)
    return q


def _solve_turning(s: ChainSolvers, centre: np.ndarray, points: np.ndarray, frames: np.ndarray,
                   inside: np.ndarray, turns: Turns) -> Solved:
    """The turns of eq. (2) from every seed, in a few batched rounds instead of one IK loop per
    attempt.

    The attempts of a point (seed, turn) are independent, so they need not run one after
    another. The first round tries every point's position alone (a point that no orientation
    reaches skips all its attempts, 3.5-6x cheaper at unreachable points) together with its
    first attempt, from the first seed; when the turns are tried one by one (`Turns`) the
    second tries the other turns of the points still open from that seed; then the other seeds
    try every turn of the points still open, in SEED_ROUNDS rounds. A point takes its first
    attempt, in (seed, turn) order, that placo solves and validates. The position check runs
    from the first seed only: at 46 Panda spheres, 6 of them at the edge of the workspace where
    it rejected 486 points, no point it rejected had a solution from any of 24 seeds (placed
    and not) at any turn (measured).
    """
    solved: Solved = {}
    n = len(inside)
    if not n:
        return solved
    seeds = _placed_seeds(turns, centre, s.seeds)
    mode = np.where(np.arange(2 * n) < n, POSITION, FULL)
    q, reached, unfinished = turns.batch.solve(np.concatenate([points[inside]] * 2),
                                               np.concatenate([frames[inside]] * 2), mode,
                                               seeds[0])
    placed = reached[:n] | unfinished[:n]
    for i in np.flatnonzero(placed & (reached[n:] | unfinished[n:])):
        point = int(inside[i])
        _attempt(s, solved, point, points[point], *turns.unturn(s, frames[point], q[n + i]))
    still = np.array([p for p in inside[placed] if int(p) not in solved], dtype=int)
    spins = turns.spins[:1] if turns.sign else turns.spins
    _round(s, solved, points, frames, still, turns, spins[1:], seeds[:1])
    for group in np.array_split(np.arange(1, len(seeds)), SEED_ROUNDS):
        still = np.array([p for p in still if int(p) not in solved], dtype=int)
        _round(s, solved, points, frames, still, turns, spins, seeds[group])
    return solved


def _round(s: ChainSolvers, solved: Solved, points: np.ndarray, frames: np.ndarray,
           still: np.ndarray, turns: Turns, spins: np.ndarray, seeds: np.ndarray) -> None:
    """Every (seed, turn) of every point in `still`, batched; placo in that order per point."""
    width = len(seeds) * len(spins)
    if not len(still) or not width:
        return
    rotations = (frames[still][:, None, None] @ spins[None, None]).repeat(len(seeds), axis=1)
    rotations = rotations.reshape(-1, 3, 3)
    starts = np.tile(np.repeat(seeds, len(spins), axis=0), (len(still), 1))
    q, reached, unfinished = turns.batch.solve(np.repeat(points[still], width, axis=0),
                                               rotations, np.full(len(rotations), FULL),
                                               starts)
    for i, point in enumerate(still):
        for row in range(i * width, (i + 1) * width):
            if (reached[row] or unfinished[row]) and _attempt(
                    s, solved, int(point), points[point],
                    *turns.unturn(s, rotations[row], q[row])):
                break


def _attempt(s: ChainSolvers, solved: Solved, index: int, point: np.ndarray, rot: np.ndarray,
             start: np.ndarray) -> bool:
    """placo from the pre-check's answer for this very frame; recorded when it validates."""
    target = np.eye(4)
    target[:3, :3], target[:3, 3] = rot, point
    solution = s.placo.solve(target, start)
    if solution is None:
        return False
    solved[index] = (solution, target)
    return True


def _at_pose(s: ChainSolvers, job: Job) -> tuple[list[np.ndarray], bool]:
    """Every configuration the seeds reach at the pose itself (its orientation, if it has one,
    unturned), and whether its position is reachable at all.

    These are the cost stage's candidates for the posture at the pose; none is replaced by a
    solution of a nearby sphere point or another orientation. With none, a second multi-start
    on the position alone tells "out of reach" from "orientation out of reach".
    """
    centre = np.asarray(job.centre)
    rotation = None if job.orientation is None else np.reshape(job.orientation, (3, 3))
    solutions = candidates(s, centre, rotation)
    if solutions or rotation is None:
        return solutions, bool(solutions)
    return solutions, bool(candidates(s, centre))
