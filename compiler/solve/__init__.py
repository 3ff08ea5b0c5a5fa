"""Allocation and schedule: from an AND/OR graph and a cost table to a plan's choices and times.

`solve()` is the entry point (see api.py); `dp`, `cpsat` and `astar` are the three ways of finding
the plan, and `problem` is the common, integer-scaled reading of the input they share.
"""

from compiler.solve.api import (
    AgentSequence,
    Assignment,
    NoFeasiblePlan,
    ObjectiveLevel,
    Recost,
    SettingsLike,
    Solution,
    TimedSequence,
    solve,
)
from compiler.solve.astar import SearchLimit
from compiler.solve.problem import COST_RESOLUTION, TIME_RESOLUTION, Pin

__all__ = [
    "COST_RESOLUTION",
    "TIME_RESOLUTION",
    "AgentSequence",
    "Assignment",
    "NoFeasiblePlan",
    "ObjectiveLevel",
    "Pin",
    "Recost",
    "SearchLimit",
    "SettingsLike",
    "Solution",
    "TimedSequence",
    "solve",
]
