"""What a reachability index is asked for and what it answers: the problem of one (agent, pose),
the job of one TCP at it, and the result the cost stage reads.

A job's key hashes everything its answer depends on (the URDF, the TCP, the pose in the agent's
frame, the sampling, the IK's tolerances and loop, ALGORITHM and rolecast's version): the key of
the on-disk cache, and what makes the answer independent of where and in which order it ran.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Iterable, Mapping
from dataclasses import asdict, dataclass, field
from functools import cached_property
from typing import Any, Literal

import numpy as np

from compiler.base import defaults
from compiler.base.choices import AgentKind
from compiler.base.models import Model
from compiler.base.version import __version__
from compiler.bodies.agents import LoadedAgent
from compiler.bodies.ik_settings import LoopSettings, Tolerances
from compiler.bodies.kinematics import rotation, transform
from compiler.language.spec import Placement, Settings, Spec, Vec3
from compiler.reach.sampling import sphere_frames

ALGORITHM = 5
"""Bump when the computation changes what it returns: it is part of every cache key.
1: one seed. 3: up to LoopSettings.starts seeds, placed at the centre; turns folded into the
last joint where that is exact (`compiler.reach.search.Turns`). 4: the sphere is a turned
Fibonacci lattice. 5: every configuration the seeds reach at the pose itself instead of one; an
oriented pose's frames keep its orientation; seeds over one turn of a joint that turns all the
way round. 2 was taken by unfinished versions of 3 whose entries sit in caches that other
sessions filled meanwhile, so it is never to be used."""

KEY_DIGITS = 9
"""A pose in the agent frame is rounded to 1e-9 m (and rotation entries to 1e-9) before it is
hashed and solved, so float noise from mapping it cannot split one problem into two keys."""


@dataclass(frozen=True)
class ReachProblem:
    """One (agent, pose) whose reachability index the cost stage needs."""

    agent: str
    pose: str
    kind: AgentKind
    urdf: str
    """The URDF text (compiler.bodies.urdf.read_urdf reads a file; the human model generates
    it)."""
    base: Placement
    position: Vec3
    """m, world frame"""
    rpy: Vec3 | None = None
    """World orientation when the pose is oriented: the representative q then holds it."""
    tcp: tuple[str, ...] = ()
    """Empty: the model's default (a robot's tool frame, a human's two hands)."""
    radius: float = defaults.REACH_RADIUS
    samples: int = defaults.SAMPLES
    step: float = defaults.STEP
    seed: int = defaults.SEED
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


class TcpReach(Model):
    """The answer of one job: R of N with one TCP, and the configurations at the pose itself."""

    tcp: str
    R: int
    N: int
    solutions: list[dict[str, float]]
    """The chain's joints (rad or m) of every distinct valid IK solution that the seeds reach at the
    pose itself, with its orientation when it has one (compiler.bodies.ik.solve_target); the other
    joints stay at the model's rest. The cost stage chooses among them (an ergonomic posture)."""
    reachable: bool
    """Whether the TCP reaches the pose's position at all: False with no solutions means out of
    reach, True with none means only the pose's orientation is out of reach. With R = 0 neither
    is looked for (False, no solutions): the pose is out of reach for eq. (2) already."""
    reached: list[int]
    """The R points with a valid IK solution, as indices into the sphere's N points
    (`sphere_points`), ascending: the per-point answers behind R, so a picture of the sphere
    shows which frames the agent reaches. Required, so a cache entry written before it existed
    fails validation and is recomputed (with the same R: the computation did not change).
    Empty when D comes from a reachability map (its sphere was never sampled here)."""
    D: float | None = None
    """D when it is not R / N: read from a reachability map between its voxel centres
    (compiler.reach.map_file.ReachMap.d_at); R is then D * N rounded. None: D = R / N."""

    @property
    def d(self) -> float:
        """D of eq. (2) with this TCP."""
        if self.D is not None:
            return self.D
        return self.R / self.N if self.N else 0.0


class ReachSource(Model):
    """Where D of one (agent, pose) came from: the plan's `reach_sources` (docs/plan.md)."""

    source: Literal["exact", "map"] = "exact"
    map: str | None = None
    """The map file D was read from."""
    note: str | None = None
    """Why D is exact although maps were given (outside every map of the model, an oriented
    pose, no map of this model and sampling), or how it was read from the map."""


class ReachResult(Model):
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
    source: ReachSource = ReachSource()


ReachProgress = Callable[[int, int], None]
"""progress(jobs done, jobs in all)"""


@dataclass(frozen=True)
class Job:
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
            "algorithm": ALGORITHM, "rolecast": __version__,
            "urdf": hashlib.sha256(self.urdf.encode()).hexdigest(), "kind": self.kind,
            "tcp": self.tcp, "centre": self.centre, "orientation": self.orientation,
            "radius": self.radius, "samples": self.samples, "step": self.step, "seed": self.seed,
            "tolerances": asdict(self.tolerances), "loop": asdict(self.loop),
        }
        return hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()


def in_agent_frame(problem: ReachProblem) -> tuple[Vec3, tuple[float, ...] | None]:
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


def sampling_seed(seed: int, centre: Iterable[float], radius: float, samples: int) -> int:
    """A job's seed from the spec's seed and the pose, so that it is independent of job order.

    Both hands of a human and every agent at the same relative pose see the same points.
    """
    text = json.dumps([seed, list(centre), radius, samples])
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little")


def sphere_points(problem: ReachProblem) -> np.ndarray:
    """The N points of a problem's sphere in the world frame, in the order `TcpReach.reached`
    indexes them: the very points its jobs solved (same centre, same derived seed)."""
    centre, _ = in_agent_frame(problem)
    seed = sampling_seed(problem.seed, centre, problem.radius, problem.samples)
    local, _ = sphere_frames(np.asarray(centre), problem.radius, problem.samples, seed)
    base = transform(problem.base)
    return np.asarray(local @ base[:3, :3].T + base[:3, 3])


def reach_problems(spec: Spec, loaded: Mapping[str, LoadedAgent]) -> list[ReachProblem]:
    """One problem per (agent, pose) that any task's chain uses."""
    poses: list[str] = []
    for task in spec.tasks():
        for use in task.chain:
            if use.pose is not None and use.pose not in poses:
                poses.append(use.pose)
    problems: list[ReachProblem] = []
    for name, entry in loaded.items():
        for pose_name in poses:
            pose = spec.poses[pose_name]
            problems.append(
                ReachProblem.from_settings(
                    spec.settings,
                    agent=name,
                    pose=pose_name,
                    kind=entry.agent.kind,
                    urdf=entry.urdf,
                    base=entry.agent.base,
                    position=pose.placement.position,
                    rpy=pose.placement.rpy if pose.oriented else None,
                    tcp=entry.tcps,
                    source=entry.source,
                )
            )
    return problems
