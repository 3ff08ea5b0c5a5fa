"""The open sets of the compiler live in registries (issue 20): objectives and skills.

A stage asks an objective or a skill what it needs (its value, its unit, its CP-SAT form; whether
it moves along a path) instead of comparing a name with a word. These tests hold the registries
to the words the language and the plan file know, solve every ranking the registry allows, and
keep the comparisons from coming back.
"""

from __future__ import annotations

import itertools
import re
from pathlib import Path
from typing import Any

import pytest

from bench.instances import paper_frame
from compiler.base.choices import OBJECTIVES
from compiler.language.skills import SKILL_KINDS, along_path
from compiler.language.spec import DEFAULT_DURATION_S, FORCE_SKILLS, LOAD_FROM_SUBJECT, SKILLS
from compiler.plan.model import PlanObjective
from compiler.solve.api import solve
from compiler.solve.objectives import OBJECTIVE_KINDS, objective, ranked, with_tie_breaks

ROOT = Path(__file__).resolve().parents[1]
RANKINGS = [p for n in range(1, len(OBJECTIVES) + 1) for p in itertools.permutations(OBJECTIVES, n)]


def test_every_objective_word_has_its_objective() -> None:
    assert tuple(OBJECTIVE_KINDS) == OBJECTIVES
    with pytest.raises(ValueError, match="unknown objective 'speed'"):
        objective("speed")
    for bad in [(), ("cost", "cost"), ("cost", "speed")]:
        with pytest.raises(ValueError, match="objective must rank"):
            ranked(bad)


def test_the_plans_objective_has_a_value_for_every_objective() -> None:
    """`verify` reads a level's value from the plan by the objective's name (it imports no
    solver): the plan's `objective` carries one field per objective."""
    assert set(PlanObjective.model_fields) == set(OBJECTIVES)


def test_a_level_the_dp_proves_alone_needs_no_tie_break() -> None:
    assert with_tie_breaks(("cost",)) == ("cost",)
    assert with_tie_breaks(("makespan",)) == ("makespan", "cost")
    assert with_tie_breaks(("makespan", "cost")) == ("makespan", "cost")


@pytest.mark.parametrize("order", RANKINGS, ids="-".join)
@pytest.mark.parametrize("use_dp", [True, False], ids=["dp", "plain"])
def test_every_ranking_reports_its_levels_in_order(order: tuple[str, ...], use_dp: bool) -> None:
    """The paper's frame under each ranking: the solution's levels are the ranked objectives,
    in rank order, each with the value the solution has and a bound no larger; the first level
    is the same optimum with and without the DP."""
    frame = paper_frame()
    found = solve(frame.graph, frame.costs, objective=order, use_dp=use_dp, time_limit=20)
    assert found.status == "OPTIMAL"
    assert found.objective == list(order)
    assert [lv.name for lv in found.levels] == list(order)
    for level in found.levels:
        assert level.value == pytest.approx(objective(level.name).of(found), abs=1e-9)
        assert level.bound is not None and level.bound <= level.value + 1e-9
        assert level.optimal
    other = solve(frame.graph, frame.costs, objective=order, use_dp=not use_dp, time_limit=20)
    first = objective(order[0])
    assert first.of(found) == pytest.approx(first.of(other), abs=1e-6)


def test_the_skill_tables_are_the_registrys() -> None:
    assert SKILLS == tuple(SKILL_KINDS)
    assert DEFAULT_DURATION_S == {s.name: s.duration_s for s in SKILL_KINDS.values()}
    assert LOAD_FROM_SUBJECT == {"pickup", "transport", "place", "align", "insert", "slide",
                                 "hold"}
    assert FORCE_SKILLS == {"tool", "drill", "slide", "insert"}
    assert [s for s in SKILLS if along_path(s)] == ["transport"]
    assert not along_path("no such skill")


COMPARISONS = re.compile(r"""[!=]= ?["'](transport|cost|makespan)["']""")
"""A name compared with a word of an open set: what the registries replace."""
REGISTRIES = {"compiler/solve/objectives.py", "compiler/language/skills.py"}


def test_no_stage_compares_an_objective_or_a_skill_with_a_word() -> None:
    found = []
    for folder in ("compiler", "tui"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            if rel in REGISTRIES:
                continue
            for number, line in enumerate(path.read_text().splitlines(), 1):
                if COMPARISONS.search(line):
                    found.append(f"{rel}:{number}: {line.strip()}")
    assert not found, "ask the registry instead:\n" + "\n".join(found)


def test_every_cost_term_is_a_field_of_a_cost_of_the_weights_and_of_the_plan() -> None:
    from compiler.base.choices import COST_TERMS
    from compiler.cost.table import AgentTaskCost
    from compiler.cost.terms import TERMS
    from compiler.language.spec import Weights
    from compiler.plan.model import PlanWeights

    assert tuple(t.name for t in TERMS) == COST_TERMS
    assert [t.symbol for t in TERMS] == ["T", "D", "V"]
    for term in TERMS:
        assert term.name in AgentTaskCost.model_fields
        assert term.name in Weights.model_fields and term.name in PlanWeights.model_fields


@pytest.mark.parametrize("golden", sorted((ROOT / "tests" / "golden").glob("*.golden.json")),
                         ids=lambda p: p.name.split(".")[0])
def test_the_plans_own_weights_give_back_every_total(golden: Path) -> None:
    """Re-weighting (the what-if) with the weights a cost was priced with is the identity, term
    by term through the registry: every finite total of the shipped examples comes back."""
    import json

    from compiler.cost.weights import reweighted
    from compiler.plan.model import Plan

    data = json.loads(golden.read_text())
    data["solver"].setdefault("wall_s", 0.0)  # the golden files leave out what a run varies
    plan = Plan.model_validate(data)
    betas = {a.name: a.weights.model_dump() for a in plan.agents}
    checked = 0
    for task in plan.tasks:
        for agent, cost in task.costs.items():
            own = betas[agent]
            again = reweighted(cost, own, own)
            if cost.total is None:
                assert again is None
                continue
            # The golden files keep 6 significant digits of each term and of the total.
            assert again == pytest.approx(cost.total, rel=1e-5, abs=1e-6)
            other = {"complexity": 2.0, "dexterity": 3.0, "effort": 5.0}
            if own["dexterity"] > 0 and own["effort"] > 0:
                expected = (3.0 * (cost.dexterity or 0.0) / own["dexterity"]
                            + 5.0 * (cost.effort or 0.0) / own["effort"])
                assert reweighted(cost, own, other) == pytest.approx(expected, rel=1e-12)
            checked += 1
    assert checked > 0


def _golden_plan(name: str) -> Any:
    import json

    from compiler.plan.model import Plan

    data = json.loads((ROOT / "tests" / "golden" / f"{name}.golden.json").read_text())
    data["solver"].setdefault("wall_s", 0.0)
    return Plan.model_validate(data)


def test_verify_checks_every_term_of_the_registry_from_the_costs_own_indices() -> None:
    """`verify` recomputes each term through the registry (`Term.of_indices`) and names the
    term that is wrong: a complexity of 0.5 on a finite cost (eq. 1 gives 0 to an agent with
    every skill) was only a wrong total before, the term itself unnamed."""
    from compiler.plan.verify_physics import physics_violations

    plan = _golden_plan("aluminium_frame")
    assert [v for v in physics_violations(plan) if v.kind == "cost-terms"] == []
    task = next(t for t in plan.tasks if t.agent is not None)
    cost = task.costs[task.agent]
    tampered = plan.model_copy(deep=True)
    entry = tampered.task(task.name).costs[task.agent]
    object.__setattr__(entry, "complexity", 0.5)
    said = [v.message for v in physics_violations(tampered) if v.kind == "cost-terms"]
    assert any("the complexity term is 0.5" in m for m in said), said
    assert cost.complexity == 0.0


def test_the_reports_terms_are_the_registrys_in_its_order(tmp_path: Path) -> None:
    """The report's "why this agent" columns and its chart of terms come from the registry:
    each term's formula heads its column (its index beside it where it has one) and names its
    bar, in eq. (7)'s order."""
    from pictures_helpers import figures_of

    from compiler.cost.terms import TERMS
    from compiler.pictures.report_html import WHY_HEAD, write_report

    heads = [h for t in TERMS for h in (t.formula, t.index_head) if h]
    assert WHY_HEAD[1:1 + len(heads)] == heads
    out = tmp_path / "report.html"
    write_report(_golden_plan("aluminium_frame"), out)
    bars = [trace for figure in figures_of(out.read_text()).values() for trace in figure["data"]
            if trace.get("type") == "bar" and trace.get("meta", {}).get("role") in
            {t.name for t in TERMS}]
    assert [b["name"] for b in bars] == [t.formula for t in TERMS]


@pytest.mark.parametrize("example", ["aluminium_frame", "motor_mount", "control_box"])
def test_a_plan_carries_the_whole_and_or_graph_of_its_spec(example: str) -> None:
    """A run and a replan read the AND/OR graph out of the plan file (`Plan.graph`), with no
    stand-in: every node, hyperarc and task the spec's graph has, each task with its skills and
    the place it was written (a plan's graph once held placeholder tasks with empty chains)."""
    from compiler.andor.load import load

    spec_graph = load(ROOT / "examples" / f"{example}.asm").graph
    plan_graph = _golden_plan(example).graph()
    assert plan_graph.goal == spec_graph.goal
    assert plan_graph.topological_nodes() == spec_graph.topological_nodes()

    def node(n: Any) -> tuple[Any, ...]:
        return (n.name, n.parts, n.is_part, n.hyperarcs)

    def arc(h: Any) -> tuple[Any, ...]:
        return (h.name, h.kind, h.makes, h.children, h.stages)

    def task(t: Any) -> tuple[Any, ...]:
        return (t.name, t.hyperarc, t.skills, t.span.line, t.span.column)

    assert {k: node(n) for k, n in plan_graph.nodes.items()} == {
        k: node(n) for k, n in spec_graph.nodes.items()}
    assert {k: arc(h) for k, h in plan_graph.hyperarcs.items()} == {
        k: arc(h) for k, h in spec_graph.hyperarcs.items()}
    assert {k: task(t) for k, t in plan_graph.tasks.items()} == {
        k: task(t) for k, t in spec_graph.tasks.items()}
