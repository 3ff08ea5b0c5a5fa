"""verify_plan: it accepts every plan the solver writes and rejects each kind of broken one."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from bench.instances import Instance, Params, generate, paper_frame, sized, spec_for
from compiler.plan import Plan, build_plan
from compiler.plan.verify import verify_plan
from compiler.solve.api import solve

ROOT = Path(__file__).resolve().parents[1]


def plan_of(instance: Instance, **options: Any) -> Plan:
    solution = solve(instance.graph, instance.costs, **options)
    return build_plan(spec_for(instance), instance.graph, instance.costs, solution)


@pytest.fixture(scope="module")
def frame() -> Plan:
    return plan_of(paper_frame())


@pytest.fixture(scope="module")
def branching() -> Plan:
    """A plan with OR nodes, some alternatives not taken and some nodes not needed."""
    for seed in range(100):
        instance = generate(Params(parts=6, agents=3, rotations=6, feed_alternatives=2,
                                   seed=seed, infeasible=0.0))
        plan = plan_of(instance)
        if _unneeded_arc(plan) and _second_alternative(plan):
            return plan
    raise AssertionError("no instance with an unneeded node")


def kinds(plan: Plan) -> set[str]:
    return {v.kind for v in verify_plan(plan)}


def edit_task(plan: Plan, name: str, **changes: Any) -> Plan:
    tasks = [t.model_copy(update=changes) if t.name == name else t for t in plan.tasks]
    return plan.model_copy(update={"tasks": tasks})


def edit_arc(plan: Plan, name: str, **changes: Any) -> Plan:
    arcs = [h.model_copy(update=changes) if h.name == name else h for h in plan.hyperarcs]
    return plan.model_copy(update={"hyperarcs": arcs})


def task(plan: Plan, name: str) -> Any:
    return next(t for t in plan.tasks if t.name == name)


def _needed(plan: Plan) -> set[str]:
    chosen = {h.makes: h for h in plan.hyperarcs if h.chosen}
    needed, stack = set(), [plan.goal]
    while stack:
        node = stack.pop()
        needed.add(node)
        if node in chosen:
            stack.extend(chosen[node].from_)
    return needed


def _unneeded_arc(plan: Plan) -> str | None:
    needed = _needed(plan)
    return next((h.name for h in plan.hyperarcs if h.makes not in needed), None)


def _second_alternative(plan: Plan) -> str | None:
    needed = _needed(plan)
    return next((h.name for h in plan.hyperarcs
                 if not h.chosen and h.makes in needed and h.cost is not None), None)


@pytest.mark.parametrize("options", [
    {}, {"solver": "astar"}, {"objective": ("makespan", "cost")}, {"objective": ("cost",)},
    {"use_dp": False},
])
def test_every_solver_plan_passes(options: dict[str, Any]) -> None:
    instances = [paper_frame(),
                 generate(Params(parts=6, agents=3, rotations=5, together=0.4, seed=8))]
    if not options or options.get("objective") == ("cost",):
        instances.append(sized(40, 4, seed=3))
    for instance in instances:
        assert verify_plan(plan_of(instance, time_limit=5, **options)) == []


def test_verify_needs_no_solver() -> None:
    code = ("import sys, compiler.plan.verify; "
            "assert not [m for m in sys.modules if m.startswith(('ortools', 'compiler.solve'))]")
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)


def test_goal_without_alternative(frame: Plan) -> None:
    assert "goal" in kinds(edit_arc(frame, "join_frame", chosen=False))


def test_two_alternatives_for_one_node(branching: Plan) -> None:
    other = _second_alternative(branching)
    assert other is not None
    assert kinds(edit_arc(branching, other, chosen=True)) & {"alternative", "goal"}


def test_alternative_for_an_unneeded_node(branching: Plan) -> None:
    arc = _unneeded_arc(branching)
    assert arc is not None
    assert "unneeded" in kinds(edit_arc(branching, arc, chosen=True))


def test_task_without_agent(frame: Plan) -> None:
    assert kinds(edit_task(frame, "align_cj", agent=None)) == {"unassigned"}


def test_unchosen_task_with_times(branching: Plan) -> None:
    arc = next(h for h in branching.hyperarcs if not h.chosen)
    broken = edit_task(branching, arc.tasks[0], agent=branching.agents[0].name, start=0.0,
                       end=1.0)
    assert kinds(broken) == {"unchosen-scheduled"}


def test_unknown_agent(frame: Plan) -> None:
    assert kinds(edit_task(frame, "align_cj", agent="ghost")) == {"unknown-agent"}


def test_agent_that_cannot_do_the_task(frame: Plan) -> None:
    assert "infinite-cost" in kinds(edit_task(frame, "align_cj", agent="cobot"))


def test_wrong_duration(frame: Plan) -> None:
    align = task(frame, "align_cj")
    assert kinds(edit_task(frame, "align_cj", end=align.end - 1.0)) == {"duration"}


def test_overlap(frame: Plan) -> None:
    broken = edit_task(frame, "feed_CJ", start=10.0, end=40.0)
    assert kinds(broken) == {"overlap"}


def test_stage_order(frame: Plan) -> None:
    screw = task(frame, "screw_cj")
    broken = edit_task(frame, "align_cj", start=screw.start + 5.0, end=screw.start + 20.0)
    assert "stage-order" in kinds(broken)


def test_children_first(frame: Plan) -> None:
    assert kinds(edit_task(frame, "align_cj", start=50.0, end=65.0)) == {"child-order"}


def test_together_same_start(frame: Plan) -> None:
    screw = task(frame, "screw_lp")
    broken = edit_task(frame, "screw_lp", start=screw.start + 5.0, end=screw.end + 5.0)
    assert kinds(broken) == {"together-start"}


def test_together_distinct_agents(frame: Plan) -> None:
    hold = task(frame, "hold_lp")
    broken = edit_task(frame, "hold_lp", agent="operator",
                       end=hold.start + hold.costs["operator"].duration)
    assert "together-agents" in kinds(broken)


def test_hyperarc_cost(frame: Plan) -> None:
    assert kinds(edit_arc(frame, "join_half", cost=1.0)) == {"hyperarc-cost"}


def test_objective_cost(frame: Plan) -> None:
    objective = frame.objective.model_copy(update={"cost": frame.objective.cost + 0.5})
    assert "objective-cost" in kinds(frame.model_copy(update={"objective": objective}))


def test_makespan(frame: Plan) -> None:
    objective = frame.objective.model_copy(update={"makespan": 1.0})
    assert "makespan" in kinds(frame.model_copy(update={"objective": objective}))


def test_structure(frame: Plan) -> None:
    broken = edit_arc(frame, "join_half", tasks=["align_cj"],
                      stages=[[["align_cj"]]])
    assert "structure" in kinds(broken)
