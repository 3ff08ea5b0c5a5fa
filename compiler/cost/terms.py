"""The terms of eq. (7), one small object each: the registry the stages iterate.

c(w, task) = beta_T * T + beta_D * sum |log D| + beta_V * |log(1 - V)|. Each term has the word
that names its weight (`weights { complexity 1, dexterity 1, effort 1 }`) and its field in a
priced cost and in the plan (`AgentTaskCost.complexity` ...: the plan file names each term's
weighted value by its word), a symbol, and its value before weighting, recovered from a priced
cost and the betas it was priced with (a what-if re-weights these; nothing is recomputed from
the bodies). Each also says how it reads in a picture (its formula, and the index shown beside
it: D at the chain's poses, V at the task's end) and what eq. (7) gives for it from the cost's
own indices, which `verify` compares with the stated term. The what-if sliders, the dashboard's
cost panel and its "why", re-weighting, verify's checks of a total and of each term, the
report's "why this agent" tables and its chart of terms iterate this table.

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
    formula: str
    """The weighted term as eq. (7) writes it: the report's column head and legend (a plan's
    `dexterity` is bD * sum |log D|, not D)."""
    of_indices: Callable[[AgentTaskCost, float], float]
    """The weighted term eq. (7) gives from a finite cost's own indices (the steps' D, V at its
    end) and the term's beta: what `verify` compares the stated term with."""
    index_head: str | None = None
    """The index shown beside the term (None: none), as a column head."""
    index: Callable[[AgentTaskCost], str] | None = None
    """That index of a cost, as text."""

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


def pose_ds(cost: AgentTaskCost) -> list[tuple[str, float]]:
    """(pose, D) of every step of the chain with a pose and an index: the D the term sums."""
    return [(s.pose, s.reach.D) for s in cost.steps if s.pose is not None and s.reach is not None]


def ds_text(cost: AgentTaskCost) -> str:
    """D at each pose of the chain, in the chain's order ('-' when no step has one)."""
    found = pose_ds(cost)
    if not found:
        return "-"
    if len({pose for pose, _ in found}) == 1:
        return f"{found[0][1]:.2f}"
    return ", ".join(f"{d:.2f} at {pose}" for pose, d in found)


def _complexity_of_indices(cost: AgentTaskCost, beta: float) -> float:
    """Eq. (1): an agent with every skill of the task has T = 0 (a finite cost has them all)."""
    return 0.0


def _dexterity_of_indices(cost: AgentTaskCost, beta: float) -> float:
    return beta * sum(abs(math.log(d)) for _, d in pose_ds(cost) if d > 0)


def _effort_of_indices(cost: AgentTaskCost, beta: float) -> float:
    return beta * abs(math.log1p(-cost.V)) if cost.V < 1.0 else math.inf


TERMS: tuple[Term, ...] = (
    Term("complexity", "T", _complexity, "T", _complexity_of_indices),
    Term("dexterity", "D", _dexterity, "βD·Σ|log D|", _dexterity_of_indices,
         "D at its poses", ds_text),
    Term("effort", "V", _effort, "βV·|log(1 − V)|", _effort_of_indices,
         "V at end", lambda cost: f"{cost.V:.3f}"),
)
"""In eq. (7)'s order."""
assert tuple(t.name for t in TERMS) == COST_TERMS, "every cost-term word has its Term"


def raw_terms(cost: AgentTaskCost, betas: Mapping[str, float]) -> dict[str, float]:
    """Every term before weighting, by name; `betas` are the weights the cost was computed
    with."""
    return {term.name: term.raw(cost, betas) for term in TERMS}
