"""The JSON Schemas other tools validate against (issue 22): each has an `$id`, and the numbers
a valid file holds are bounded in it. Before, a plan with D = 7, V = 3 or a negative duration
validated, and the schemas had no `$id`."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from compiler.execution.stream import events_json_schema
from compiler.plan.read import plan_json_schema
from compiler.shift.model import shift_json_schema

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = sorted((ROOT / "tests" / "golden").glob("*.golden.json"))


def _validator(schema: dict[str, Any]) -> jsonschema.protocols.Validator:
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def test_each_schema_has_its_id_and_dialect() -> None:
    ids = {plan_json_schema()["$id"], shift_json_schema()["$id"], events_json_schema()["$id"]}
    assert ids == {"urn:rolecast:plan:1", "urn:rolecast:shift:1", "urn:rolecast:run-events:1"}


@pytest.mark.parametrize("golden", GOLDEN, ids=lambda p: p.stem)
def test_the_shipped_plans_are_valid_and_out_of_range_numbers_are_not(golden: Path) -> None:
    plan = json.loads(golden.read_text())
    plan["solver"]["wall_s"] = 0.03  # the golden plans leave out the run's own measurement
    validator = _validator(plan_json_schema())
    assert list(validator.iter_errors(plan)) == []
    task = next(t for t in plan["tasks"] if t["agent"])
    cost = task["costs"][task["agent"]]
    step = next(s for s in cost["steps"] if s.get("reach"))
    for where, key, value in ((step["reach"], "D", 7.0), (step, "V", 3.0),
                              (step, "duration", -1.0), (task, "start", -5.0),
                              (plan["agents"][0], "capacity", [0.0])):
        bad = copy.deepcopy(plan)
        target = _same(bad, plan, where)
        target[key] = value
        assert list(validator.iter_errors(bad)), f"{key} = {value} passed the schema"


def _same(copy_: Any, original: Any, wanted: Any) -> Any:
    """The object in `copy_` at the place `wanted` holds in `original`."""
    if original is wanted:
        return copy_
    if isinstance(original, dict):
        for key, value in original.items():
            found = _same(copy_[key], value, wanted)
            if found is not None:
                return found
    if isinstance(original, list):
        for a, b in zip(copy_, original, strict=True):
            found = _same(a, b, wanted)
            if found is not None:
                return found
    return None
