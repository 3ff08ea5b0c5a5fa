"""The team as a run tracks it: each agent's fatigue model, exactly as the plan carries it.

A run integrates eqs. (4)-(5) along what really happens (tasks that start late, workers who
wait) with the model the cost stage priced the plan with and `rolecast verify` checked: the
plan's `fatigue_joints`, each joint with its capacity and its threshold already in Nm (a `%`
threshold resolved against the URDF's effort limits) and the arms it belongs to. V of eq. (6) is
the larger mean over the arms (the loaded arm). Nothing here re-derives a joint's parameters from
the agent's raw `capacity` or `threshold`: a second derivation once counted a `5 %` threshold as
0 Nm, so the dashboard showed V = 0.0175 where the plan said 0.0.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from compiler.bodies.fatigue import JointParameters
from compiler.cost.weights import reweighted
from compiler.plan.model import Plan, PlanAgent

Weights = dict[str, float]
"""complexity, dexterity, effort: the betas of eq. (7)."""


class NoFatigueModel(ValueError):
    """A plan whose steps load an agent's joints but that carries no `fatigue_joints` for it."""


@dataclass(frozen=True)
class AgentFatigue:
    """One agent's fatigue model in a run."""

    params: JointParameters
    arms: tuple[tuple[int, ...], ...]
    """Index sets V is averaged over (eq. 6); the agent's V is the larger mean (the loaded arm)."""


def agent_fatigue(plan: Plan, agent: PlanAgent) -> AgentFatigue:
    """The agent's `fatigue_joints`, in the plan's order (the order of a shift's fatigue state)."""
    joints = agent.fatigue_joints
    if not joints and any(step.tau or any(p.tau for p in step.path)
                          for task in plan.tasks if (cost := task.costs.get(agent.name))
                          for step in cost.steps):
        raise NoFatigueModel(
            f"agent {agent.name}: the plan's steps load its joints but it has no fatigue_joints "
            "(a plan of an older rolecast: compile its spec again)")
    names = tuple(j.name for j in joints)
    tcps = list(dict.fromkeys(t for j in joints for t in j.arms))
    arms = tuple(tuple(k for k, j in enumerate(joints) if tcp in j.arms) for tcp in tcps)
    params = JointParameters(names, np.array([j.capacity for j in joints], dtype=float),
                             np.array([j.threshold for j in joints], dtype=float),
                             float(agent.recovery))
    return AgentFatigue(params, arms or (tuple(range(len(names))),))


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
