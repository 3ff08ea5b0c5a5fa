"""The cost table: c(w, task) of eq. (7) for every task of the AND/OR graph and every agent.

    c = bT * T + bD * sum |log D(pose)| + bV * |log(1 - V)|

T (eq. 1) is 0 when every skill of the task's chain is in the agent's set and infinite otherwise.
The dexterity term adds |log D| over the skills of the chain that have a pose (eq. 2). The effort
term takes V (eq. 6) at the end of the chain: fatigue carries through the chain's skills, segment
by segment (eq. 5), because the same joints hold the part from pickup to place; summing a separate
|log(1 - V)| per skill would count the early seconds of a long carry several times.

One hand per chain. A human does a task's whole chain with one hand (a part picked up with the
right hand is carried and placed with it), or with both when a skill of the chain says `both
hands`; every hand is tried and `pick_hand` takes the cheaper (the tie rule is stated there,
once). D and V are that hand's: D of eq. (2) at a pose is the chosen hand's R / N.

Every configuration is a valid IK solution at its very target (compiler.bodies.ik.solve_target
through the `Kinematics` protocol): at a pose, with its orientation when it has one; at each point
of a transport's straight path. Among the valid solutions at a target the posture held is the one
with the least static effort (`Kinematics.static_effort`, docs/paper.md). A target with no solution
makes the cost infinite with the reason in words; nothing is dropped or replaced.

Anything infinite stays `None` with a reason in words; nothing here turns "impossible" into a big
number. The kinematics come through the `Kinematics` protocol, so this module is bookkeeping over
the paper's equations.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pinocchio as pin

from compiler.andor.graph import AndOrGraph
from compiler.bodies import fatigue
from compiler.cost_table import AgentTaskCost, CostTable, PathPoint, Reach, StepCost
from compiler.language.spec import Agent, SkillUse, Spec, Task, Vec3

TRANSPORT_SAMPLES = 5
"""Points on a transport's straight path (both ends included) where torques are taken."""

TIE = 1e-9
"""Two totals closer than this (relative) are a tie for `pick_hand`."""


class PoseAnswer(Protocol):
    """What the dexterity stage found for one TCP at one pose."""

    @property
    def R(self) -> int: ...

    @property
    def N(self) -> int: ...

    @property
    def reachable(self) -> bool: ...


class Kinematics(Protocol):
    """What the cost stage needs to know of the agents' bodies."""

    def tcps(self, agent: str) -> tuple[str, ...]:
        """The agent's TCP frames, in the order its `tcp` lists them."""
        ...

    def hand(self, agent: str, tcp: str) -> str | None:
        """'left' or 'right' for a human's TCP, None for a robot's."""
        ...

    def pose_reach(self, agent: str, pose: str, tcp: str) -> PoseAnswer:
        """R and N of eq. (2) at a spec pose for one TCP."""
        ...

    def pose_configurations(self, agent: str, pose: str,
                            tcps: Sequence[str]) -> list[dict[str, float]]:
        """Every valid IK solution with these TCPs at a spec pose (every joint, rad)."""
        ...

    def path_configurations(self, agent: str, tcps: Sequence[str], position: Vec3,
                            rotation: np.ndarray | None) -> list[dict[str, float]]:
        """Every valid IK solution with these TCPs at a world position (and orientation)."""
        ...

    def tcp_rotation(self, agent: str, q: Mapping[str, float], tcp: str) -> np.ndarray:
        """The world orientation of a TCP at a configuration."""
        ...

    def fatigue_joints(self, agent: str) -> tuple[str, ...]:
        """The joints whose fatigue is tracked: a robot's arm; both arms of a human."""
        ...

    def arm_joints(self, agent: str, tcp: str) -> tuple[str, ...]:
        """The joints that enter V (eq. 6) for this TCP (a robot: its whole arm)."""
        ...

    def effort_limits(self, agent: str) -> dict[str, float]:
        """Each fatigue joint's effort limit (Nm), for thresholds given in %."""
        ...

    def torques(self, agent: str, q: Mapping[str, float], tcps: Sequence[str], load: float,
                force: float) -> dict[str, float]:
        """Static torques tau = J(q)^T f_ext (Nm) on every fatigue joint, the load shared
        between the TCPs."""
        ...

    def static_effort(self, agent: str, q: Mapping[str, float], tcps: Sequence[str],
                      load: float, force: float) -> float:
        """How hard the posture is to hold (the ergonomic score; lower is better)."""
        ...


@dataclass(frozen=True)
class JointParameters:
    """Capacity and threshold per fatigue joint, and the recovery rate of eq. (4)."""

    joints: tuple[str, ...]
    capacity: np.ndarray
    threshold: np.ndarray
    recovery: float


@dataclass(frozen=True)
class TaskEffort:
    """What the fatigue model needs to recompute a task's V from another starting fatigue."""

    profile: fatigue.Profile
    arms: tuple[tuple[str, ...], ...]
    """The joint sets V may be averaged over; V is the larger mean (the arm holding the load)."""
    step_ends: tuple[int, ...]
    """Index of the last segment of each step of the chain."""


@dataclass
class HandOption:
    """One way to do a task's chain: with these TCPs, and what it costs."""

    tcps: tuple[str, ...]
    label: str | None
    """'left', 'right', 'both' (a human), or None (a robot's one TCP)."""
    dexterity: float | None = 0.0
    """bD * sum |log D|, None when a pose is unreachable with this hand."""
    effort: TaskEffort | None = None
    """None when some step has no valid configuration."""
    steps: list[StepCost] = field(default_factory=list)
    reasons: list[str] = field(default_factory=list)
    """Why this option is infinite, each with `{hand}` where the hand is named."""


def pick_hand(totals: Sequence[float | None]) -> int:
    """The hand a task's chain is done with: the index of the lower total of eq. (7).

    The tie rule, the one place it is stated: on equal totals (to `TIE`, relative) the hand the
    agent lists first in its `tcp` wins (specs/worker.asm lists `left_hand, right_hand`; a human
    whose spec names no `tcp` gets compiler.bodies.kinematics.HUMAN_HANDS, the right hand first).
    When every total is infinite the first listed is reported. The dexterity stage's chart of the
    better hand (compiler.reach.pool._combine) breaks ties the same way."""
    best: int | None = None
    for k, total in enumerate(totals):
        if total is None:
            continue
        if best is None:
            best = k
            continue
        current = totals[best]
        assert current is not None
        if total < current - TIE * max(1.0, abs(current)):
            best = k
    return 0 if best is None else best


def joint_parameters(agent: Agent, kinematics: Kinematics) -> JointParameters:
    """Per-joint capacity and threshold, from one value for all or one per arm joint."""
    joints = kinematics.fatigue_joints(agent.name)
    arm = kinematics.arm_joints(agent.name, kinematics.tcps(agent.name)[0])
    if len(agent.capacity) == 1:
        capacity = np.full(len(joints), agent.capacity[0])
    else:
        by_arm = dict(zip(_arm_roles(arm), agent.capacity, strict=False))
        capacity = np.array([by_arm[_arm_role(j)] for j in joints])
    if agent.threshold.unit == "%":
        limits = kinematics.effort_limits(agent.name)
        threshold = np.array([agent.threshold.value * limits.get(j, 0.0) for j in joints])
    else:
        threshold = np.full(len(joints), agent.threshold.value)
    return JointParameters(joints, capacity, threshold, agent.recovery)


def _arm_role(joint: str) -> str:
    for side in ("left_", "right_"):
        if joint.startswith(side):
            return joint[len(side) :]
    return joint


def _arm_roles(arm: Sequence[str]) -> list[str]:
    return [_arm_role(j) for j in arm]


def _load_mass(use: SkillUse, spec: Spec, graph: AndOrGraph) -> float:
    if use.load is not None:
        return use.load
    part = use.load_part()
    if part is None:
        return 0.0
    if part in spec.parts:
        return spec.parts[part].mass
    node = graph.nodes.get(part)
    return sum(spec.parts[p].mass for p in node.parts) if node else 0.0


def payload_exceeded(task: Task, agent: Agent, spec: Spec, graph: AndOrGraph) -> str | None:
    """Why the agent cannot hold this task's load (more than its `payload`), or None."""
    if agent.payload is None:
        return None
    for use in task.chain:
        load = _load_mass(use, spec, graph)
        if load > agent.payload:
            return (f"{use.skill} holds {load:g} kg, more than {agent.name}'s payload of "
                    f"{agent.payload:g} kg")
    return None


def _nearest_pose(chain: Sequence[SkillUse], index: int, direction: int) -> str | None:
    k = index + direction
    while 0 <= k < len(chain):
        if chain[k].pose is not None:
            return chain[k].pose
        k += direction
    return None


def _hand_phrase(label: str | None) -> str:
    if label is None:
        return ""
    if label == "both":
        return " with both hands"
    if label in ("left", "right"):
        return f" with the {label} hand"
    return f" with {label}"


def _merge_reasons(options: Sequence[HandOption]) -> list[str]:
    """Each option's reasons with its hand named; one said by every hand is said once."""
    out: list[str] = []
    every = set.intersection(*(set(o.reasons) for o in options)) if options else set()
    several = len(options) > 1
    for option in options:
        for reason in option.reasons:
            if several and reason in every:
                text = reason.format(hand=" with either hand" if len(options) == 2
                                     else " with any hand")
            else:
                text = reason.format(hand=_hand_phrase(option.label))
            if text not in out:
                out.append(text)
    return out


@dataclass(frozen=True)
class _Score:
    total: float | None
    """bD * sum |log D| + bV * |log(1 - V)| (the complexity term is added by the caller)."""
    effort: float | None
    v_steps: list[float]
    saturated: bool
    """V reached 1."""


@dataclass(frozen=True)
class _Target:
    """Where the TCP is during (part of) a step: a spec pose, or a point of a transport's path."""

    pose: str | None
    position: Vec3
    rotation: np.ndarray | None
    index: int = 1
    """1-based position on the path (a pose alone: 1 of 1)."""
    count: int = 1


class CostBuilder:
    """Computes c(w, task) and keeps each task's torque profiles for the fatigue bookkeeping."""

    def __init__(self, spec: Spec, graph: AndOrGraph, kinematics: Kinematics) -> None:
        self.spec = spec
        self.graph = graph
        self.kin = kinematics
        self.parameters = {a.name: joint_parameters(a, kinematics) for a in spec.agents.values()}
        self.options: dict[tuple[str, str], list[HandOption]] = {}
        """Every hand option of every (task, agent), its torque profile kept for `recost`."""
        self._configurations: dict[tuple[object, ...], list[dict[str, float]]] = {}

    # -- one (task, agent) -------------------------------------------------------------------------

    def hand_options(self, task: Task, agent: Agent) -> list[tuple[str, ...]]:
        """The TCP sets a chain can be done with: each TCP alone, or a human's two together when
        a skill of the chain says `both hands`."""
        tcps = self.kin.tcps(agent.name)
        if len(tcps) >= 2 and any(use.both_hands for use in task.chain):
            return [tuple(tcps[:2])]
        return [(tcp,) for tcp in tcps]

    def _label(self, agent: Agent, tcps: tuple[str, ...]) -> str | None:
        if len(tcps) > 1:
            return "both"
        hand = self.kin.hand(agent.name, tcps[0])
        if hand is None and len(self.kin.tcps(agent.name)) > 1:
            return tcps[0]
        return hand

    def task_cost(self, task: Task, agent: Agent) -> AgentTaskCost:
        duration = task.nominal_duration
        missing = [u.skill for u in task.chain if u.skill not in agent.skills]
        complexity: float | None = 0.0
        reasons: list[str] = []
        if missing:
            complexity = None
            names = ", ".join(dict.fromkeys(missing))
            plural = "s" if len(set(missing)) > 1 else ""
            reasons.append(f"skill{plural} {names} not in {agent.name}'s skills")
        options = [self._evaluate(task, agent, tcps) for tcps in self.hand_options(task, agent)]
        self.options[(task.name, agent.name)] = options
        v0 = np.zeros(len(self.parameters[agent.name].joints))
        scored = [self._score(agent, o, v0) for o in options]
        chosen = pick_hand([s.total for s in scored])
        option, score = options[chosen], scored[chosen]
        if score.total is None:
            for o, sc in zip(options, scored, strict=True):
                if sc.saturated:
                    o.reasons.append(f"{agent.name}'s fatigue reaches V = 1{{hand}}")
            reasons.extend(_merge_reasons(options))
        too_heavy = payload_exceeded(task, agent, self.spec, self.graph)
        if too_heavy:
            reasons.append(too_heavy)
        total: float | None = None
        if complexity is not None and score.total is not None and too_heavy is None:
            total = agent.weights.complexity * complexity + score.total
        return AgentTaskCost(
            total=total,
            complexity=complexity,
            dexterity=option.dexterity,
            effort=score.effort,
            reason="; ".join(dict.fromkeys(reasons)) if total is None else None,
            duration=duration,
            V=score.v_steps[-1] if score.v_steps else 0.0,
            steps=[s.model_copy(update={"V": v}) for s, v in zip(option.steps, score.v_steps,
                                                                   strict=True)],
            hand=self._hand_of(agent, option),
            tcps=list(option.tcps),
            hands=self._hand_totals(agent, complexity, options, scored),
        )

    def _hand_of(self, agent: Agent, option: HandOption) -> str | None:
        return option.label if self.kin.hand(agent.name, option.tcps[0]) is not None else None

    @staticmethod
    def _hand_totals(agent: Agent, complexity: float | None, options: Sequence[HandOption],
                     scored: Sequence[_Score]) -> dict[str, float | None]:
        """The total with each hand tried: the numbers behind the choice (none for one TCP)."""
        if len(options) < 2:
            return {}
        return {o.label or "+".join(o.tcps): (
            None if complexity is None or s.total is None
            else agent.weights.complexity * complexity + s.total)
            for o, s in zip(options, scored, strict=True)}

    def _score(self, agent: Agent, option: HandOption, v0: np.ndarray) -> _Score:
        """An option's bD * sum |log D| + bV * |log(1 - V)| from starting fatigue V0."""
        params = self.parameters[agent.name]
        if option.effort is None:
            return _Score(None, None, [0.0 for _ in option.steps], False)
        v_steps = self.step_fatigue(option.effort, params, v0)
        term = fatigue.effort_term(v_steps[-1] if v_steps else 0.0)
        if math.isinf(term):
            return _Score(None, None, v_steps, True)
        effort = agent.weights.effort * term
        if option.dexterity is None:
            return _Score(None, effort, v_steps, False)
        return _Score(option.dexterity + effort, effort, v_steps, False)

    def _evaluate(self, task: Task, agent: Agent, tcps: tuple[str, ...]) -> HandOption:
        """The chain done with these TCPs: D of each pose, the posture at every target, the
        torque profile."""
        option = HandOption(tcps, self._label(agent, tcps))
        params = self.parameters[agent.name]
        index = {j: k for k, j in enumerate(params.joints)}
        arms = tuple(self.kin.arm_joints(agent.name, t) for t in tcps)
        arm_set = {j for arm in arms for j in arm}
        segments: list[fatigue.Segment] = []
        step_ends: list[int] = []
        complete = True
        for k, use in enumerate(task.chain):
            load = _load_mass(use, self.spec, self.graph)
            force = use.force or 0.0
            stats = self._reach_stats(agent, use.pose, tcps) if use.pose is not None else None
            if stats is not None:
                r, n = stats
                if r <= 0:
                    option.dexterity = None
                    option.reasons.append(
                        f"pose {use.pose} unreachable for {agent.name}{{hand}} (R = 0 of N = {n})")
                elif option.dexterity is not None:
                    option.dexterity += agent.weights.dexterity * abs(math.log(r / n))
            targets = self._targets(task.chain, k)
            if not targets:
                if load > 0.0 or force > 0.0:
                    complete = False
                    option.reasons.append(
                        f"{use.skill} in {task.name} has no pose to hold its load at")
                segments.append(fatigue.Segment(use.nominal_duration,
                                                tuple(0.0 for _ in params.joints)))
                step_ends.append(len(segments) - 1)
                option.steps.append(StepCost(skill=use.skill, pose=use.pose,
                                             duration=use.nominal_duration, load=load,
                                             force=force))
                continue
            if option.dexterity is None:
                # A pose of the chain is out of reach with this hand: the option is infinite
                # for that reason, and its configurations would explain nothing more.
                complete = False
                option.steps.append(StepCost(skill=use.skill, pose=use.pose,
                                             duration=use.nominal_duration, load=load,
                                             force=force))
                step_ends.append(len(segments) - 1)
                continue
            share = use.nominal_duration / len(targets)
            worst: tuple[float, Reach | None, dict[str, float]] = (-1.0, None, {})
            path: list[PathPoint] = []
            missing_points: list[int] = []
            for target in targets:
                found = self._posture(agent, target, tcps, load, force)
                if found is None:
                    missing_points.append(target.index)
                    continue
                q, count, score = found
                tau = self.kin.torques(agent.name, q, tcps, load, force)
                kept = {j: v for j, v in tau.items() if j in arm_set or v != 0.0}
                vector = np.zeros(len(params.joints))
                for joint, value in tau.items():
                    vector[index[joint]] = value
                segments.append(fatigue.Segment(share, tuple(float(v) for v in vector)))
                size = float(np.abs(vector).max()) if vector.size else 0.0
                r, n = self._reach_stats(agent, target.pose, tcps) if target.pose else (0, 0)
                reach = Reach(R=r, N=n, D=r / n if n else 0.0, hand=option.label if (
                    self.kin.hand(agent.name, tcps[0]) is not None) else None, q=q,
                    tcp=tcps[0], tcps=list(tcps), postures=count, static_effort=score)
                if size > worst[0]:
                    worst = (size, reach, kept)
                if use.skill == "transport" and use.pose is None:
                    path.append(PathPoint(position=list(target.position),
                                          rpy=_list(_rpy(target.rotation)),
                                          duration=share, q=q, tau=kept))
            if missing_points:
                complete = False
                option.reasons.extend(self._missing(use, agent, tcps, targets, missing_points))
            step_ends.append(len(segments) - 1)
            reach_kept = worst[1]
            if reach_kept is not None and use.skill == "transport" and use.pose is None:
                reach_kept = None  # a path has no D of its own; its points are in `path`
            option.steps.append(StepCost(
                skill=use.skill, pose=use.pose, duration=use.nominal_duration, load=load,
                force=force, reach=reach_kept, tau=worst[2], path=path))
        if complete:
            profile = fatigue.Profile(params.joints, tuple(segments))
            option.effort = TaskEffort(profile, arms, tuple(step_ends))
        return option

    def _reach_stats(self, agent: Agent, pose: str, tcps: Sequence[str]) -> tuple[int, int]:
        """(R, N) at a pose: the hand's, or with both hands the one that reaches less."""
        answers = [self.kin.pose_reach(agent.name, pose, t) for t in tcps]
        weakest = min(answers, key=lambda a: a.R)
        return weakest.R, weakest.N

    def _missing(self, use: SkillUse, agent: Agent, tcps: tuple[str, ...],
                 targets: Sequence[_Target], missing: Sequence[int]) -> list[str]:
        """Why targets have no valid configuration, in words naming the pose or path point."""
        out: list[str] = []
        for target in targets:
            if target.index not in missing:
                continue
            if target.pose is not None:
                answers = [self.kin.pose_reach(agent.name, target.pose, t) for t in tcps]
                r = min(a.R for a in answers)
                if r <= 0:
                    continue  # said already: "pose ... unreachable (R = 0 of N)"
                oriented = self.spec.poses[target.pose].oriented
                if oriented and all(a.reachable for a in answers):
                    out.append(f"pose {target.pose}: orientation not reachable for "
                               f"{agent.name}{{hand}}")
                else:
                    out.append(f"pose {target.pose}: out of reach at the pose itself for "
                               f"{agent.name}{{hand}} (R = {r} of N = {answers[0].N} around it)")
        points = [i for i in missing if any(t.index == i and t.pose is None for t in targets)]
        if points:
            what = use.part or use.label or use.skill
            count = targets[0].count
            listed = (f"path point {points[0]}" if len(points) == 1 else
                      "path points " + ", ".join(str(p) for p in points[:-1])
                      + f" and {points[-1]}")
            out.append(f"transport of {what}: {listed} of {count} out of reach for "
                       f"{agent.name}{{hand}}")
        return out

    def _targets(self, chain: Sequence[SkillUse], k: int) -> list[_Target]:
        """Where the TCP is during skill k: its pose; a transport's path; else the nearest pose."""
        use = chain[k]
        if use.skill != "transport" or use.pose is not None:
            pose = use.pose or _nearest_pose(chain, k, -1) or _nearest_pose(chain, k, +1)
            return [] if pose is None else [self._pose_target(pose)]
        start, end = _nearest_pose(chain, k, -1), _nearest_pose(chain, k, +1)
        ends = [p for p in (start, end) if p is not None]
        if not ends:
            return []
        if len(ends) == 1 or ends[0] == ends[-1]:
            return [self._pose_target(ends[0])]
        first, last = self.spec.poses[ends[0]], self.spec.poses[ends[-1]]
        a = np.asarray(first.placement.position)
        b = np.asarray(last.placement.position)
        turn: np.ndarray | None = None
        ra = rb = np.eye(3)
        if first.oriented and last.oriented:
            ra = _rotation(first.placement.rpy)
            rb = _rotation(last.placement.rpy)
            turn = np.asarray(pin.log3(ra.T @ rb))
        count = TRANSPORT_SAMPLES
        targets: list[_Target] = []
        for i, t in enumerate(np.linspace(0.0, 1.0, count)):
            if i == 0 or i == count - 1:
                pose = ends[0] if i == 0 else ends[-1]
                targets.append(_Target(pose, self.spec.poses[pose].placement.position,
                                       self._pose_target(pose).rotation, i + 1, count))
                continue
            point = (1.0 - t) * a + t * b
            rotation = None if turn is None else ra @ np.asarray(pin.exp3(t * turn))
            targets.append(_Target(None, (float(point[0]), float(point[1]), float(point[2])),
                                   rotation, i + 1, count))
        return targets

    def _pose_target(self, pose: str) -> _Target:
        placement = self.spec.poses[pose]
        rotation = _rotation(placement.placement.rpy) if placement.oriented else None
        return _Target(pose, placement.placement.position, rotation)

    def _posture(self, agent: Agent, target: _Target, tcps: tuple[str, ...], load: float,
                 force: float) -> tuple[dict[str, float], int, float] | None:
        """The valid configuration at a target with the least static effort (q, how many valid
        ones there were, its score), or None when there is none. Ties go to the first seed's."""
        if target.pose is not None:
            key: tuple[object, ...] = (agent.name, tcps, target.pose)
        else:
            key = (agent.name, tcps, target.position,
                   None if target.rotation is None else target.rotation.tobytes())
        configurations = self._configurations.get(key)
        if configurations is None:
            if target.pose is not None:
                configurations = self.kin.pose_configurations(agent.name, target.pose, tcps)
            else:
                configurations = self.kin.path_configurations(agent.name, tcps, target.position,
                                                              target.rotation)
            self._configurations[key] = configurations
        if not configurations:
            return None
        scores = [self.kin.static_effort(agent.name, q, tcps, load, force)
                  for q in configurations]
        best = int(np.argmin(scores))
        return configurations[best], len(configurations), scores[best]

    # -- fatigue bookkeeping --------------------------------------------------------------------

    @staticmethod
    def step_fatigue(effort: TaskEffort, params: JointParameters, v0: np.ndarray) -> list[float]:
        """V (eq. 6) at the end of each step: the mean over the most fatigued arm used."""
        values = fatigue.run(effort.profile, v0, params.capacity, params.recovery, params.threshold)
        index = {j: k for k, j in enumerate(params.joints)}
        out: list[float] = []
        for end in effort.step_ends:
            v = values[end] if end >= 0 else v0
            out.append(max(fatigue.mean_fatigue(v[[index[j] for j in arm]]) for arm in effort.arms))
        return out

    def end_state(self, effort: TaskEffort, agent: str, v0: np.ndarray) -> np.ndarray:
        """Every fatigue joint's V at the end of a task that started from V0."""
        params = self.parameters[agent]
        values = fatigue.run(effort.profile, v0, params.capacity, params.recovery, params.threshold)
        return values[-1] if values else v0

    # -- the table ------------------------------------------------------------------------------

    def table(self) -> CostTable:
        costs: dict[str, dict[str, AgentTaskCost]] = {}
        for name, node in self.graph.tasks.items():
            costs[name] = {a.name: self.task_cost(node.task, a) for a in self.spec.agents.values()}
        return CostTable(costs=costs)

    def recost(
        self, table: CostTable, sequences: Mapping[str, Sequence[tuple[str, float, float]]]
    ) -> CostTable:
        """Accumulated fatigue: each agent's tasks in order, V carried over with rest in between.

        `sequences[agent]` lists (task, start, end), the times of the schedule: between the end
        of one task and the start of the next the agent's joints recover (eq. 4 with no load).
        A task's effort term becomes |log(1 - V)| with V reached from the fatigue the agent
        brought to it, and its hand is chosen again from that fatigue (a tired right arm may
        leave the next task to the left). Tasks not in any sequence keep their independent
        costs.
        """
        costs = {t: dict(by_agent) for t, by_agent in table.costs.items()}
        for agent_name, sequence in sequences.items():
            agent = self.spec.agents[agent_name]
            params = self.parameters[agent_name]
            v = np.zeros(len(params.joints))
            clock = 0.0
            for task, start, _ in sorted(sequence, key=lambda s: (s[1], s[2], s[0])):
                v = fatigue.rest(v, start - clock, params.capacity, params.recovery)
                clock = start
                old = costs[task][agent_name]
                options = self.options.get((task, agent_name))
                if options is None or old.complexity is None:
                    continue
                if payload_exceeded(self.graph.tasks[task].task, agent, self.spec, self.graph):
                    continue  # infinite whatever the fatigue: the load is over the payload
                scored = [self._score(agent, o, v) for o in options]
                chosen = pick_hand([s.total for s in scored])
                option, score = options[chosen], scored[chosen]
                if option.effort is None or option.dexterity is None:
                    continue
                v = self.end_state(option.effort, agent_name, v)
                clock = start + option.effort.profile.duration
                update: dict[str, object] = {
                    "V": score.v_steps[-1] if score.v_steps else 0.0,
                    "steps": [s.model_copy(update={"V": vs})
                              for s, vs in zip(option.steps, score.v_steps, strict=True)],
                    "dexterity": option.dexterity, "hand": self._hand_of(agent, option),
                    "tcps": list(option.tcps),
                    "hands": self._hand_totals(agent, old.complexity, options, scored),
                }
                if score.total is None:
                    update.update({"total": None, "effort": None,
                                   "reason": f"{agent_name}'s accumulated fatigue reaches V = 1"})
                else:
                    update.update({
                        "total": agent.weights.complexity * old.complexity + score.total,
                        "effort": score.effort, "reason": None})
                costs[task][agent_name] = old.model_copy(update=update)
        return CostTable(costs=costs)


def _rotation(rpy: Vec3) -> np.ndarray:
    return np.asarray(pin.rpy.rpyToMatrix(*rpy))


def _list(values: tuple[float, float, float] | None) -> list[float] | None:
    return None if values is None else list(values)


def _rpy(rotation: np.ndarray | None) -> tuple[float, float, float] | None:
    if rotation is None:
        return None
    r, p, y = (float(v) for v in pin.rpy.matrixToRpy(rotation))
    return (r, p, y)


def build_costs(
    spec: Spec, graph: AndOrGraph, kinematics: Kinematics
) -> tuple[CostTable, CostBuilder]:
    builder = CostBuilder(spec, graph, kinematics)
    return builder.table(), builder


Recost = Callable[[CostTable, Mapping[str, Sequence[tuple[str, float, float]]]], CostTable]
