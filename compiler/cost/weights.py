"""Eq. (7) with other weights: a cost's terms before weighting, and its total again.

A what-if (the dashboard's panel, a replan with new betas) re-weights the plan's own T, D and V;
nothing is recomputed from the bodies. Each raw term is the plan's weighted term divided by the
plan's beta, so the plan's own weights give back the plan's totals exactly; only a term whose
beta was 0 (and so is 0 in the plan) is recomputed from the steps' D and V.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from compiler.cost.table import AgentTaskCost
from compiler.cost.terms import TERMS, raw_terms


def reweighted(cost: AgentTaskCost, betas: Mapping[str, float],
               weights: Mapping[str, float]) -> float | None:
    """Eq. (7) with the weights `weights`; None when the cost is infinite whatever the weights."""
    if cost.total is None:
        return None
    raw = raw_terms(cost, betas)
    total = 0.0
    for term in TERMS:
        total += weights[term.name] * raw[term.name]
    return None if math.isinf(total) or math.isnan(total) else total
