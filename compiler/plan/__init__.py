"""The plan stage: the plan file's one model, how it is built, read, written and checked.

model.py (the pydantic Plan, version 1, the contract of docs/plan.md), build.py (a Plan from a
solved spec), read.py (the file to the model and back: the only place either happens),
graph.py (the AND/OR graph and cost table a Plan carries, for a replan), verify.py with
verify_numbers.py and verify_physics.py (`rolecast verify`: every constraint, number and
physical quantity rechecked from the plan alone), against_spec.py (`verify --spec`).

The names below are loaded on first use.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

_EXPORTS = {
    "FORMAT": "compiler.plan.model",
    "VERSION": "compiler.plan.model",
    "Plan": "compiler.plan.model",
    "PlanFileError": "compiler.plan.model",
    "build_plan": "compiler.plan.build",
    "plan_from_json": "compiler.plan.read",
    "plan_json_schema": "compiler.plan.read",
    "read_plan": "compiler.plan.read",
    "read_plan_json": "compiler.plan.read",
    "write_plan": "compiler.plan.read",
}

if TYPE_CHECKING:
    from compiler.plan.build import build_plan
    from compiler.plan.model import FORMAT, VERSION, Plan, PlanFileError
    from compiler.plan.read import (
        plan_from_json,
        plan_json_schema,
        read_plan,
        read_plan_json,
        write_plan,
    )


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'compiler.plan' has no attribute {name!r}")


__all__ = [
    "FORMAT", "VERSION", "Plan", "PlanFileError", "build_plan", "plan_from_json",
    "plan_json_schema", "read_plan", "read_plan_json", "write_plan",
]
