"""The objectives a plan can be ranked by, one small object each: the registry every stage reads.

A spec ranks objectives (`objective [cost, makespan]`); the solver minimises them in that order
(lexicographically). Everything that depends on which objective a level is (its value in a
solution or a plan, its unit, its integer form in CP-SAT and the largest value that form takes,
the bound the dynamic programme proves) is asked of the objective here, so that a stage never
compares a level's name with a word and never takes "not cost" to mean "makespan".

Adding an objective: one `Objective` below and its entry in `OBJECTIVE_KINDS` (and the word in
compiler.base.choices.Objective, which the language and the plan file take their words from).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from compiler.base.choices import OBJECTIVES
from compiler.base.choices import Objective as ObjectiveName
from compiler.solve.problem import COST_RESOLUTION, Problem
from compiler.solve.schedule import Schedule, critical_path_bound, makespan_ticks

if TYPE_CHECKING:
    from ortools.sat.python import cp_model

    from compiler.solve.cpsat_model import AllocationModel
    from compiler.solve.dp import DPResult


class Totals(Protocol):
    """What a solution and a plan's `objective` both carry: the value of every objective."""

    @property
    def cost(self) -> float: ...

    @property
    def makespan(self) -> float: ...


@dataclass(frozen=True)
class Objective:
    """One objective: what it measures and how the solvers and the verifier see it."""

    name: ObjectiveName
    unit: str
    """As printed after a value ("" for a pure number)."""
    of: Callable[[Totals], float]
    """The value of a solution or a plan, in the spec's units."""
    resolution: Callable[[Problem], float]
    """What one integer unit of the solver's model is worth in the spec's units."""
    of_schedule: Callable[[Problem, Schedule], int]
    """The value of a schedule in the model's integer units."""
    expression: Callable[[AllocationModel], cp_model.LinearExpr]
    """CP-SAT's expression of it (a constant part no choice can change may be left out)."""
    constant: Callable[[AllocationModel], int]
    """The part `expression` leaves out (added back to a bound read from CP-SAT)."""
    largest: Callable[[AllocationModel], int]
    """An upper bound of `expression` in the model: the weight of the levels ranked after it."""
    dp_optimum: Callable[[DPResult], int] | None
    """The optimum the dynamic programme proves before any search, where it proves one: the
    solver then fixes this level and searches only the ones after it."""
    greedy_proof: Callable[[Problem, DPResult, Mapping[str, list[str]], int], int | None] | None
    """Ranked right after a level the DP fixed: the bound proving the list schedule of the DP's
    tree optimal for this level too, given the candidates and the horizon (no search needed),
    or None when it does not."""
    bounds_horizon: bool
    """Its optimum, once known, is a horizon every optimal plan fits in (the reproducible pass
    then searches a smaller model)."""


def _cost_ticks(problem: Problem, schedule: Schedule) -> int:
    return sum(problem.options[t][a].steps for t, (a, _) in schedule.items())


COST = Objective(
    name="cost", unit="",
    of=lambda totals: totals.cost,
    resolution=lambda problem: COST_RESOLUTION,
    of_schedule=_cost_ticks,
    expression=lambda m: m.cost_expr(),
    constant=lambda m: m.cost_constant,
    largest=lambda m: m.max_cost(),
    dp_optimum=lambda dp: dp.optimum,
    greedy_proof=None,
    bounds_horizon=False,
)
"""The sum of eq. (7) over the plan's tasks."""

MAKESPAN = Objective(
    name="makespan", unit=" s",
    of=lambda totals: totals.makespan,
    resolution=lambda problem: problem.tick,
    of_schedule=makespan_ticks,
    expression=lambda m: _makespan_var(m),
    constant=lambda m: 0,
    largest=lambda m: m.horizon,
    dp_optimum=None,
    greedy_proof=lambda problem, dp, candidates, horizon: _critical_path(
        problem, dp, candidates, horizon),
    bounds_horizon=True,
)
"""When the last task ends, in seconds."""


def _critical_path(problem: Problem, dp: DPResult, candidates: Mapping[str, list[str]],
                   horizon: int) -> int | None:
    """The critical path through the DP's allowed hyperarcs: when no plan can end before the
    horizon, the list schedule (which fits in it) is optimal."""
    bound = critical_path_bound(problem, dp.allowed, candidates)
    return bound if bound >= horizon else None


def _makespan_var(m: AllocationModel) -> cp_model.LinearExpr:
    assert m.vars.makespan is not None
    return m.vars.makespan


OBJECTIVE_KINDS: dict[str, Objective] = {o.name: o for o in (COST, MAKESPAN)}
assert tuple(OBJECTIVE_KINDS) == OBJECTIVES, "every objective word has its Objective"


def objective(name: str) -> Objective:
    """The objective of a name; ValueError naming the known ones otherwise."""
    try:
        return OBJECTIVE_KINDS[name]
    except KeyError:
        known = ", ".join(f"'{n}'" for n in OBJECTIVE_KINDS)
        raise ValueError(f"unknown objective '{name}' (known: {known})") from None


def ranked(order: tuple[str, ...]) -> tuple[Objective, ...]:
    """A spec's ranking, checked: each objective named once, at least one."""
    if not order or len(set(order)) < len(order) or any(o not in OBJECTIVE_KINDS for o in order):
        known = " and ".join(f"'{n}'" for n in OBJECTIVE_KINDS)
        raise ValueError(f"objective must rank {known}, got {order}")
    return tuple(OBJECTIVE_KINDS[o] for o in order)


def with_tie_breaks(order: tuple[str, ...]) -> tuple[str, ...]:
    """The ranking the solver minimises: a level the DP proves alone stands alone (its optimum
    is the DP's answer); otherwise every objective not ranked breaks the ties, in the
    registry's order."""
    if len(order) == 1 and OBJECTIVE_KINDS[order[0]].dp_optimum is not None:
        return order
    return order + tuple(n for n in OBJECTIVE_KINDS if n not in order)
