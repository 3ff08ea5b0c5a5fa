"""Plans edited by hand, by another tool or by an attacker: `verify` refuses each tampering with
the task named, survives any file, and `run` refuses with the very same diagnostics before
anything starts (no traceback, no exit 70, no half log, no run that waits forever)."""

from __future__ import annotations

import copy
import json
import math
import os
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from bench.instances import paper_frame, sized, spec_for
from compiler.plan import Plan, PlanFileError, build_plan, read_plan
from compiler.plan.verify import verify_plan
from compiler.solve.api import solve

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "aluminium_frame.asm"
Edit = Callable[[dict[str, Any]], None]


@pytest.fixture(scope="module")
def frame() -> dict[str, Any]:
    """The paper's frame, solved: a plan that verifies, as JSON."""
    instance = paper_frame()
    plan = build_plan(spec_for(instance), instance.graph, instance.costs,
                      solve(instance.graph, instance.costs))
    assert verify_plan(plan) == []
    data: dict[str, Any] = json.loads(plan.to_json())
    return data


def task(data: dict[str, Any], name: str) -> dict[str, Any]:
    return next(t for t in data["tasks"] if t["name"] == name)


def _set(name: str, **fields: Any) -> Edit:
    def edit(data: dict[str, Any]) -> None:
        task(data, name).update(fields)
    return edit


def _shift(name: str, by: float) -> Edit:
    def edit(data: dict[str, Any]) -> None:
        t = task(data, name)
        t["start"] += by
        t["end"] += by
    return edit


def _swap_times(name: str) -> Edit:
    def edit(data: dict[str, Any]) -> None:
        t = task(data, name)
        t["start"], t["end"] = t["end"], t["start"]
    return edit


def _cost(name: str, agent: str, **fields: Any) -> Edit:
    def edit(data: dict[str, Any]) -> None:
        entry = task(data, name)["costs"][agent]
        for key, value in fields.items():
            entry[key] = value(entry[key]) if callable(value) else value
    return edit


def _pin_everything(data: dict[str, Any]) -> None:
    for t in data["tasks"]:
        if t["agent"] is not None:
            t.update(pinned=True, start=0.0, end=1.0)


def _duplicate(name: str) -> Edit:
    def edit(data: dict[str, Any]) -> None:
        data["tasks"].append(copy.deepcopy(task(data, name)))
    return edit


def _cycle(data: dict[str, Any]) -> None:
    arc = next(h for h in data["hyperarcs"] if h["name"] == "feed_SP")
    arc["from"] = ["frame"]


def _unknown_cost_agent(data: dict[str, Any]) -> None:
    entry = task(data, "align_cj")["costs"]
    entry["ghost"] = entry["operator"]


# Each tampering of the adversarial pass that verify used to accept, or died on, and the name a
# refusal must mention.
SEMANTIC: dict[str, tuple[Edit, str]] = {
    "NaN start": (_set("align_cj", start=math.nan), "align_cj"),
    "infinite end": (_set("align_cj", end=math.inf), "align_cj"),
    "start at -30 s": (_shift("feed_SP", -30.0), "feed_SP"),
    "ends before it starts": (_swap_times("align_cj"), "align_cj"),
    "negative cost": (_cost("align_cj", "operator", total=-1.0, dexterity=-1.0, effort=0.0,
                            complexity=0.0), "align_cj"),
    "total is not its terms": (_cost("screw_cj", "operator", total=lambda v: v + 0.5),
                               "screw_cj"),
    "pinned on every task": (_pin_everything, "feed_SP"),
    "pinned with a free duration": (_set("align_lp", pinned=True,
                                         end=None), "align_lp"),
    "duplicated task entry": (_duplicate("align_cj"), "align_cj"),
    "agent null": (_set("align_cj", agent=None), "align_cj"),
    "align given to the cobot": (_set("align_cj", agent="cobot"), "align_cj"),
    "together on one agent": (_set("hold_lp", agent="operator"), "hold_lp"),
    "cost for an unknown agent": (_unknown_cost_agent, "align_cj"),
    "a cycle in the graph": (_cycle, "frame"),
    "negative step duration": (lambda d: task(d, "feed_SP")["costs"]["cobot"]["steps"].append(
        {"skill": "pickup", "duration": -5.0}), "feed_SP"),
}


def _pinned_free(data: dict[str, Any]) -> None:
    """A task in the middle of the schedule pinned, so that its 15 s may shrink to 1 s."""
    t = task(data, "align_lp")
    t.update(pinned=True, end=t["start"] + 1.0)


SEMANTIC["pinned with a free duration"] = (_pinned_free, "align_lp")


def refusal(data: dict[str, Any], path: Path) -> str:
    """What verify says of the plan (read and checked); '' when it accepts it."""
    path.write_text(json.dumps(data))  # NaN and Infinity as Python writes them
    try:
        plan = read_plan(path)
    except PlanFileError as error:
        return str(error)
    return "\n".join(str(v) for v in verify_plan(plan))


@pytest.mark.parametrize("name", sorted(SEMANTIC))
def test_each_semantic_tampering_is_refused_with_the_task_named(
    name: str, frame: dict[str, Any], tmp_path: Path
) -> None:
    edit, subject = SEMANTIC[name]
    data = copy.deepcopy(frame)
    edit(data)
    said = refusal(data, tmp_path / "tampered.plan.json")
    assert said, f"{name}: accepted"
    assert subject in said, said


FILE_LEVEL: dict[str, tuple[Callable[[dict[str, Any]], str], str]] = {
    "version true": (lambda d: json.dumps({**d, "version": True}), "version True"),
    "bool for a number": (lambda d: json.dumps(d).replace('"start": 0.0', '"start": true', 1),
                          "task 'feed_SP': start"),
    "bool for a cost": (lambda d: re.sub(r'"total": [0-9.]+', '"total": false', json.dumps(d),
                                         count=1), "task 'feed_SP': costs.cobot.total"),
    "an unknown key in a task": (lambda d: json.dumps(d).replace(
        '"pinned": false', '"pinned": false, "colour": "red"', 1), "task 'feed_SP': colour"),
    "100,000-deep JSON": (lambda d: json.dumps(d)[:-1] + ', "x": ' + "[" * 100_000
                          + "]" * 100_000 + "}", "nested too deeply"),
    "a 5,000-digit integer": (lambda d: json.dumps(d).replace('"seed": 7',
                                                              '"seed": 1' + "0" * 4999, 1),
                              "an integer of 5000 digits"),
    "a seed CP-SAT cannot take": (lambda d: json.dumps(d).replace('"seed": 7',
                                                                  '"seed": 1000000000000', 1),
                                  "the solver's seed 1000000000000"),
    "10^9 solver workers": (lambda d: re.sub(r'"workers": [0-9]+', '"workers": 1000000000',
                                             json.dumps(d)), "workers 1000000000 is not 1 to"),
}


@pytest.mark.parametrize("name", sorted(FILE_LEVEL))
def test_files_no_plan_would_hold_are_refused_with_a_reason(
    name: str, frame: dict[str, Any], tmp_path: Path
) -> None:
    make, said = FILE_LEVEL[name]
    path = tmp_path / "odd.plan.json"
    path.write_text(make(frame))
    result = subprocess.run([sys.executable, "-m", "compiler.cli", "verify", str(path)],
                            cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr and "internal error" not in result.stderr
    assert said in result.stderr, result.stderr


def test_a_replanned_plan_with_pinned_work_verifies() -> None:
    """The new checks of pinned work refuse no plan the solver writes after a replan."""
    for instance in (paper_frame(), sized(40, 4, seed=2)):
        before = solve(instance.graph, instance.costs)
        cut = before.makespan / 2
        pinned = {t: (a.agent, a.start, a.end) for t, a in before.assignment.items()
                  if a.start < cut}
        after = solve(instance.graph, instance.costs, pinned=pinned, release_time=cut)
        plan = build_plan(spec_for(instance), instance.graph, instance.costs, after)
        assert any(t.pinned for t in plan.tasks)
        assert verify_plan(plan) == []


def rolecast(*args: str, cwd: Path = ROOT, cache: Path | None = None
             ) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ)
    if cache is not None:
        env["ROLECAST_CACHE_DIR"] = str(cache)
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


RUN_CASES = ["align given to the cobot", "agent null", "NaN start", "together on one agent",
             "pinned on every task"]


@pytest.mark.parametrize("name", RUN_CASES)
def test_run_refuses_a_tampered_plan_with_the_verifiers_diagnostics(
    name: str, frame: dict[str, Any], tmp_path: Path
) -> None:
    """Before: 33 of 46 tampered plans ran to the end, 12 died with exit 70, 16 with a
    traceback inside the dashboard, 4 waited forever (a `together` on one agent)."""
    edit, subject = SEMANTIC[name]
    data = copy.deepcopy(frame)
    edit(data)
    plan = tmp_path / "tampered.plan.json"
    plan.write_text(json.dumps(data))
    verified = rolecast("verify", str(plan))
    ran = rolecast("run", str(plan), "--headless", "--log", str(tmp_path / "run.log"))
    assert ran.returncode == 1, ran.stderr
    assert "Traceback" not in ran.stderr and "internal error" not in ran.stderr
    assert subject in ran.stderr
    violations = [line for line in verified.stderr.splitlines() if ": violation: " in line]
    assert violations and all(line in ran.stderr for line in violations)
    assert not (tmp_path / "run.log").exists(), "nothing ran, so no log was started"


def test_an_unknown_key_is_refused_before_the_run_starts(frame: dict[str, Any],
                                                         tmp_path: Path) -> None:
    """Before: the unknown key killed the background solver mid-run and left a half log."""
    data = copy.deepcopy(frame)
    data["solver"]["colour"] = "red"
    plan = tmp_path / "tampered.plan.json"
    plan.write_text(json.dumps(data))
    ran = rolecast("run", str(plan), "--headless", "--log", str(tmp_path / "run.log"))
    assert ran.returncode == 1 and "solver.colour" in ran.stderr, ran.stderr
    assert not (tmp_path / "run.log").exists()


def test_verify_says_what_a_plan_only_check_cannot_know() -> None:
    result = rolecast("verify", "--help")
    assert result.returncode == 0
    text = " ".join(result.stdout.split())
    assert "out of reach of a plan-only check" in text and "--spec" in text


def test_verify_spec_recomputes_the_costs_a_plan_only_check_must_trust(tmp_path: Path) -> None:
    """Halve another agent's R at a pose, its D, dexterity term and total alike: the plan is
    still self-consistent (eq. 7 holds for the new D, and the physical checks of the posture do
    not depend on R), and only the spec's sphere sampling can say that R is not that agent's."""
    cache = tmp_path / "cache"
    plan_path = tmp_path / "frame.plan.json"
    assert rolecast("compile", str(EXAMPLE), "-o", str(plan_path), cache=cache).returncode == 0
    clean = rolecast("verify", str(plan_path), "--spec", str(EXAMPLE), cache=cache)
    assert clean.returncode == 0, clean.stderr
    assert "its costs are the spec's" in clean.stdout
    data = json.loads(plan_path.read_text())
    target, other, step = next(
        (t, a, s) for t in data["tasks"] for a, c in t["costs"].items()
        if t["agent"] not in (None, a) and c["total"] is not None
        for s in c["steps"] if s.get("reach") and s["reach"]["R"] >= 2)
    entry = target["costs"][other]
    weight = next(a["weights"]["dexterity"] for a in data["agents"] if a["name"] == other)
    old_d = step["reach"]["D"]
    step["reach"]["R"] //= 2
    step["reach"]["D"] = step["reach"]["R"] / step["reach"]["N"]
    rise = weight * (abs(math.log(step["reach"]["D"])) - abs(math.log(old_d)))
    entry["dexterity"] += rise
    entry["total"] += rise
    tampered = tmp_path / "tampered.plan.json"
    tampered.write_text(json.dumps(data, indent=2))
    plan_only = rolecast("verify", str(tampered), cache=cache)
    assert plan_only.returncode == 0, plan_only.stderr
    against = rolecast("verify", str(tampered), "--spec", str(EXAMPLE), cache=cache)
    assert against.returncode == 1
    assert f"spec-cost: task '{target['name']}' for '{other}'" in against.stderr, against.stderr


def test_plan_model_reads_what_the_solver_writes(frame: dict[str, Any], tmp_path: Path) -> None:
    """Strict reading refuses no plan the compiler writes."""
    path = tmp_path / "frame.plan.json"
    path.write_text(json.dumps(frame, indent=2))
    assert isinstance(read_plan(path), Plan)


@pytest.mark.parametrize("tamper", ["recovery", "capacity"])
def test_verify_spec_checks_the_fatigue_model_the_run_integrates(tmp_path: Path,
                                                                   tamper: str) -> None:
    """Issue 25: every number the run uses is checked. A plan's recovery x 1000 passed `verify`
    and `verify --spec` while the run's V went to 0; a permuted per-joint capacity list passed
    verify's plan-only check (each value is one of the agent's)."""
    cache = tmp_path / "cache"
    plan_path = tmp_path / "frame.plan.json"
    assert rolecast("compile", str(EXAMPLE), "-o", str(plan_path), cache=cache).returncode == 0
    data = json.loads(plan_path.read_text())
    cobot = next(a for a in data["agents"] if a["kind"] == "robot")
    if tamper == "recovery":
        cobot["recovery"] *= 1000
    else:
        cobot["capacity"] = [100.0, 50.0]
        cobot["fatigue_joints"][0]["capacity"] = 50.0
    tampered = tmp_path / "tampered.plan.json"
    tampered.write_text(json.dumps(data, indent=2))
    against = rolecast("verify", str(tampered), "--spec", str(EXAMPLE), cache=cache)
    assert against.returncode == 1
    said = ("recovery 1000 in the plan, 1 in the spec" if tamper == "recovery"
            else "joint panda_joint1's capacity is 50 in the plan, 100 in the spec")
    assert f"spec-team: agent 'cobot': {said}" in against.stderr, against.stderr
