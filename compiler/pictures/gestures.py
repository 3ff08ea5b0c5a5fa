"""Which tasks of a plan end on a worker's gesture, and whose: execution's own rule.

The rule lives once, in compiler.execution.structure (a human's task ends on that worker's
gesture; a robot's at a hand-over), and a run applies it to the plan model; the report asks the
same function, so its Gantt chart marks exactly the waits a run will have.
"""

from __future__ import annotations

from compiler.execution.allocation import Allocation
from compiler.execution.structure import TaskStructure
from compiler.plan.model import Plan


def gesture_waits(plan: Plan) -> dict[str, str | None]:
    """For every assigned task, the worker whose gesture ends it (None: it ends by itself)."""
    return dict(TaskStructure.of(plan, plan.graph(), Allocation.of_plan(plan)).gesture_by)
