"""The solve stage: from an AND/OR graph and a cost table to a plan's choices and times.

`solve()` is the entry point (api.py) and `Solution` its answer (solution.py); `problem` is the
common, integer-scaled reading of the input every solver shares; `dp` proves the optimal cost,
`cpsat` (with its model in `cpsat_model`) and `astar` are the two ways of finding the plan, and
`schedule` and `scope` what they share. The names below are loaded on first use, so importing
this package (for `NoFeasiblePlan` or `Pin`) does not load OR-Tools.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

_EXPORTS = {
    "Assignment": "compiler.solve.solution",
    "ObjectiveLevel": "compiler.base.levels",
    "Recost": "compiler.solve.solution",
    "Solution": "compiler.solve.solution",
    "TimedSequence": "compiler.solve.solution",
    "NoFeasiblePlan": "compiler.solve.errors",
    "SearchLimit": "compiler.solve.errors",
    "COST_RESOLUTION": "compiler.solve.problem",
    "TIME_RESOLUTION": "compiler.solve.problem",
    "Pin": "compiler.solve.problem",
    "SettingsLike": "compiler.solve.api",
    "solve": "compiler.solve.api",
}

if TYPE_CHECKING:
    from compiler.base.levels import ObjectiveLevel
    from compiler.solve.api import SettingsLike, solve
    from compiler.solve.errors import NoFeasiblePlan, SearchLimit
    from compiler.solve.problem import COST_RESOLUTION, TIME_RESOLUTION, Pin
    from compiler.solve.solution import Assignment, Recost, Solution, TimedSequence


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'compiler.solve' has no attribute {name!r}")


__all__ = [
    "COST_RESOLUTION", "TIME_RESOLUTION", "Assignment", "NoFeasiblePlan", "ObjectiveLevel", "Pin",
    "Recost", "SearchLimit", "SettingsLike", "Solution", "TimedSequence", "solve",
]
