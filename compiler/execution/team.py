"""The team as a run tracks it: each agent's fatigue joints and parameters, read off the plan.

A run integrates eqs. (4)-(5) along what really happens (tasks that start late, workers who
wait), with the plan's own numbers: the joints are those the plan's steps have torques on, in the
order they first appear, and V of eq. (6) is the larger mean over the joint sets of those steps
(the loaded arm). Capacity and threshold are one value for all joints, one per joint, or one per
arm joint shared by both arms; a threshold in % (a share of effort limits only the URDF knows)
counts any load.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from compiler.bodies.fatigue import JointParameters
from compiler.bodies.human_model import arm_role
from compiler.cost.weights import reweighted
from compiler.plan.model import Plan, PlanAgent

Weights = dict[str, float]
"""complexity, dexterity, effort: the betas of eq. (7)."""


@dataclass(frozen=True)
class AgentFatigue:
    """One agent's fatigue model in a run."""

    params: JointParameters
    arms: tuple[tuple[int, ...], ...]
    """Index sets V is averaged over (eq. 6); the agent's V is the larger mean (the loaded arm)."""


def _per_joint(values: list[float], joints: tuple[str, ...]) -> np.ndarray:
    """One value for all joints, one per joint, or one per arm joint shared by both arms."""
    if not joints:
        return np.zeros(0)
    if len(values) == len(joints):
        return np.asarray(values, dtype=float)
    if len(values) > 1:
        roles = list(dict.fromkeys(arm_role(j) for j in joints))
        if len(values) == len(roles):
            by_role = dict(zip(roles, values, strict=True))
            return np.asarray([by_role[arm_role(j)] for j in joints], dtype=float)
    return np.full(len(joints), float(values[0]) if values else 1.0)


def agent_fatigue(plan: Plan, agent: PlanAgent) -> AgentFatigue:
    joints: dict[str, None] = {}
    arm_sets: dict[tuple[str, ...], None] = {}
    for task in plan.tasks:
        cost = task.costs.get(agent.name)
        for step in cost.steps if cost else ():
            if step.tau:
                joints.update(dict.fromkeys(step.tau))
                arm_sets[tuple(step.tau)] = None
    names = tuple(joints)
    index_of = {j: k for k, j in enumerate(names)}
    arms = tuple(tuple(index_of[j] for j in arm) for arm in arm_sets)
    arms = arms or (tuple(range(len(names))),)
    threshold = [float(v) for v in agent.threshold or [0.0]]
    if agent.threshold_unit == "%":
        threshold = [0.0]  # a share of effort limits only the URDF knows: count any load
    params = JointParameters(names, _per_joint([float(c) for c in agent.capacity], names),
                             _per_joint(threshold, names), float(agent.recovery))
    return AgentFatigue(params, arms)


def team_of(plan: Plan) -> dict[str, AgentFatigue]:
    return {a.name: agent_fatigue(plan, a) for a in plan.agents}


def betas_of(plan: Plan) -> dict[str, Weights]:
    """Every agent's weights as the plan computed its costs with."""
    return {a.name: a.weights.model_dump() for a in plan.agents}


def reweighted_costs(plan: Plan, weights: Mapping[str, Mapping[str, float]]
                     ) -> dict[str, dict[str, float | None]]:
    """Every c(w, task) again with eq. (7) and the given betas (agents absent keep theirs)."""
    betas = betas_of(plan)
    out: dict[str, dict[str, float | None]] = {}
    for task in plan.tasks:
        out[task.name] = {}
        for agent, cost in task.costs.items():
            out[task.name][agent] = reweighted(cost, betas[agent], weights.get(agent, betas[agent]))
    return out
