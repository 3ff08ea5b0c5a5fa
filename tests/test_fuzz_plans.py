"""Property-based: no plan file, however mutated, makes `verify` or `run`'s plan loading fail with
anything but their own refusal, and a plan they accept runs to its end.

Mutants start from real plans (the paper's frame as solved, a generated plan with alternatives
and together groups, the dashboard's hand-made frame) and get one to four edits: a value
replaced by a nasty one (null, a bool, NaN, infinity, a negative number, 10^308, a long integer,
a string, an empty list or object, another name of the plan), a key deleted or added, a list
item duplicated, dropped or swapped with another, or the JSON text itself cut or sprinkled with
bytes. `read_plan` + `verify_plan` (what `rolecast verify` runs) may only raise PlanFileError;
`read_plan_to_run` (what `rolecast run` runs first) only PlanFileError too. Where it accepts a plan,
the Session with a simulated worker must reach the end: a plan that verifies cannot stall.

Hypothesis runs derandomized and bounded, as the front end's fuzz tests do.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import pytest
from exec_fixtures import frame_plan
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bench.instances import Params, generate, paper_frame, spec_for
from compiler.execution.events import WorkerSim
from compiler.execution.session import Session
from compiler.execution.start import read_plan_to_run
from compiler.plan import PlanFileError, build_plan, read_plan
from compiler.plan.model import Plan
from compiler.plan.verify import verify_plan
from compiler.solve.api import solve

FUZZ = settings(
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                           HealthCheck.function_scoped_fixture],
)


def _solved(instance: Any) -> dict[str, Any]:
    plan = build_plan(spec_for(instance), instance.graph, instance.costs,
                      solve(instance.graph, instance.costs, time_limit=5))
    data: dict[str, Any] = json.loads(plan.to_json())
    return data


BASES: list[dict[str, Any]] = [
    _solved(paper_frame()),
    _solved(generate(Params(parts=5, agents=3, rotations=4, together=0.4, feed_alternatives=2,
                            seed=8, infeasible=0.0))),
    frame_plan(helper=True),
]
NAMES = sorted({t["name"] for b in BASES for t in b["tasks"]}
               | {a["name"] for b in BASES for a in b["agents"]}
               | {h["name"] for b in BASES for h in b["hyperarcs"]})
NASTY: list[Any] = [None, True, False, math.nan, math.inf, -math.inf, -1, -30.0, 0, 0.0, 1e308,
                    10**40, 2**31, "", "x", [], {}, [[[[[]]]]], {"name": None}, [None]]

Path_ = tuple[str | int, ...]


def _paths(value: Any, prefix: Path_ = ()) -> list[Path_]:
    """Every place in the JSON tree (the root excluded)."""
    found: list[Path_] = []
    if isinstance(value, dict):
        for key, inner in value.items():
            found.append(prefix + (key,))
            found.extend(_paths(inner, prefix + (key,)))
    elif isinstance(value, list):
        for index, inner in enumerate(value):
            found.append(prefix + (index,))
            found.extend(_paths(inner, prefix + (index,)))
    return found


def _parent(data: Any, path: Path_) -> Any:
    for step in path[:-1]:
        data = data[step]
    return data


@st.composite
def mutants(draw: st.DrawFn) -> bytes:
    data = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 4))):
        paths = _paths(data)
        path = paths[draw(st.integers(0, len(paths) - 1))]
        parent, key = _parent(data, path), path[-1]
        edit = draw(st.sampled_from(["nasty", "name", "delete", "add", "duplicate", "swap",
                                     "number"]))
        if edit == "nasty":
            parent[key] = copy.deepcopy(draw(st.sampled_from(NASTY)))
        elif edit == "name":
            parent[key] = draw(st.sampled_from(NAMES))
        elif edit == "number" and isinstance(parent[key], int | float):
            parent[key] = parent[key] * draw(st.sampled_from([-1, 0, 0.5, 2, 1e6])) + draw(
                st.sampled_from([0, 1, -1, 0.001]))
        elif edit == "delete":
            del parent[key]
        elif edit == "add" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["colour", "name", "start", "n"]))] = 1
        elif edit == "duplicate" and isinstance(parent, list):
            parent.insert(int(key), copy.deepcopy(parent[key]))
        elif edit == "swap" and isinstance(parent, list) and len(parent) > 1:
            other = draw(st.integers(0, len(parent) - 1))
            parent[key], parent[other] = parent[other], parent[key]
    text = json.dumps(data).encode()
    if draw(st.booleans()) and draw(st.integers(0, 9)) == 0:
        cut = draw(st.integers(0, len(text)))
        text = text[:cut] + draw(st.binary(max_size=4)) + text[cut + draw(st.integers(0, 3)):]
    return text


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("plans") / "mutant.plan.json"


def _runs_to_its_end(plan: Plan) -> None:
    session = Session(plan, sim=WorkerSim(miss_rate=0.3, delay=3.0), seed=1)
    session.run_to_end(limit=20_000)
    assert session.finished, "a plan that verifies stalled: " + str(session.messages[-3:])


@settings(FUZZ, max_examples=600)
@given(text=mutants())
def test_mutated_plans_are_refused_or_run_never_crash(text: bytes, plan_file: Path) -> None:
    plan_file.write_bytes(text)
    try:
        verify_plan(read_plan(plan_file))
    except PlanFileError:
        pass
    try:
        plan = read_plan_to_run(plan_file)
    except PlanFileError:
        return
    _runs_to_its_end(plan)


def test_the_bases_verify_and_run() -> None:
    for base in BASES:
        assert verify_plan(read_plan_from(base)) == []
        _runs_to_its_end(read_plan_from(base))


def read_plan_from(data: dict[str, Any]) -> Plan:
    from compiler.plan import plan_from_json

    return plan_from_json(copy.deepcopy(data), "base")
