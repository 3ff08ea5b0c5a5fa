"""The fatigue bookkeeping of the cost stage: a task's torque profile and the V it leads to.

A task's effort is kept as its profile (eqs. 4-5 over constant-torque segments), so that V can be
recomputed from any starting fatigue: from rest for the independent costs, from what the agent
brought to the task for accumulated fatigue and shifts (compiler.cost.accumulated).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from compiler.bodies import fatigue
from compiler.bodies.fatigue import JointParameters
from compiler.bodies.human_model import arm_role
from compiler.cost.protocol import Kinematics
from compiler.language.spec import Agent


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
    arm = kinematics.arm_joints(agent.name, kinematics.tcps(agent.name)[0])
    if len(agent.capacity) == 1:
        capacity = np.full(len(joints), agent.capacity[0])
    else:
        by_arm = dict(zip([arm_role(j) for j in arm], agent.capacity, strict=False))
        capacity = np.array([by_arm[arm_role(j)] for j in joints])
    if agent.threshold.unit == "%":
        limits = kinematics.effort_limits(agent.name)
        threshold = np.array([agent.threshold.value * limits.get(j, 0.0) for j in joints])
    else:
        threshold = np.full(len(joints), agent.threshold.value)
    return JointParameters(joints, capacity, threshold, agent.recovery)


def step_fatigue(effort: TaskEffort, params: JointParameters, v0: np.ndarray) -> list[float]:
    """V (eq. 6) at the end of each step: the mean over the most fatigued arm used."""
    values = fatigue.run(effort.profile, v0, params.capacity, params.recovery, params.threshold)
    index = {j: k for k, j in enumerate(params.joints)}
    out: list[float] = []
    for end in effort.step_ends:
        v = values[end] if end >= 0 else v0
        out.append(max(fatigue.mean_fatigue(v[[index[j] for j in arm]]) for arm in effort.arms))
    return out

