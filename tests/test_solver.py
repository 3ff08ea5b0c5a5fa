"""The solvers: CP-SAT against A* and the DP, the paper's example, infeasibility, pins, fatigue."""

from __future__ import annotations

import itertools
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bench.instances import (
    Instance,
    Params,
    generate,
    paper_frame,
    sized,
    spec_for,
    with_tasks,
)
from compiler.base.diagnostics import SpecError
from compiler.cost.table import AgentTaskCost, CostTable
from compiler.language.spec import Settings
from compiler.plan import build_plan
from compiler.plan.verify import verify_plan
from compiler.solve.api import solve
from compiler.solve.dp import run_dp
from compiler.solve.errors import NoFeasiblePlan, SearchLimit
from compiler.solve.problem import build_problem, min_cost_assignment
from compiler.solve.solution import Recost, Solution

ROOT = Path(__file__).resolve().parents[1]


def small_instances() -> st.SearchStrategy[Instance]:
    return st.builds(
        lambda seed, parts, agents, rotations, feeds, together, infeasible, stages: generate(
            Params(parts=parts, agents=agents, rotations=rotations, feed_alternatives=feeds,
                   together=together, infeasible=infeasible, max_stages=stages, seed=seed,
                   agent_types=None if seed % 2 else max(1, agents - 1))
        ),
        st.integers(0, 10**6), st.integers(2, 6), st.integers(2, 4), st.integers(0, 5),
        st.integers(0, 2), st.sampled_from([0.0, 0.3]), st.sampled_from([0.0, 0.2, 0.4]),
        st.integers(1, 3),
    )


def assert_valid(instance: Instance, solution: Solution) -> None:
    plan = build_plan(spec_for(instance), instance.graph, instance.costs, solution)
    assert verify_plan(plan) == []


@settings(max_examples=200, derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(small_instances())
def test_cpsat_astar_and_dp_agree_on_cost(instance: Instance) -> None:
    reference = solve(instance.graph, instance.costs, solver="astar")
    plain = solve(instance.graph, instance.costs, use_dp=False, time_limit=20)
    helped = solve(instance.graph, instance.costs, time_limit=20)
    assert plain.status == helped.status == "OPTIMAL"
    assert plain.cost == pytest.approx(reference.cost, abs=1e-6)
    assert helped.cost == pytest.approx(reference.cost, abs=1e-6)
    assert plain.makespan == pytest.approx(helped.makespan, abs=1e-6)
    for solution in (reference, plain, helped):
        assert_valid(instance, solution)


@settings(max_examples=40, derandomize=True, deadline=None)
@given(small_instances())
def test_other_objective_orders(instance: Instance) -> None:
    lexicographic = solve(instance.graph, instance.costs, time_limit=20)
    fastest = solve(instance.graph, instance.costs, objective=("makespan", "cost"), time_limit=20)
    cheapest = solve(instance.graph, instance.costs, objective=("cost",))
    assert fastest.makespan <= lexicographic.makespan + 1e-6
    assert fastest.cost >= lexicographic.cost - 1e-6
    assert cheapest.cost == pytest.approx(lexicographic.cost, abs=1e-9)
    assert cheapest.status == "OPTIMAL" and [lv.name for lv in cheapest.levels] == ["cost"]
    for solution in (fastest, cheapest):
        assert_valid(instance, solution)


def test_paper_table_ii() -> None:
    """Table II of the paper: the cobot picks and holds, the worker aligns and screws."""
    instance = paper_frame()
    solution = solve(instance.graph, instance.costs)
    agents = {t: a.agent for t, a in solution.assignment.items()}
    assert agents == {"feed_SP": "cobot", "feed_CJ": "cobot", "feed_LP": "cobot",
                      "align_cj": "operator", "screw_cj": "operator", "align_lp": "operator",
                      "hold_lp": "cobot", "screw_lp": "operator"}
    assert solution.cost == pytest.approx(9.055)
    assert solution.status == "OPTIMAL"
    hold, screw = solution.assignment["hold_lp"], solution.assignment["screw_lp"]
    assert hold.start == screw.start
    assert_valid(instance, solution)


@settings(max_examples=100, derandomize=True, deadline=None)
@given(st.lists(st.dictionaries(st.sampled_from("abcde"), st.integers(0, 20), min_size=0,
                                max_size=5), min_size=1, max_size=4))
def test_min_cost_assignment_matches_brute_force(rows: list[dict[str, int]]) -> None:
    agents = tuple("abcde")
    best = None
    for chosen in itertools.permutations(agents, len(rows)):
        if all(a in row for a, row in zip(chosen, rows, strict=True)):
            total = sum(row[a] for a, row in zip(chosen, rows, strict=True))
            best = total if best is None else min(best, total)
    found = min_cost_assignment(rows, agents)
    assert (found[0] if found else None) == best
    if found:
        assert len(set(found[1])) == len(rows)


def _block(instance: Instance, task: str, agents: tuple[str, ...] | None = None) -> Instance:
    costs = {t: dict(row) for t, row in instance.costs.costs.items()}
    for agent in agents or instance.agents:
        costs[task][agent] = AgentTaskCost.infinite(f"{agent} lacks the skill", 5.0)
    return Instance(instance.graph, CostTable(costs=costs), instance.agents, instance.params)


def test_task_no_agent_can_do_is_explained() -> None:
    instance = _block(paper_frame(), "align_cj", ("operator",))
    with pytest.raises(NoFeasiblePlan) as raised:
        solve(instance.graph, instance.costs)
    error = raised.value
    assert isinstance(error, SpecError)
    first = error.explanations[0]
    assert first.message == "no agent can do task 'align_cj'"
    assert first.span == instance.graph.tasks["align_cj"].span
    assert any("cobot: skill 'align'" in h for h in first.hints)
    assert any("operator: operator lacks the skill" in h for h in first.hints)


def test_together_group_short_of_agents_is_explained() -> None:
    instance = _block(paper_frame(), "hold_lp", ("cobot",))
    with pytest.raises(NoFeasiblePlan) as raised:
        solve(instance.graph, instance.costs)
    (diagnostic,) = raised.value.explanations
    assert "together group (hold_lp, screw_lp) needs 2 different agents" in diagnostic.message
    assert diagnostic.span == instance.graph.tasks["hold_lp"].span
    assert any("'hold_lp' can be done by: operator" in h for h in diagnostic.hints)


def test_blocked_or_node_is_explained() -> None:
    instance = next(
        i for i in (generate(Params(parts=5, agents=2, rotations=6, seed=s, infeasible=0.0))
                    for s in range(100))
        if i.graph.goal in i.graph.or_nodes()
    )
    goal = instance.graph.goal
    for arc in instance.graph.nodes[goal].hyperarcs:
        instance = _block(instance, instance.graph.hyperarcs[arc].tasks[0])
    with pytest.raises(NoFeasiblePlan) as raised:
        solve(instance.graph, instance.costs)
    explanations = raised.value.explanations
    assert sum(d.message.startswith("no agent can do task") for d in explanations) == len(
        instance.graph.nodes[goal].hyperarcs)
    (node,) = [d for d in explanations if d.message == f"no alternative can make '{goal}'"]
    assert node.span == instance.graph.nodes[goal].span
    assert all("is blocked: no agent can do task" in h for h in node.hints)


def _fingerprint(solution: Solution) -> str:
    return json.dumps(solution.model_dump(exclude={"wall_s"}), sort_keys=True)


def test_same_instance_same_plan() -> None:
    """An instance whose optimal plans are many (plain parallel CP-SAT returns several of them
    over a few runs): the reproducible pass returns one, always the same."""
    instance = sized(60, 6, seed=5, agent_types=6)
    runs = [solve(instance.graph, instance.costs, time_limit=20) for _ in range(3)]
    assert runs[0].reproducible and "reproducible pass" in runs[0].method
    assert len({_fingerprint(r) for r in runs}) == 1


def test_same_plan_across_processes() -> None:
    """String hashing differs between processes; the plan must not."""
    script = (
        "from bench.instances import sized; from compiler.solve.api import solve; import json;"
        "i = sized(60, 6, seed=5, agent_types=6); s = solve(i.graph, i.costs, time_limit=20);"
        "print(json.dumps(s.model_dump(exclude={'wall_s'}), sort_keys=True))"
    )
    outputs = []
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, env=env,
                              capture_output=True, text=True, check=True)
        outputs.append(done.stdout)
    assert outputs[0] == outputs[1]


def test_time_limit_returns_the_best_plan_and_says_so() -> None:
    instance = sized(200, 8, seed=1, agent_types=4)
    solution = solve(instance.graph, instance.costs, time_limit=1.0)
    assert solution.status == "FEASIBLE"
    cost, makespan = solution.levels
    assert cost.optimal and cost.gap == 0.0
    assert not makespan.optimal and makespan.bound is not None and makespan.gap is not None
    assert makespan.bound <= makespan.value and makespan.gap > 0
    assert not solution.reproducible
    assert_valid(instance, solution)


def test_replanning_keeps_pins_and_avoids_forbidden() -> None:
    instance = sized(40, 4, seed=2)
    before = solve(instance.graph, instance.costs)
    cut = before.makespan / 2
    pinned = {t: (a.agent, a.start, a.end) for t, a in before.assignment.items()
              if a.start < cut}
    rest = sorted((t for t, a in before.assignment.items() if a.start >= cut),
                  key=lambda t: before.assignment[t].start)
    rejected = next(t for t in rest if len(instance.costs.feasible_agents(t)) > 1)
    forbidden = {(rejected, before.assignment[rejected].agent)}
    after = solve(instance.graph, instance.costs, pinned=pinned, forbidden=forbidden,
                  release_time=cut)
    for task, (agent, start, end) in pinned.items():
        kept = after.assignment[task]
        assert (kept.agent, kept.start, kept.end, kept.pinned) == (agent, start, end, True)
    assert after.assignment[rejected].agent != before.assignment[rejected].agent
    for task, assignment in after.assignment.items():
        if task not in pinned:
            assert assignment.start >= cut - 1e-9
    assert_valid(instance, after)


def test_inconsistent_pins_are_refused() -> None:
    instance = paper_frame()
    with pytest.raises(ValueError, match="'align_cj', which comes first"):
        solve(instance.graph, instance.costs, pinned={"screw_cj": ("operator", 0.0, 30.0)})
    with pytest.raises(ValueError, match="partly pinned"):
        solve(instance.graph, instance.costs, pinned={"hold_lp": ("cobot", 0.0, 60.0)})


def _tiring(instance: Instance, calls: list[dict[str, list[str]]]) -> Recost:
    """Each earlier task of the same agent makes the next one 20% dearer (a task the agent does
    not do is priced as if appended to its sequence)."""

    def recost(timed: dict[str, list[tuple[str, float, float]]]) -> CostTable:
        sequence = {agent: [t for t, _, _ in rows] for agent, rows in timed.items()}
        calls.append(sequence)
        table: dict[str, dict[str, AgentTaskCost]] = {}
        for task, row in instance.costs.costs.items():
            table[task] = {}
            for agent, entry in row.items():
                done = sequence.get(agent, [])
                before = done.index(task) if task in done else len(done)
                if entry.total is None or before == 0:
                    table[task][agent] = entry
                    continue
                extra = entry.total * 0.2 * before
                table[task][agent] = entry.model_copy(update={
                    "total": entry.total + extra, "effort": (entry.effort or 0.0) + extra})
        return CostTable(costs=table)

    return recost


def test_accumulated_fatigue_iterates_to_consistent_costs() -> None:
    instance = generate(Params(parts=5, agents=3, rotations=3, seed=11))
    settings_like = Settings(fatigue="accumulated", time_limit=10.0)
    calls: list[dict[str, list[str]]] = []
    recost = _tiring(instance, calls)
    solution = solve(instance.graph, instance.costs, settings_like, recost=recost)
    assert solution.fatigue == "accumulated" and solution.iterations >= 2
    assert len(calls) >= 1
    final = recost(solution.timed_sequences())
    for task, assignment in solution.assignment.items():
        assert solution.costs.cost(task, assignment.agent) == pytest.approx(
            final.cost(task, assignment.agent))
    assert solution.cost == pytest.approx(
        math.fsum(final.cost(t, a.agent) for t, a in solution.assignment.items()))
    plan = build_plan(spec_for(instance), instance.graph, instance.costs, solution)
    assert verify_plan(plan) == []
    with pytest.raises(ValueError, match="recost"):
        solve(instance.graph, instance.costs, settings_like)


def test_dp_bounds_every_alternative() -> None:
    instance = generate(Params(parts=6, agents=3, rotations=5, feed_alternatives=2, seed=5))
    problem = build_problem(instance.graph, instance.costs)
    dp = run_dp(problem)
    solution = solve(instance.graph, instance.costs)
    for node in instance.graph.or_nodes():
        costs = [solution.subtree_cost[a] for a in instance.graph.nodes[node].hyperarcs]
        finite = [c for c in costs if c is not None]
        assert dp.node_cost[node] == pytest.approx(min(finite))


def test_pins_off_the_tick_grid_back_to_back() -> None:
    """History rarely falls on ticks: two pinned tasks sharing a rounded tick are still a plan."""
    instance = paper_frame()
    pinned = {"feed_SP": ("cobot", 0.0, 30.004), "feed_CJ": ("cobot", 30.004, 60.0077)}
    solution = solve(instance.graph, instance.costs, pinned=pinned, release_time=61.2)
    assert solution.status == "OPTIMAL"
    assert solution.assignment["feed_CJ"].end == 60.0077
    assert solution.assignment["align_cj"].start >= 61.2
    assert_valid(instance, solution)


def test_astar_gives_up_with_a_clear_error() -> None:
    instance = with_tasks(40, 4, seed=1, max_stages=1, together=0.0, parallel=0.0, in_place=0.0)
    with pytest.raises(SearchLimit, match="use solver cpsat"):
        solve(instance.graph, instance.costs, solver="astar", time_limit=0.01)


def test_makespan_first_on_an_instance_whose_cost_optimum_is_slow() -> None:
    """Regression (found by hypothesis): with makespan first, the horizon taken from the DP's
    cost-optimal plan made CP-SAT prove the model infeasible, though a faster plan exists."""
    instance = generate(Params(parts=2, agents=2, rotations=5, feed_alternatives=0, together=0.0,
                               infeasible=0.2, max_stages=1, seed=3, agent_types=None))
    cheapest = solve(instance.graph, instance.costs, time_limit=20)
    fastest = solve(instance.graph, instance.costs, objective=("makespan", "cost"), time_limit=20)
    assert fastest.status == "OPTIMAL"
    assert fastest.makespan < cheapest.makespan
    assert fastest.cost >= cheapest.cost - 1e-6
    assert_valid(instance, fastest)


def _slow_cost_optimum() -> Instance:
    return generate(Params(parts=2, agents=2, rotations=5, feed_alternatives=0, together=0.0,
                           infeasible=0.2, max_stages=1, seed=3, agent_types=None))


def test_the_model_is_feasible_at_the_greedy_plans_makespan() -> None:
    """Root cause of the INFEASIBLE answer the solver used to retry and then hide: at a horizon
    of 13 ticks, the greedy plan's own makespan, CP-SAT (OR-Tools 9.15) proved the model
    infeasible. Fixing the variables to the greedy plan one group at a time found no wrong
    constraint; the reduction in tests/test_cpsat_bug.py is CP-SAT's bug (optional intervals with
    an end variable). Built as start + fixed size, the same model is feasible, and 12 ticks (less
    than the plan needs) is still proven infeasible."""
    from compiler.solve import cpsat
    from compiler.solve.objectives import ranked
    from compiler.solve.schedule import greedy_schedule, makespan_ticks
    from compiler.solve.scope import full_scope

    instance = _slow_cost_optimum()
    problem = build_problem(instance.graph, instance.costs)
    dp = run_dp(problem)
    scope = full_scope(problem)
    chosen = dp.tree(problem)
    fixed = {t: a for h in chosen for t, a in dp.own[h].agents.items()}
    greedy = greedy_schedule(problem, chosen, scope.candidates, fixed)
    span = makespan_ticks(problem, greedy)
    assert span == 13

    def status(horizon: int) -> str:
        model, _ = cpsat._model(problem, scope, horizon, ranked(("makespan", "cost")))
        solver = cpsat._solver(1, 7, 10.0)
        return str(solver.status_name(solver.solve(model.model)))

    assert status(span) == "OPTIMAL"
    assert status(span - 1) == "INFEASIBLE"
    fastest = solve(instance.graph, instance.costs, objective=("makespan", "cost"),
                    time_limit=20)
    assert fastest.status == "OPTIMAL" and fastest.method.startswith("dp+cpsat")
    assert fastest.makespan == pytest.approx(span * problem.tick)


def test_a_greedy_plan_says_it_is_one() -> None:
    """Regression: when CP-SAT gave no plan, the greedy list schedule came back as FEASIBLE
    with nothing to tell it apart. Now its status is HEURISTIC, and the plan and the CLI say
    why. The search is cut short by CP-SAT's deterministic work limit (0: stop before the
    first solution), so the test does not depend on how busy the machine is."""
    from compiler.report.tables import solver_summary

    instance = sized(200, 8, seed=1, agent_types=4)
    solution = solve(instance.graph, instance.costs, time_limit=30.0, work_limit=0.0)
    assert solution.status == "HEURISTIC" and solution.method == "dp+list-schedule"
    assert not solution.reproducible
    (note,) = solution.notes
    assert "no plan within the time limit" in note and "work limit 0" in note
    assert "list schedule" in note
    plan = build_plan(spec_for(instance), instance.graph, instance.costs, solution)
    assert verify_plan(plan) == []
    assert plan.solver.status == "HEURISTIC" and plan.solver.notes == [note]
    shown = solver_summary(plan)
    assert "HEURISTIC" in shown[0] and shown[1] == f"  why: {note}"


def test_an_optimal_plan_that_is_not_reproducible_says_why(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from compiler.solve import cpsat

    instance = sized(60, 6, seed=5, agent_types=6)
    monkeypatch.setattr(cpsat, "REPRODUCE_PASSES", ())
    solution = solve(instance.graph, instance.costs, time_limit=20)
    assert solution.status == "OPTIMAL" and not solution.reproducible
    assert any("reproducible pass found no plan" in n for n in solution.notes)


def test_the_reproducible_pass_finds_the_job_shops_optimum() -> None:
    """Regression (Brandimarte's MK08, bench/brandimarte.py): the first pass proved the optimum,
    then the reproducible pass, led astray by the greedy plan's hint, used every second left
    and failed (`reproducible: false` at the time limit). Its searches now alternate with and
    without the hint, each stopped by deterministic work, and the pass has a bounded share."""
    from bench.brandimarte import MK08_OPTIMUM, fjsp_instance

    instance = fjsp_instance()
    solution = solve(instance.graph, instance.costs, time_limit=60)
    assert solution.status == "OPTIMAL"
    assert solution.makespan == MK08_OPTIMUM + 1  # the job shop's optimum, then the 1 s join
    assert solution.reproducible and "reproducible pass" in solution.method
    assert solution.notes == []
