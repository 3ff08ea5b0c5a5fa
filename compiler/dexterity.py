"""Agent dexterity: the reachability index D = R / N of eq. (2), per (agent, action pose).

Section III.B of the paper: the action's position is mapped into the agent's frame; N points are
drawn uniformly on a sphere of radius r around it; each gets a TCP frame whose z axis is radial,
pointing at the centre; IK is tried, and on failure the frame is turned about its z axis by the
step until a solution is found or the turns run out. R counts the points with a valid solution.
"IK is tried" means: from several fixed seeds (compiler.ik.start_seeds), because R is about
whether a solution exists and one local IK from one seed misses some that do. A pose with an
orientation gives every point that orientation instead of the radial one (`oriented_frames`).
A human stands with the soles and the waist held and D is computed for each hand; which hand a
task uses is the cost stage's choice (compiler.cost). Robots have a fixed base.

Beside R, a job returns every configuration the seeds reach at the pose itself (`_at_pose`):
the candidates for the posture the effort stage holds there.

Work is split into jobs, one per (agent model, TCP, pose in the agent frame): a job's answer
depends on nothing else, so jobs run in a process pool in any order and are cached on disk under
a hash of their inputs; the sampling seed of a job is derived from the spec's seed and the pose,
never from the order of the jobs, so the number of workers cannot change a result.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
import threading
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass, field
from functools import cached_property, lru_cache
from importlib import metadata
from multiprocessing import get_context
from multiprocessing.context import BaseContext
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError
from rich.bar import Bar
from rich.table import Table
from rich.text import Text

from compiler.cost_table import Reach
from compiler.ik import (
    FULL,
    POSITION,
    BatchIK,
    LoopSettings,
    PlacoIK,
    Tolerances,
    solve_target,
    start_seeds,
)
from compiler.kinematics import AgentKind, AgentModel, Chain, rotation, transform
from compiler.reach_cache import ReachCache
from compiler.spec import Placement, Settings, Vec3

ALGORITHM = 5
"""Bump when the computation changes what it returns: it is part of every cache key.
1: one seed. 3: up to LoopSettings.starts seeds, placed at the centre; turns folded into the
last joint where that is exact (`_Turns`). 4: the sphere is a turned Fibonacci lattice.
5: every configuration the seeds reach at the pose itself instead of one; an oriented pose's
frames keep its orientation; seeds over one turn of a joint that turns all the way round.
2 was taken by unfinished versions of 3 whose
entries sit in caches that other sessions filled meanwhile, so it is never to be used."""

KEY_DIGITS = 9
"""A pose in the agent frame is rounded to 1e-9 m (and rotation entries to 1e-9) before it is
hashed and solved, so float noise from mapping it cannot split one problem into two keys."""


@lru_cache(maxsize=1)
def _version() -> str:
    try:
        return metadata.version("rolecast")
    except metadata.PackageNotFoundError:
        return "unknown"


# -- problems and results ----------------------------------------------------------------------


@dataclass(frozen=True)
class ReachProblem:
    """One (agent, pose) whose reachability index the cost stage needs."""

    agent: str
    pose: str
    kind: AgentKind
    urdf: str
    """The URDF text (compiler.kinematics.read_urdf reads a file; the human model generates it)."""
    base: Placement
    position: Vec3
    """m, world frame"""
    rpy: Vec3 | None = None
    """World orientation when the pose is oriented: the representative q then holds it."""
    tcp: tuple[str, ...] = ()
    """Empty: the model's default (a robot's tool frame, a human's two hands)."""
    radius: float = 0.025
    samples: int = 100
    step: float = math.pi / 3
    seed: int = 7
    source: str = "URDF"
    """How error messages name the model (its path)."""

    @property
    def key(self) -> tuple[str, str]:
        return (self.agent, self.pose)

    @classmethod
    def from_settings(cls, settings: Settings, **fields: Any) -> ReachProblem:
        """A problem with the sampling of the spec's `settings` block."""
        return cls(radius=settings.reach_radius, samples=settings.samples, step=settings.step,
                   seed=settings.seed, **fields)


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class TcpReach(_Model):
    """The answer of one job: R of N with one TCP, and the configurations at the pose itself."""

    tcp: str
    R: int
    N: int
    solutions: list[dict[str, float]]
    """The chain's joints (rad or m) of every distinct valid IK solution that the seeds reach at
    the pose itself, with its orientation when it has one (compiler.ik.solve_target); the other
    joints stay at the model's rest. The cost stage chooses among them (an ergonomic posture)."""
    reachable: bool
    """Whether the TCP reaches the pose's position at all: False with no solutions means out of
    reach, True with none means only the pose's orientation is out of reach. With R = 0 neither
    is looked for (False, no solutions): the pose is out of reach for eq. (2) already."""
    reached: list[int]
    """The R points with a valid IK solution, as indices into the sphere's N points
    (`sphere_points`), ascending: the per-point answers behind R, so a picture of the sphere
    shows which frames the agent reaches. Required, so a cache entry written before it existed
    fails validation and is recomputed (with the same R: the computation did not change)."""


class ReachResult(_Model):
    """D for one (agent, pose): the better TCP's R / N, and what every TCP scored."""

    R: int
    N: int
    D: float
    tcp: str
    hand: str | None
    """'left' or 'right' for a human, None for a robot."""
    q: dict[str, float]
    """Every joint (rad or m) at the first solution at the pose of the better TCP (empty when it
    has none); the cost stage chooses its own among `tcps[...].solutions`."""
    by_tcp: dict[str, int]
    """R of each TCP tried."""
    tcps: dict[str, TcpReach]
    """Every TCP's answer, in the order the agent lists its TCPs."""

    def to_reach(self) -> Reach:
        return Reach(R=self.R, N=self.N, D=self.D, hand=self.hand, tcp=self.tcp, q=dict(self.q))


Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class _Job:
    """Everything one index depends on; its hash is the cache key."""

    urdf: str
    kind: AgentKind
    source: str
    tcp: str
    centre: tuple[float, float, float]
    orientation: tuple[float, ...] | None
    radius: float
    samples: int
    step: float
    seed: int
    tolerances: Tolerances
    loop: LoopSettings = field(default_factory=LoopSettings)

    @cached_property
    def key(self) -> str:
        fields = {
            "algorithm": ALGORITHM, "rolecast": _version(),
            "urdf": hashlib.sha256(self.urdf.encode()).hexdigest(), "kind": self.kind,
            "tcp": self.tcp, "centre": self.centre, "orientation": self.orientation,
            "radius": self.radius, "samples": self.samples, "step": self.step, "seed": self.seed,
            "tolerances": asdict(self.tolerances), "loop": asdict(self.loop),
        }
        return hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()


def _in_agent_frame(problem: ReachProblem) -> tuple[Vec3, tuple[float, ...] | None]:
    """The pose mapped into the agent's frame (section III.B), rounded for the key."""
    inverse = np.linalg.inv(transform(problem.base))
    x, y, z = (_rounded(v) for v in inverse[:3, :3] @ np.asarray(problem.position)
               + inverse[:3, 3])
    orientation = None
    if problem.rpy is not None:
        local = inverse[:3, :3] @ rotation(problem.rpy)
        orientation = tuple(_rounded(v) for v in local.ravel())
    return (x, y, z), orientation


def _rounded(value: float) -> float:
    return round(float(value), KEY_DIGITS) + 0.0  # + 0.0 turns -0.0 into 0.0


def _sampling_seed(seed: int, centre: Iterable[float], radius: float, samples: int) -> int:
    """A job's seed from the spec's seed and the pose, so that it is independent of job order.

    Both hands of a human and every agent at the same relative pose see the same points.
    """
    text = json.dumps([seed, list(centre), radius, samples])
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little")


# -- one index ---------------------------------------------------------------------------------


def sphere_frames(centre: np.ndarray, radius: float, samples: int,
                  seed: int) -> tuple[np.ndarray, np.ndarray]:
    """N points spread uniformly over the sphere, and their TCP rotations.

    The points are a Fibonacci lattice turned by a seeded, uniformly random rotation: each point
    is still uniformly distributed on the sphere, as eq. (2) asks, but the N points cover it
    evenly instead of clumping as independent draws do. With independent points D at one pose
    moved by about 0.05 from one seed to the next (the Panda at the paper's bench: 0.68 to 0.92
    over 30 seeds); with the turned lattice by about 0.01, so D reflects the geometry, not the
    luck of a seed.

    A frame's z axis points from its point to the centre; its x axis is the agent's x (or y, when
    z is within 25 deg of x) made orthogonal to z, so the first attempt of every point is fixed.
    """
    rng = np.random.default_rng(seed)
    k = np.arange(samples) + 0.5
    height = 1.0 - 2.0 * k / samples
    ring = np.sqrt(np.clip(1.0 - height**2, 0.0, 1.0))
    angle = k * math.pi * (3.0 - math.sqrt(5.0))
    lattice = np.stack([ring * np.cos(angle), ring * np.sin(angle), height], axis=1)
    quaternion = rng.standard_normal(4)
    w, qx, qy, qz = quaternion / np.linalg.norm(quaternion)
    turn = np.array([
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * w), 2 * (qx * qz + qy * w)],
        [2 * (qx * qy + qz * w), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * w)],
        [2 * (qx * qz - qy * w), 2 * (qy * qz + qx * w), 1 - 2 * (qx * qx + qy * qy)],
    ])
    radial = lattice @ turn.T
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    points = centre + radius * radial
    z = -radial
    helper = np.where(np.abs(z[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    x = helper - z * np.sum(helper * z, axis=1, keepdims=True)
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z, x)
    return points, np.stack([x, y, z], axis=2)


def sphere_points(problem: ReachProblem) -> np.ndarray:
    """The N points of a problem's sphere in the world frame, in the order `TcpReach.reached`
    indexes them: the very points its jobs solved (same centre, same derived seed)."""
    centre, _ = _in_agent_frame(problem)
    seed = _sampling_seed(problem.seed, centre, problem.radius, problem.samples)
    local, _ = sphere_frames(np.asarray(centre), problem.radius, problem.samples, seed)
    base = transform(problem.base)
    return np.asarray(local @ base[:3, :3].T + base[:3, 3])


def turns(step: float) -> int:
    """Attempts per point: the turns k * step for k = 0, 1, ... while k * step < 360 deg."""
    return max(1, math.ceil(2.0 * math.pi / step - 1e-9))


def _about_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass
class _Solvers:
    model: AgentModel
    chain: Chain
    batch: BatchIK
    placo: PlacoIK
    seeds: np.ndarray
    """(LoopSettings.starts, n) chain values: compiler.ik.start_seeds"""
    symmetric: tuple[_Solvers, ...] = ()
    """A human's chain with the trunk held symmetric: upright (every trunk joint at 0), and bent
    forward only (lateral bend and axial rotation at 0); the same seeds for the other joints."""


def candidates(s: _Solvers, position: np.ndarray,
               rotation: np.ndarray | None = None) -> list[np.ndarray]:
    """Every distinct valid configuration the seeds reach at a target: the candidates for the
    posture held there (compiler.cost chooses the one with the least static effort).

    A human's candidates are the postures with a symmetric trunk (`_Solvers.symmetric`: upright,
    or bent forward without a twist or a sideways bend) when the target has any; only when it
    has none, the trunk's three joints are free. Ergonomic guidance on static postures treats an
    asymmetric trunk, twisted or bent sideways, as a risk of its own, whatever the torque; and a
    static torque cannot see it (gravity has no moment about the trunk's long axis), so the
    choice by static effort alone took, at the paper's bench, a trunk turned 43 deg (measured).
    Left free, the chain's seeds start the trunk anywhere in its range and the IK moves it as
    freely as the arm: every free solution at the bench had the trunk bent 18-80 deg.
    """
    found: list[np.ndarray] = []
    indices = s.chain.q_indices
    for held in s.symmetric:
        for q in solve_target(held.batch, held.placo, held.seeds, position, rotation):
            if not any(np.all(np.abs(q[indices] - other[indices]) < 1e-3) for other in found):
                found.append(q)
    if found:
        return found
    return solve_target(s.batch, s.placo, s.seeds, position, rotation)


def _held(model: AgentModel, joints: tuple[str, ...]) -> AgentModel:
    """The same model with these joints held at 0 (clipped into range), as the legs are held."""
    held = copy.copy(model)
    held.masked = tuple(model.masked) + tuple(j for j in joints if j in model.joint_names)
    held.rest = model.rest.copy()
    for name in joints:
        if name in model.joint_names:
            index = model.model.idx_qs[model.model.getJointId(name)]
            held.rest[index] = min(max(0.0, float(model.lower[index])), float(model.upper[index]))
    return held


@lru_cache(maxsize=16)
def _agent(urdf: str, kind: AgentKind, source: str) -> AgentModel:
    """One loaded model per URDF and process (the pool's workers keep theirs between jobs)."""
    return AgentModel(urdf, kind, source)


@lru_cache(maxsize=32)
def _solvers(urdf: str, kind: AgentKind, source: str, tcp: str, tolerances: Tolerances,
             loop: LoopSettings) -> _Solvers:
    model = _agent(urdf, kind, source)
    chain = model.chain(tcp)
    symmetric: list[_Solvers] = []
    if kind == "human":
        from compiler.human_model import TORSO_JOINTS

        for joints in (TORSO_JOINTS, tuple(j for j in TORSO_JOINTS if j != "torso_flexion")):
            held = _held(model, joints)
            arm = held.chain(tcp)
            symmetric.append(_Solvers(held, arm, BatchIK(arm, tolerances, loop),
                                      PlacoIK(held, arm, tolerances, loop),
                                      start_seeds(arm, loop.starts)))
    return _Solvers(model, chain, BatchIK(chain, tolerances, loop),
                    PlacoIK(model, chain, tolerances, loop), start_seeds(chain, loop.starts),
                    tuple(symmetric))


def _solve(job: _Job) -> TcpReach:
    """R for one TCP at one pose, and the configurations at the pose itself."""
    s = _solvers(job.urdf, job.kind, job.source, job.tcp, job.tolerances, job.loop)
    points, frames = sphere_frames(np.asarray(job.centre), job.radius, job.samples, job.seed)
    if job.orientation is not None:
        frames = oriented_frames(np.reshape(job.orientation, (3, 3)), len(points))
    # A point further from the chain's first joint than the chain is long is out for sure.
    inside = np.flatnonzero(np.linalg.norm(points - s.chain.root_origin, axis=1)
                            <= s.chain.reach + job.tolerances.position)
    spins = np.stack([_about_z(k * job.step) for k in range(turns(job.step))])
    solved = _solve_turning(s, np.asarray(job.centre), points, frames, inside,
                            _Turns.of(s, spins, job.step))
    # With no point of the sphere reached the cost stage never asks for a posture here (D = 0
    # makes the cost infinite), so the multi-start at the pose itself is not run.
    solutions, reachable = _at_pose(s, job) if solved else ([], False)
    names = [joint.name for joint in s.chain.joints]
    return TcpReach(tcp=job.tcp, R=len(solved), N=job.samples, reachable=reachable,
                    reached=sorted(solved),
                    solutions=[{name: float(v) for name, v in zip(names, q[s.chain.q_indices],
                                                                  strict=True)}
                               for q in solutions])


def oriented_frames(orientation: np.ndarray, count: int) -> np.ndarray:
    """The TCP frames of eq. (2) at a pose with an orientation: that orientation at every point.

    Eq. (2) asks how many of N nearby TCP frames have an IK solution, each turned about its own z
    by the step until one does. Where the spec leaves the orientation open the frames' z points
    at the centre (`sphere_frames`); where the pose fixes it, a radial frame would count
    approaches the task never makes, so every point gets the pose's own frame, turned about its
    own z by the same steps. D then says how robustly the agent holds that orientation around
    the pose; whether it holds it at the pose itself, unturned, is `_at_pose`'s answer.
    """
    return np.repeat(orientation[None], count, axis=0)


Solved = dict[int, tuple[np.ndarray, np.ndarray]]
"""point index -> (placo's validated configuration, the target frame it reaches)"""


SEED_ROUNDS = 2
"""The seeds after the first are tried in this many batched rounds, each on the points the
rounds before left open: one round carries rows for points a few seeds would have solved,
many rounds pay the fixed cost of a batched step many times (2 was the cheapest of 1-3 for 12
seeds at six Panda poses, by 2-5 %, measured)."""


@dataclass(frozen=True)
class _Turns:
    """How the turns of eq. (2) are tried for one chain at one step.

    `sign` != 0: the TCP's z axis lies on the last joint's axis (compiler.ik.BatchIK.turn_sign),
    so the frame turned by k steps is reached at q exactly when the unturned one is reached
    with that joint at q - sign * k * step. One pre-check row per (point, seed), in a pre-check
    whose last joint's range is widened by (T - 1) steps to take in every turn, then stands for
    all T turns; its answer maps back to the turn that puts that joint inside its real range,
    and placo validates that turned frame with the real limits. Exact when the step is no
    wider than the joint's range (then the widened range has no gap); else `sign` is 0 and the
    turns are tried one by one. On the Panda this makes an attempt one row instead of six:
    with 12 seeds, half the work of trying the turns one by one for 9 fewer points of 3000
    over 30 spheres (2095 vs 2104, measured).
    """

    spins: np.ndarray
    """(T, 3, 3): the turns about z"""
    step: float
    sign: int
    batch: BatchIK
    """The pre-check the rows run in: the chain's own, or the one with the widened range."""

    @classmethod
    def of(cls, s: _Solvers, spins: np.ndarray, step: float) -> _Turns:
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

    def unturn(self, s: _Solvers, rot: np.ndarray,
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


def _placed_seeds(turns: _Turns, centre: np.ndarray, seeds: np.ndarray) -> np.ndarray:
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


def _solve_turning(s: _Solvers, centre: np.ndarray, points: np.ndarray, frames: np.ndarray,
                   inside: np.ndarray, turns: _Turns) -> Solved:
    """The turns of eq. (2) from every seed, in a few batched rounds instead of one IK loop per
    attempt.

    The attempts of a point (seed, turn) are independent, so they need not run one after
    another. The first round tries every point's position alone (a point that no orientation
    reaches skips all its attempts, 3.5-6x cheaper at unreachable points) together with its
    first attempt, from the first seed; when the turns are tried one by one (`_Turns`) the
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


def _round(s: _Solvers, solved: Solved, points: np.ndarray, frames: np.ndarray,
           still: np.ndarray, turns: _Turns, spins: np.ndarray, seeds: np.ndarray) -> None:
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


def _attempt(s: _Solvers, solved: Solved, index: int, point: np.ndarray, rot: np.ndarray,
             start: np.ndarray) -> bool:
    """placo from the pre-check's answer for this very frame; recorded when it validates."""
    target = np.eye(4)
    target[:3, :3], target[:3, 3] = rot, point
    solution = s.placo.solve(target, start)
    if solution is None:
        return False
    solved[index] = (solution, target)
    return True


def _at_pose(s: _Solvers, job: _Job) -> tuple[list[np.ndarray], bool]:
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


# -- many indices ------------------------------------------------------------------------------


def _hand(kind: AgentKind, tcp: str) -> str | None:
    if kind != "human":
        return None
    return "left" if "left" in tcp else "right" if "right" in tcp else tcp


def _jobs(problem: ReachProblem, tolerances: Tolerances) -> list[_Job]:
    """One job per TCP; loading the model here raises a ModelError before any IK runs."""
    model = _agent(problem.urdf, problem.kind, problem.source)
    tcps = problem.tcp or model.default_tcp()
    for tcp in tcps:
        model.chain(tcp)
    centre, orientation = _in_agent_frame(problem)
    seed = _sampling_seed(problem.seed, centre, problem.radius, problem.samples)
    return [_Job(problem.urdf, problem.kind, problem.source, tcp, centre, orientation,
                 problem.radius, problem.samples, problem.step, seed, tolerances)
            for tcp in tcps]


def reachability(problems: Iterable[ReachProblem], *, workers: int | None = None,
                 cache: ReachCache | None = None, progress: Progress | None = None,
                 tolerances: Tolerances | None = None) -> dict[tuple[str, str], ReachResult]:
    """D for every (agent, pose) of `problems`, keyed by `(agent, pose)`.

    Raises compiler.kinematics.ModelError, before any IK, for a model that cannot be loaded or
    a TCP frame it does not have. `workers` defaults to os.cpu_count(); `cache=None` computes
    everything afresh (`--no-cache`); `progress(done, total)` counts jobs (one per TCP and
    distinct pose in the agent frame), cached ones included.
    """
    tolerances = tolerances or Tolerances()
    problems = list(problems)
    plan = {p.key: (p.kind, _jobs(p, tolerances)) for p in problems}
    unique = {job.key: job for _, jobs in plan.values() for job in jobs}
    answers: dict[str, TcpReach] = {}
    if cache is not None:
        for key in unique:
            stored = cache.get(key)
            if stored is None:
                continue
            try:
                answers[key] = TcpReach.model_validate(stored)
            except ValidationError:
                pass  # not what we wrote: recompute and overwrite it
    done, total = len(answers), len(unique)
    if progress is not None:
        progress(done, total)
    missing = [job for key, job in unique.items() if key not in answers]
    for key, answer in _run(missing, workers or os.cpu_count() or 1):
        answers[key] = answer
        if cache is not None:
            cache.put(key, answer.model_dump())
        done += 1
        if progress is not None:
            progress(done, total)
    return {key: _combine(kind, [_in_joint_order(answers[job.key], job) for job in jobs],
                          _agent(jobs[0].urdf, kind, jobs[0].source))
            for key, (kind, jobs) in plan.items()}


def _in_joint_order(answer: TcpReach, job: _Job) -> TcpReach:
    """Every solution with its joints in the model's order, wherever the answer came from.

    The one place the order is set: a cache entry is JSON with sorted keys, a computed answer
    follows the model, and a plan must be the same bytes warm or cold."""
    names = _agent(job.urdf, job.kind, job.source).joint_names

    def ordered(q: dict[str, float]) -> dict[str, float]:
        out = {name: q[name] for name in names if name in q}
        out.update((name, value) for name, value in q.items() if name not in out)
        return out

    solutions = [ordered(q) for q in answer.solutions]
    if all(list(a) == list(b) for a, b in zip(solutions, answer.solutions, strict=True)):
        return answer
    return answer.model_copy(update={"solutions": solutions})


def _combine(kind: AgentKind, answers: list[TcpReach],
             model: AgentModel) -> ReachResult:
    """The TCP with the larger R (eq. 2: a human's better hand); on a tie the one the agent lists
    first (compiler.cost.pick_hand states the rule once for the whole cost stage)."""
    best = answers[0]
    for answer in answers[1:]:
        if answer.R > best.R:
            best = answer
    q = model.q_dict(model.q_vector(best.solutions[0])) if best.solutions else {}
    return ReachResult(R=best.R, N=best.N, D=best.R / best.N if best.N else 0.0, tcp=best.tcp,
                       hand=_hand(kind, best.tcp), q=q, by_tcp={a.tcp: a.R for a in answers},
                       tcps={a.tcp: a for a in answers})


def _run(jobs: list[_Job], workers: int) -> Iterable[tuple[str, TcpReach]]:
    """Solve jobs here when one worker (or one job) would do, else in a process pool."""
    if workers <= 1 or len(jobs) <= 1:
        for job in jobs:
            yield job.key, _solve(job)
        return
    # Heavier jobs (humans) first, so the last worker to finish has a short one.
    ordered = sorted(jobs, key=lambda j: (j.kind != "human", j.key))
    done: set[str] = set()
    try:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs)),
                                 mp_context=_context()) as pool:
            futures = {pool.submit(_solve, job): job.key for job in ordered}
            for future in as_completed(futures):
                key = futures[future]
                answer = future.result()
                done.add(key)
                yield key, answer
    except (OSError, ValueError, BrokenProcessPool):
        # A pool that cannot start (a host whose standard streams are not real file
        # descriptors, as under a full-screen app, makes the fork server fail with "bad
        # value(s) in fds_to_keep") or that dies costs time, never the answer: the results do
        # not depend on where a job runs, so what is left is solved here.
        for job in ordered:
            if job.key not in done:
                done.add(job.key)
                yield job.key, _solve(job)


def _context() -> BaseContext:
    """fork when this process runs one thread: workers start in milliseconds with everything
    imported and need no `if __name__ == "__main__"` guard in the caller's script. With other
    threads alive (the dashboard compiles in a worker thread) forking could copy a held lock,
    so a fork server, started once and preloaded with this module, forks the workers instead."""
    if threading.active_count() == 1:
        return get_context("fork")
    context = get_context("forkserver")
    context.set_forkserver_preload(["compiler.dexterity"])
    return context


# -- the picture -------------------------------------------------------------------------------


AGENT_COLOURS = ("cyan", "magenta", "green", "yellow", "blue", "red")


def reachability_chart(results: Mapping[tuple[str, str], ReachResult | Reach],
                       width: int = 30) -> Table:
    """A terminal bar chart of D for every (pose, agent), grouped by pose as in Fig. 4."""
    agents = sorted({agent for agent, _ in results})
    colour = {a: AGENT_COLOURS[i % len(AGENT_COLOURS)] for i, a in enumerate(agents)}
    table = Table(title="Reachability index D = R/N (eq. 2)", show_edge=False, pad_edge=False)
    table.add_column("pose", style="bold")
    table.add_column("agent")
    table.add_column("D", justify="left", min_width=width)
    table.add_column("R/N", justify="right")
    poses: list[str] = []
    for _, pose in results:
        if pose not in poses:
            poses.append(pose)
    for pose in poses:
        first = True
        for agent in agents:
            result = results.get((agent, pose))
            if result is None:
                continue
            label = agent if result.hand is None else f"{agent} ({result.hand})"
            bar = Bar(1.0, 0.0, result.D, width=width, color=colour[agent])
            table.add_row(pose if first else "", Text(label, style=colour[agent]), bar,
                          f"{result.D:.2f} ({result.R}/{result.N})")
            first = False
        table.add_section()
    return table
