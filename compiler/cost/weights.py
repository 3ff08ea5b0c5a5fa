"""Eq. (7) with other weights: a cost's terms before weighting, and its total again.

A what-if (the dashboard's panel, a replan with new betas) re-weights the plan's own T, D and V;
nothing is recomputed from the bodies. Each raw term is the plan's weighted term divided by the
plan's beta, so the plan's own weights give back the plan's totals exactly; only a term whose
beta was 0 (and so is 0 in the plan) is recomputed from the steps' D and V.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from compiler.bodies import fatigue
from compiler.cost.table import AgentTaskCost


def raw_terms(cost: AgentTaskCost, betas: Mapping[str, float]) -> tuple[float, float, float]:
    """T, sum |log D| and |log(1 - V)| before weighting (inf where a term is infinite);
    `betas` are the weights the cost was computed with."""
    t_raw = 0.0 if cost.complexity is not None else math.inf
    if cost.dexterity is not None and betas.get("dexterity", 0.0) > 0:
        d_raw = cost.dexterity / betas["dexterity"]
    else:
        d_raw = 0.0
        for step in cost.steps:
            if step.reach is not None:
                d = step.reach.D
                d_raw = math.inf if d <= 0 else d_raw + abs(math.log(d))
    if cost.effort is not None and betas.get("effort", 0.0) > 0:
        v_raw = cost.effort / betas["effort"]
    elif cost.effort is None and cost.total is None and cost.complexity is not None and (
            cost.dexterity is not None):
        v_raw = math.inf
    else:
        v_raw = fatigue.effort_term(cost.V)
    return t_raw, d_raw, v_raw


def reweighted(cost: AgentTaskCost, betas: Mapping[str, float],
               weights: Mapping[str, float]) -> float | None:
    """Eq. (7) with the weights `weights`; None when the cost is infinite whatever the weights."""
    if cost.total is None:
        return None
    t_raw, d_raw, v_raw = raw_terms(cost, betas)
    total = (weights["complexity"] * t_raw + weights["dexterity"] * d_raw
             + weights["effort"] * v_raw)
    return None if math.isinf(total) or math.isnan(total) else total
