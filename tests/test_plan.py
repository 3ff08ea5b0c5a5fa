"""The plan file: the keys of plan.md, an exact JSON round trip, atomic writes, read errors."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from bench.instances import Params, generate, paper_frame, spec_for
from compiler.plan import Plan, PlanFileError, build_plan, plan_json_schema, read_plan, write_plan
from compiler.solve.api import solve


@pytest.fixture(scope="module")
def plan() -> Plan:
    instance = paper_frame()
    return build_plan(spec_for(instance), instance.graph, instance.costs,
                      solve(instance.graph, instance.costs))


@pytest.fixture(scope="module")
def branching() -> Plan:
    instance = generate(Params(parts=6, agents=3, rotations=6, feed_alternatives=2, seed=2,
                               infeasible=0.3))
    return build_plan(spec_for(instance), instance.graph, instance.costs,
                      solve(instance.graph, instance.costs))


def test_keys_of_the_contract(plan: Plan) -> None:
    data = json.loads(plan.to_json())
    assert {"format", "version", "spec", "agents", "hyperarcs", "tasks", "objective",
            "solver"} <= set(data)
    assert data["format"] == "rolecast-plan" and data["version"] == 1
    assert set(data["spec"]) == {"path", "sha256"}
    assert {"name", "kind", "type", "urdf", "capacity", "recovery", "threshold", "weights",
            "skills"} <= set(data["agents"][0])
    assert {"name", "makes", "from", "chosen", "tasks", "cost"} <= set(data["hyperarcs"][0])
    assert {"name", "hyperarc", "skills", "source", "agent", "start", "end",
            "costs"} <= set(data["tasks"][0])
    assert set(data["tasks"][0]["source"]) == {"file", "line", "column"}
    assert {"total", "complexity", "dexterity", "effort", "reason",
            "steps"} <= set(data["tasks"][0]["costs"]["cobot"])
    assert set(data["objective"]) == {"cost", "makespan"}
    assert {"name", "status", "bound", "gap", "wall_s"} <= set(data["solver"])
    half = next(h for h in data["hyperarcs"] if h["name"] == "join_half")
    assert half["from"] == ["SP", "CJ"] and half["tasks"] == ["align_cj", "screw_cj"]
    assert half["cost"] == pytest.approx(2.507)


def test_infinite_costs_are_null_with_a_reason(plan: Plan) -> None:
    data = json.loads(plan.to_json())
    align = next(t for t in data["tasks"] if t["name"] == "align_cj")
    assert align["costs"]["cobot"]["total"] is None
    assert "not in cobot's skills" in align["costs"]["cobot"]["reason"]
    assert "Infinity" not in plan.to_json() and "NaN" not in plan.to_json()


def test_unchosen_alternatives_have_no_times_and_their_dp_cost(branching: Plan) -> None:
    unchosen = [h for h in branching.hyperarcs if not h.chosen]
    assert unchosen
    for arc in unchosen:
        assert (arc.cost is None) == (arc.reason is not None)
        for name in arc.tasks:
            task = next(t for t in branching.tasks if t.name == name)
            assert (task.agent, task.start, task.end) == (None, None, None)


def test_every_task_is_listed(branching: Plan) -> None:
    assert sorted(t.name for t in branching.tasks) == sorted(
        t for h in branching.hyperarcs for t in h.tasks)


@pytest.mark.parametrize("which", ["plan", "branching"])
def test_json_round_trip_is_exact(which: str, request: pytest.FixtureRequest,
                                  tmp_path: Path) -> None:
    original: Plan = request.getfixturevalue(which)
    path = tmp_path / "frame.plan.json"
    write_plan(original, path)
    again = read_plan(path)
    assert again == original
    assert again.to_json() == path.read_text(encoding="utf-8")


def test_write_is_atomic(plan: Plan, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "frame.plan.json"
    path.write_text("the old plan", encoding="utf-8")

    def fail(src: object, dst: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        write_plan(plan, path)
    assert path.read_text(encoding="utf-8") == "the old plan"
    assert [p.name for p in tmp_path.iterdir()] == ["frame.plan.json"]
    monkeypatch.undo()
    write_plan(plan, path)
    assert read_plan(path) == plan
    assert [p.name for p in tmp_path.iterdir()] == ["frame.plan.json"]


@pytest.mark.parametrize(("text", "message"), [
    ("not json at all", "not a plan file: not JSON (line 1, column 1"),
    ('{"hello": 1}', 'not a rolecast plan (no "format": "rolecast-plan")'),
    ('[1, 2]', "not a rolecast plan"),
    ('{"format": "rolecast-plan", "version": 2}', "version 2; this rolecast reads version 1"),
    ('{"format": "rolecast-plan", "version": 1, "spec": {}}',
     "a corrupt rolecast plan: spec.path: Field required"),
])
def test_read_errors_say_what_is_wrong(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "x.plan.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(PlanFileError) as raised:
        read_plan(path)
    assert message in str(raised.value)
    assert str(path) in str(raised.value)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(PlanFileError, match="cannot read the plan file"):
        read_plan(tmp_path / "absent.json")


def test_truncated_plan_is_corrupt(plan: Plan, tmp_path: Path) -> None:
    path = tmp_path / "cut.plan.json"
    path.write_text(plan.to_json()[:-200], encoding="utf-8")
    with pytest.raises(PlanFileError, match="not JSON"):
        read_plan(path)


def test_schema_describes_the_plan(plan: Plan) -> None:
    schema = plan_json_schema()
    assert schema["title"] == "rolecast plan, version 1"
    assert {"format", "version", "spec", "agents", "hyperarcs", "tasks", "objective",
            "solver"} <= set(schema["properties"])
    hyperarc = schema["$defs"]["PlanHyperarc"]
    assert "from" in hyperarc["properties"]
    json.dumps(schema)
