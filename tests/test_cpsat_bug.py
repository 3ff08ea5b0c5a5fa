"""A bug in OR-Tools 9.15's CP-SAT, reduced to seven variables, and the formulation that avoids it.

Found as the root cause of an INFEASIBLE answer on a model with a known plan (the instance of
test_solver.py's `test_makespan_first_on_an_instance_whose_cost_optimum_is_slow`): two tasks
before a third whose interval is optional, in one no-overlap (or cumulative). With the optional
interval built as (start, size, end) over an end *variable*, 9.15 proves the model infeasible
during presolve's probing ("INFEASIBLE: 'during probing initial propagation'"), and with presolve
off as well, though leaving the optional task out (presence false) is a solution. 9.14 solves the
same model (measured); so does 9.15 once the optional interval's end is the expression
start + size. rolecast's model (compiler/solve/cpsat_model.py) builds every optional interval
that way.

The first test is the bug report: it states the right answer, and is expected to fail on exactly
the releases that have the bug; once OR-Tools fixes it, the test passes there and the xfail mark,
strict, says the workaround's reason has gone.
"""

from __future__ import annotations

from importlib.metadata import version

import pytest
from ortools.sat.python import cp_model

ORTOOLS = version("ortools")
BUGGY = ORTOOLS.startswith("9.15.")


def _model(optional_end_is_a_variable: bool, scheduling: str = "no_overlap",
           presence: int | None = None) -> cp_model.CpModel:
    """Two unit tasks before a start; an optional 2-tick task there; everything in [0, 3]."""
    m = cp_model.CpModel()
    s0, e0 = m.new_int_var(0, 3, "s0"), m.new_int_var(0, 3, "e0")
    s1, e1 = m.new_int_var(0, 3, "s1"), m.new_int_var(0, 3, "e1")
    s2, e2 = m.new_int_var(0, 3, "s2"), m.new_int_var(0, 3, "e2")
    present = m.new_bool_var("present")
    first = m.new_interval_var(s0, 1, e0, "first")
    second = m.new_interval_var(s1, 1, e1, "second")
    if optional_end_is_a_variable:
        third = m.new_optional_interval_var(s2, 2, e2, present, "third")
    else:
        third = m.new_optional_fixed_size_interval_var(s2, 2, present, "third")
        m.add(e2 == s2 + 2).only_enforce_if(present)
    if scheduling == "no_overlap":
        m.add_no_overlap([first, second, third])
    else:
        m.add_cumulative([first, second, third], [1, 1, 1], 1)
    m.add(e0 <= s2)
    m.add(e1 <= s2)
    if presence is not None:
        m.add(present == presence)
    return m


def _status(model: cp_model.CpModel, **parameters: object) -> str:
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_time_in_seconds = 10.0
    for key, value in parameters.items():
        setattr(solver.parameters, key, value)
    return str(solver.status_name(solver.solve(model)))


def test_the_model_has_a_solution() -> None:
    """Without the optional task: first at 0, second at 1, the start at 2 (or 3)."""
    assert _status(_model(True, presence=0)) == "OPTIMAL"
    assert _status(_model(True, presence=1)) == "INFEASIBLE"  # 1 + 1 + 2 > 3: it must go


@pytest.mark.xfail(BUGGY, strict=True, reason=f"OR-Tools {ORTOOLS}: an optional interval with "
                   "an end variable after two precedences makes CP-SAT prove a feasible model "
                   "infeasible")
@pytest.mark.parametrize("scheduling", ["no_overlap", "cumulative"])
def test_or_tools_bug_report(scheduling: str) -> None:
    assert _status(_model(True, scheduling)) == "OPTIMAL"


@pytest.mark.xfail(BUGGY, strict=True, reason="the same without presolve")
def test_or_tools_bug_report_without_presolve() -> None:
    assert _status(_model(True), cp_model_presolve=False) == "OPTIMAL"


@pytest.mark.parametrize("scheduling", ["no_overlap", "cumulative"])
def test_the_formulation_rolecast_uses_is_solved_right(scheduling: str) -> None:
    assert _status(_model(False, scheduling)) == "OPTIMAL"
