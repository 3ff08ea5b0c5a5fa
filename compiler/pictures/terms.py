"""The terms of eq. (7) as the pictures name and write them, with D and V beside them.

A plan's `dexterity` and `effort` of a cost are the weighted terms bD * sum |log D| and
bV * |log(1 - V)|, not D and V: a pose reached from every frame (D = 1) has a dexterity term of
0. So the report and the view name each term for what it is, with the agent's own weight when it
is not 1, and show the indices themselves beside it: D of every pose of the chain (the steps'
`reach.D`, the numbers the sum ran over) and V at the end of the task. Nothing is computed here;
every number is the plan's.
"""

from __future__ import annotations

from compiler.cost.table import AgentTaskCost
from compiler.cost.terms import TERMS, ds_text, pose_ds
from compiler.plan.model import Plan

_BY_NAME = {term.name: term for term in TERMS}
T_HEAD = _BY_NAME["complexity"].formula
D_HEAD = _BY_NAME["dexterity"].formula
"""The dexterity term's column head and legend (eq. 7)."""
V_HEAD = _BY_NAME["effort"].formula
"""The effort term's column head and legend (eq. 7)."""


def weights(plan: Plan, agent: str) -> tuple[float, float]:
    """(bD, bV) of an agent as the plan holds them (1, 1 when the plan has no such agent)."""
    found = next((a for a in plan.agents if a.name == agent), None)
    if found is None:
        return 1.0, 1.0
    return found.weights.dexterity, found.weights.effort


def _named(beta: float, term: str) -> str:
    return term if beta == 1.0 else f"{beta:g}·{term}"


def d_name(cost: AgentTaskCost, beta: float) -> str:
    """The dexterity term's name for this cost: |log D|, a sum when the chain has more than
    one pose, with the weight when it is not 1."""
    poses = len(pose_ds(cost))
    return _named(beta, "Σ|log D|" if poses > 1 else "|log D|")


def v_name(beta: float) -> str:
    return _named(beta, "|log(1 − V)|")


def _f(value: float | None) -> str:
    return "∞" if value is None else f"{value:.3f}"


def short(agent: str, cost: AgentTaskCost, assigned: bool, betas: tuple[float, float]) -> str:
    """An agent's cost for a task in two short lines, for a label in the scene."""
    mark = " ✓" if assigned else ""
    if cost.total is None:
        return f"{agent}{mark}: ∞"
    return (f"{agent}{mark}: c {cost.total:.3f}\n"
            f"{d_name(cost, betas[0])} {_f(cost.dexterity)} (D {ds_text(cost)}) + "
            f"{v_name(betas[1])} {_f(cost.effort)} (V {cost.V:.3f})")


def line(agent: str, cost: AgentTaskCost, assigned: bool, betas: tuple[float, float]) -> str:
    """An agent's cost for a task in one line: the total, every weighted term of eq. (7) by its
    name, D and V beside them; an infinite cost with its reason."""
    mark = " (assigned)" if assigned else ""
    if cost.total is None:
        return f"{agent}{mark}: ∞ because {cost.reason}"
    return (f"{agent}{mark}: c = {_f(cost.total)} = T {_f(cost.complexity)} + "
            f"{d_name(cost, betas[0])} {_f(cost.dexterity)} (D {ds_text(cost)}) + "
            f"{v_name(betas[1])} {_f(cost.effort)} (V at end {cost.V:.3f})")
