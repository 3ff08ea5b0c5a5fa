"""The cost table: c(w, task) of eq. (7) for every task of the AND/OR graph and every agent.

    c = bT * T + bD * sum |log D(pose)| + bV * |log(1 - V)|

T (eq. 1) is 0 when every skill of the task's chain is in the agent's set and infinite otherwise.
The dexterity term adds |log D| over the skills of the chain that have a pose (eq. 2). The effort
term takes V (eq. 6) at the end of the chain: fatigue carries through the chain's skills, segment
by segment (eq. 5), because the same joints hold the part from pickup to place; summing a separate
|log(1 - V)| per skill would count the early seconds of a long carry several times.

Anything infinite stays `None` with a reason in words; nothing here turns "impossible" into a big
number. The kinematics (reachability, IK on a transport's path, static torques) come through the
`Kinematics` protocol, so this module is pure bookkeeping over the paper's equations.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from compiler import fatigue
from compiler.cost_table import AgentTaskCost, CostTable, Reach, StepCost
from compiler.graph import AndOrGraph
from compiler.spec import Agent, SkillUse, Spec, Task, Vec3

TRANSPORT_SAMPLES = 5
"""Points on a transport's straight path (both ends included) where torques are taken."""


class Kinematics(Protocol):
    """What the cost stage needs to know of the agents' bodies."""

    def reach(self, agent: str, pose: str) -> Reach:
        """The reachability index of eq. (2) at a spec pose, with a representative IK q."""
        ...

    def configuration_at(
        self, agent: str, position: Vec3, hand: str | None
    ) -> dict[str, float] | None:
        """One IK solution with the TCP at a world position (a transport's path), or None."""
        ...

    def fatigue_joints(self, agent: str) -> tuple[str, ...]:
        """The joints whose fatigue is tracked: a robot's arm; both arms of a human."""
        ...

    def arm_joints(self, agent: str, hand: str | None) -> tuple[str, ...]:
        """The joints that enter V (eq. 6) for this hand (a robot: its whole arm)."""
        ...

    def effort_limits(self, agent: str) -> dict[str, float]:
        """Each fatigue joint's effort limit (Nm), for thresholds given in %."""
        ...

    def torques(
        self, agent: str, q: Mapping[str, float], hand: str | None, load: float, force: float
    ) -> dict[str, float]:
        """Static torques tau = J(q)^T f_ext (Nm) on the fatigue joints of that hand's arm."""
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


def joint_parameters(agent: Agent, kinematics: Kinematics) -> JointParameters:
    """Per-joint capacity and threshold, from one value for all or one per arm joint."""
    joints = kinematics.fatigue_joints(agent.name)
    arm = kinematics.arm_joints(agent.name, "right" if agent.kind == "human" else None)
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


def capacity_count(agent: Agent, kinematics: Kinematics) -> int:
    """How many values a per-joint `capacity [..]` of this agent must have."""
    return len(kinematics.arm_joints(agent.name, "right" if agent.kind == "human" else None))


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


class CostBuilder:
    """Computes c(w, task) and keeps each task's torque profile for the fatigue bookkeeping."""

    def __init__(self, spec: Spec, graph: AndOrGraph, kinematics: Kinematics) -> None:
        self.spec = spec
        self.graph = graph
        self.kin = kinematics
        self.parameters = {a.name: joint_parameters(a, kinematics) for a in spec.agents.values()}
        self.efforts: dict[tuple[str, str], TaskEffort] = {}

    # -- one (task, agent) -------------------------------------------------------------------------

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
        dexterity: float | None = 0.0
        reaches: list[Reach | None] = []
        for use in task.chain:
            reach = self.kin.reach(agent.name, use.pose) if use.pose is not None else None
            reaches.append(reach)
            if reach is None:
                continue
            if reach.D <= 0.0:
                dexterity = None
                reasons.append(
                    f"pose {use.pose} unreachable for {agent.name} (R = 0 of N = {reach.N})"
                )
            elif dexterity is not None:
                dexterity += agent.weights.dexterity * abs(math.log(reach.D))
        steps, effort, v_task, effort_reason = self._effort(task, agent, reaches)
        if effort_reason:
            reasons.append(effort_reason)
        too_heavy = payload_exceeded(task, agent, self.spec, self.graph)
        if too_heavy:
            reasons.append(too_heavy)
        total: float | None = None
        if (complexity is not None and dexterity is not None and effort is not None
                and too_heavy is None):
            total = agent.weights.complexity * complexity + dexterity + effort
        return AgentTaskCost(
            total=total,
            complexity=complexity,
            dexterity=dexterity,
            effort=effort,
            reason="; ".join(reasons) if total is None else None,
            duration=duration,
            V=v_task,
            steps=steps,
        )

    def _effort(
        self, task: Task, agent: Agent, reaches: list[Reach | None]
    ) -> tuple[list[StepCost], float | None, float, str | None]:
        params = self.parameters[agent.name]
        index = {j: k for k, j in enumerate(params.joints)}
        segments: list[fatigue.Segment] = []
        step_ends: list[int] = []
        arms_used: list[tuple[str, ...]] = []
        explained: list[tuple[Reach | None, dict[str, float]]] = []
        unreachable: str | None = None
        hand: str | None = None
        for k, use in enumerate(task.chain):
            load = _load_mass(use, self.spec, self.graph)
            force = use.force or 0.0
            samples = self._samples(task.chain, k, agent, reaches, hand)
            if samples is None:
                unreachable = unreachable or (
                    f"no IK configuration for {use.skill} of {agent.name}"
                )
                step_ends.append(len(segments) - 1)
                explained.append((reaches[k], {}))
                continue
            share = use.nominal_duration / len(samples)
            worst: tuple[float, Reach | None, dict[str, float]] = (-1.0, None, {})
            for reach in samples:
                hand = reach.hand
                tau = self.kin.torques(agent.name, reach.q, reach.hand, load, force)
                arm = self.kin.arm_joints(agent.name, reach.hand)
                if arm not in arms_used:
                    arms_used.append(arm)
                vector = np.zeros(len(params.joints))
                for joint, value in tau.items():
                    vector[index[joint]] = value
                segments.append(fatigue.Segment(share, tuple(float(v) for v in vector)))
                size = float(np.abs(vector).max()) if vector.size else 0.0
                if size > worst[0]:
                    worst = (size, reach, {j: tau[j] for j in arm if j in tau})
            step_ends.append(len(segments) - 1)
            explained.append((worst[1], worst[2]))
        profile = fatigue.Profile(params.joints, tuple(segments))
        arms = tuple(arms_used) or (params.joints,)
        effort_record = TaskEffort(profile, arms, tuple(step_ends))
        self.efforts[(task.name, agent.name)] = effort_record
        v_steps = self.step_fatigue(effort_record, params, np.zeros(len(params.joints)))
        steps = []
        for k, use in enumerate(task.chain):
            worst_reach, tau = explained[k]
            steps.append(
                StepCost(
                    skill=use.skill,
                    pose=use.pose,
                    duration=use.nominal_duration,
                    load=_load_mass(use, self.spec, self.graph),
                    force=use.force or 0.0,
                    reach=worst_reach if worst_reach is not None else reaches[k],
                    tau=tau,
                    V=v_steps[k],
                )
            )
        if unreachable is not None:
            return steps, None, v_steps[-1] if v_steps else 0.0, None
        v_task = v_steps[-1] if v_steps else 0.0
        term = fatigue.effort_term(v_task)
        if math.isinf(term):
            return steps, None, v_task, f"{agent.name}'s fatigue reaches V = 1"
        return steps, agent.weights.effort * term, v_task, None

    def _samples(
        self,
        chain: Sequence[SkillUse],
        k: int,
        agent: Agent,
        reaches: list[Reach | None],
        hand: str | None,
    ) -> list[Reach] | None:
        """Where the agent's joints are during skill k: its pose, or a transport's path."""
        use = chain[k]
        if use.skill != "transport" or use.pose is not None:
            pose = use.pose or _nearest_pose(chain, k, -1) or _nearest_pose(chain, k, +1)
            if pose is None:
                return None
            reach = reaches[k] if use.pose is not None else self.kin.reach(agent.name, pose)
            return [reach] if reach is not None and reach.D > 0 and reach.q else None
        start = _nearest_pose(chain, k, -1)
        end = _nearest_pose(chain, k, +1)
        ends = [p for p in (start, end) if p is not None]
        if not ends:
            return None
        a = np.asarray(self.spec.poses[ends[0]].placement.position)
        b = np.asarray(self.spec.poses[ends[-1]].placement.position)
        found: list[Reach] = []
        for t in np.linspace(0.0, 1.0, TRANSPORT_SAMPLES):
            if t == 0.0 or t == 1.0:
                reach = self.kin.reach(agent.name, ends[0] if t == 0.0 else ends[-1])
                if reach.D > 0 and reach.q:
                    found.append(reach)
                    hand = hand or reach.hand
                continue
            point = tuple(float(x) for x in (1 - t) * a + t * b)
            q = self.kin.configuration_at(agent.name, (point[0], point[1], point[2]), hand)
            if q is not None:
                found.append(Reach(R=1, N=1, D=1.0, hand=hand, q=q))
        return found or None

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

    def end_state(self, task: str, agent: str, v0: np.ndarray) -> np.ndarray:
        """Every fatigue joint's V at the end of a task that started from V0."""
        effort = self.efforts[(task, agent)]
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

        `sequences[agent]` lists (task, start, end). A task's effort term becomes
        |log(1 - V)| with V reached from the fatigue the agent brought to it; tasks not in any
        sequence keep their independent costs.
        """
        costs = {t: dict(by_agent) for t, by_agent in table.costs.items()}
        for agent_name, sequence in sequences.items():
            agent = self.spec.agents[agent_name]
            params = self.parameters[agent_name]
            v = np.zeros(len(params.joints))
            clock = 0.0
            for task, start, end in sorted(sequence, key=lambda s: (s[1], s[2], s[0])):
                v = fatigue.rest(v, start - clock, params.capacity, params.recovery)
                old = costs[task][agent_name]
                if (task, agent_name) not in self.efforts or old.total is None:
                    clock = end
                    continue
                effort = self.efforts[(task, agent_name)]
                v_steps = self.step_fatigue(effort, params, v)
                v = self.end_state(task, agent_name, v)
                clock = end
                term = fatigue.effort_term(v_steps[-1] if v_steps else 0.0)
                steps = [
                    s.model_copy(update={"V": vs})
                    for s, vs in zip(old.steps, v_steps, strict=False)
                ]
                if math.isinf(term):
                    costs[task][agent_name] = old.model_copy(
                        update={
                            "total": None,
                            "effort": None,
                            "V": v_steps[-1],
                            "steps": steps,
                            "reason": f"{agent_name}'s accumulated fatigue reaches V = 1",
                        }
                    )
                    continue
                effort_value = agent.weights.effort * term
                assert old.complexity is not None and old.dexterity is not None
                total = agent.weights.complexity * old.complexity + old.dexterity + effort_value
                costs[task][agent_name] = old.model_copy(
                    update={
                        "total": total,
                        "effort": effort_value,
                        "V": v_steps[-1] if v_steps else 0.0,
                        "steps": steps,
                    }
                )
        return CostTable(costs=costs)


def build_costs(
    spec: Spec, graph: AndOrGraph, kinematics: Kinematics
) -> tuple[CostTable, CostBuilder]:
    builder = CostBuilder(spec, graph, kinematics)
    return builder.table(), builder


Recost = Callable[[CostTable, Mapping[str, Sequence[tuple[str, float, float]]]], CostTable]
