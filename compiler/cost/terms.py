"""The terms of eq. (7), one small object each: the registry the stages iterate.

c(w, task) = beta_T * T + beta_D * sum |log D| + beta_V * |log(1 - V)|. Each term has the word
that names its weight (`weights { complexity 1, dexterity 1, effort 1 }`) and its field in a
priced cost and in the plan (`AgentTaskCost.complexity` ...: the plan file names each term's
weighted value by its word), a symbol, and its value before weighting, recovered from a priced
cost and the betas it was priced with (a what-if re-weights these; nothing is recomputed from
the bodies). The what-if sliders, the dashboard's cost panel and its "why", re-weighting and
verify's checks of a total iterate this table.

A new term is still more than an entry here: the cost stage computes it (compiler.cost.builder)
and `Weights`, `AgentTaskCost` and the plan model carry its field (docs/architecture.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from compiler.base.choices import COST_TERMS, CostTerm
from compiler.bodies import fatigue
from compiler.cost.table import AgentTaskCost


@dataclass(frozen=True)
class Term:
    name: CostTerm
    """Its weight's word, and its field in a priced cost and in the plan."""
    symbol: str
    """As Table II and the dashboard head its column."""
    raw: Callable[[AgentTaskCost, Mapping[str, float]], float]
    """Its value before weighting (inf where it is infinite), from a cost priced with these
    betas."""

    def weighted(self, cost: AgentTaskCost) -> float | None:
        """Its weighted value in a priced cost (None: infinite)."""
        value: float | None = getattr(cost, self.name)
        return value


def _complexity(cost: AgentTaskCost, betas: Mapping[str, float]) -> float:
    return 0.0 if cost.complexity is not None else math.inf


def _dexterity(cost: AgentTaskCost, betas: Mapping[str, float]) -> float:
    """The plan's term over its beta; recomputed from the steps' D where the beta was 0."""
    if cost.dexterity is not None and betas.get("dexterity", 0.0) > 0:
        return cost.dexterity / betas["dexterity"]
    raw = 0.0
    for step in cost.steps:
        if step.reach is not None:
            d = step.reach.D
            raw = math.inf if d <= 0 else raw + abs(math.log(d))
    return raw


def _effort(cost: AgentTaskCost, betas: Mapping[str, float]) -> float:
    """The plan's term over its beta; |log(1 - V)| of the cost's V where the beta was 0."""
    if cost.effort is not None and betas.get("effort", 0.0) > 0:
        return cost.effort / betas["effort"]
    if cost.effort is None and cost.total is None and cost.complexity is not None and (
            cost.dexterity is not None):
        return math.inf
    return fatigue.effort_term(cost.V)


TERMS: tuple[Term, ...] = (
    Term("complexity", "T", _complexity),
    Term("dexterity", "D", _dexterity),
    Term("effort", "V", _effort),
)
"""In eq. (7)'s order."""
assert tuple(t.name for t in TERMS) == COST_TERMS, "every cost-term word has its Term"


def raw_terms(cost: AgentTaskCost, betas: Mapping[str, float]) -> dict[str, float]:
    """Every term before weighting, by name; `betas` are the weights the cost was computed
    with."""
    return {term.name: term.raw(cost, betas) for term in TERMS}
