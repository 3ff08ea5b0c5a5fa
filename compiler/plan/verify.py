"""An independent check of a plan: every constraint and the objective, without the solver.

It reads nothing but the plan (the plan carries its AND/OR graph, stages and cost table; see
plan.py), so it also checks plans written by another tool or edited by hand. It shares no code
with the solver on purpose: a bug in the model cannot hide behind the same bug here.

Pinned tasks (done or running when the plan was made) are history: their own durations and the
order among pinned tasks are not the plan's decisions and are not checked; every constraint
between a pinned task and one the plan placed is, and history itself must be possible: an agent
did one thing at a time, and every pinned task started before any task the plan placed.

Before any constraint, every number is checked to be one (finite, and not negative where a
negative one means nothing: a time, a cost, a duration), every name to be given once, each
cost's total to be its weighted terms, and the graph to be one (no cycle, nodes and hyperarcs
that agree); `rolecast run` runs only a plan that passes all of this.

What a plan-only check cannot know is what only the spec knows: whether a cost is the one the
spec and the models give (another agent's cost lowered, a pose's D raised) or whether the plan's
graph is the spec's. `compiler.plan.against_spec` recomputes them from the spec (`verify --spec`).
"""

from __future__ import annotations

import math

from compiler.plan.model import Plan, PlanTask
from compiler.plan.verify_numbers import (
    cost_terms,
    duplicates,
    fatigue_model,
    graph,
    numbers,
    solver_settings,
)
from compiler.plan.violation import Violation

TIME_EPS = 1e-6
"""s: times are compared to this tolerance (float sums of durations)."""


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b))


def verify_plan(plan: Plan) -> list[Violation]:
    """Every violated constraint of the plan; an empty list means the plan is valid."""
    found: list[Violation] = []
    tasks = {t.name: t for t in plan.tasks}
    agents = {a.name for a in plan.agents}
    found.extend(duplicates(plan))
    found.extend(_structure(plan, tasks))
    found.extend(graph(plan))
    if any(v.kind == "structure" for v in found):
        return found
    found.extend(numbers(plan))
    found.extend(cost_terms(plan))
    found.extend(fatigue_model(plan))
    found.extend(solver_settings(plan))
    if any(v.kind == "number" for v in found):
        return found
    found.extend(_choices(plan))
    chosen_tasks = [tasks[t] for h in plan.hyperarcs if h.chosen for t in h.tasks]
    found.extend(_assignments(plan, agents))
    timed = [t for t in chosen_tasks
             if t.agent in agents and t.start is not None and t.end is not None]
    found.extend(_durations(timed))
    found.extend(_overlaps(timed))
    found.extend(_history(timed))
    found.extend(_precedence(plan, tasks))
    found.extend(_together(plan, tasks))
    found.extend(_objective(plan, tasks, chosen_tasks))
    found.extend(_physics(plan))
    return found


def _physics(plan: Plan) -> list[Violation]:
    """The physical checks (configurations, torques, fatigue along the plan's times): their own
    module, which loads the agents' models only for a plan that carries them; what it cannot
    check is said by `verify_physics.physics_gaps`, never passed over in silence."""
    from compiler.plan.verify_physics import physics_violations

    return physics_violations(plan)


def _structure(plan: Plan, tasks: dict[str, PlanTask]) -> list[Violation]:
    out: list[Violation] = []
    owner: dict[str, str] = {}
    made = {h.makes for h in plan.hyperarcs}
    nodes = {n.name for n in plan.nodes} | made
    if plan.goal not in made:
        out.append(Violation("structure", f"no hyperarc makes the goal '{plan.goal}'"))
    for arc in plan.hyperarcs:
        staged = [t for stage in arc.stages for group in stage for t in group]
        if sorted(staged) != sorted(arc.tasks):
            out.append(Violation("structure", f"the stages of '{arc.name}' do not list its "
                                 "tasks"))
        for task in arc.tasks:
            if task not in tasks:
                out.append(Violation("structure", f"'{arc.name}' lists an unknown task '{task}'"))
            elif tasks[task].hyperarc != arc.name:
                out.append(Violation("structure", f"task '{task}' says it belongs to "
                                     f"'{tasks[task].hyperarc}', not '{arc.name}'"))
            if task in owner:
                out.append(Violation("structure", f"task '{task}' is in two hyperarcs"))
            owner[task] = arc.name
        for child in arc.from_:
            if child not in nodes:
                out.append(Violation("structure", f"'{arc.name}' uses an unknown node "
                                     f"'{child}'"))
    for task in tasks:
        if task not in owner:
            out.append(Violation("structure", f"task '{task}' is in no hyperarc"))
    return out


def _choices(plan: Plan) -> list[Violation]:
    """One alternative for each needed node, none for the others."""
    out: list[Violation] = []
    makers: dict[str, list[str]] = {}
    for arc in plan.hyperarcs:
        makers.setdefault(arc.makes, []).append(arc.name)
    chosen = {h.name: h for h in plan.hyperarcs if h.chosen}
    needed: set[str] = set()
    stack = [plan.goal]
    while stack:
        node = stack.pop()
        if node in needed:
            continue
        needed.add(node)
        picked = [a for a in makers.get(node, []) if a in chosen]
        if node in makers and len(picked) != 1:
            kind = "goal" if node == plan.goal else "alternative"
            out.append(Violation(kind, f"the needed node '{node}' has {len(picked)} chosen "
                                 f"alternatives: {', '.join(picked) or 'none'}"))
        for name in picked:
            stack.extend(chosen[name].from_)
    for arc in chosen.values():
        if arc.makes not in needed:
            out.append(Violation("unneeded", f"'{arc.name}' is chosen but the plan does not need "
                                 f"'{arc.makes}'"))
    return out


def _assignments(plan: Plan, agents: set[str]) -> list[Violation]:
    out: list[Violation] = []
    chosen = {h.name for h in plan.hyperarcs if h.chosen}
    for task in plan.tasks:
        timed = (task.agent, task.start, task.end)
        if task.hyperarc not in chosen:
            if any(v is not None for v in timed):
                out.append(Violation("unchosen-scheduled", f"task '{task.name}' of a hyperarc "
                                     "not chosen has an agent or times"))
            continue
        if any(v is None for v in timed):
            out.append(Violation("unassigned", f"task '{task.name}' of a chosen hyperarc lacks an "
                                 "agent, a start or an end"))
            continue
        if task.agent not in agents:
            out.append(Violation("unknown-agent", f"task '{task.name}' goes to an unknown agent "
                                 f"'{task.agent}'"))
            continue
        entry = task.costs.get(task.agent or "")
        if entry is None or entry.total is None:
            reason = entry.reason if entry is not None else "no cost for this agent"
            out.append(Violation("infinite-cost", f"task '{task.name}' goes to '{task.agent}', "
                                 f"who cannot do it ({reason})"))
    return out


def _durations(timed: list[PlanTask]) -> list[Violation]:
    out: list[Violation] = []
    for task in timed:
        assert task.start is not None and task.end is not None and task.agent is not None
        if task.end < task.start - TIME_EPS:
            what = "pinned task" if task.pinned else "task"
            out.append(Violation("duration", f"{what} '{task.name}' ends at {task.end:g} s, "
                                 f"before it starts at {task.start:g} s"))
            continue
        if task.pinned:
            continue
        entry = task.costs.get(task.agent)
        if entry is None:
            continue
        if abs((task.end - task.start) - entry.duration) > TIME_EPS:
            out.append(Violation("duration", f"task '{task.name}' lasts "
                                 f"{task.end - task.start:g} s on '{task.agent}', who needs "
                                 f"{entry.duration:g} s"))
    return out


def _overlaps(timed: list[PlanTask]) -> list[Violation]:
    out: list[Violation] = []
    by_agent: dict[str, list[PlanTask]] = {}
    for task in timed:
        by_agent.setdefault(task.agent or "", []).append(task)
    for agent, items in by_agent.items():
        items.sort(key=lambda t: (t.start or 0.0, t.end or 0.0))
        latest: PlanTask | None = None
        for task in items:
            assert task.start is not None and task.end is not None
            if task.end - task.start <= TIME_EPS:
                continue
            if (latest is not None and latest.end is not None
                    and task.start < latest.end - TIME_EPS):
                out.append(Violation("overlap", f"'{agent}' does '{latest.name}' and "
                                     f"'{task.name}' at once"))
            if latest is None or (latest.end or 0.0) < task.end:
                latest = task
    return out


def _history(timed: list[PlanTask]) -> list[Violation]:
    """Pinned work is what had happened when the plan was made: it all started before any task
    the plan placed (the solver starts nothing before the clock), so pinning a task in the
    middle of a schedule cannot free its duration."""
    pinned = [t for t in timed if t.pinned]
    placed = [t for t in timed if not t.pinned]
    if not pinned or not placed:
        return []
    first = min(placed, key=lambda t: (t.start or 0.0, t.name))
    out: list[Violation] = []
    for task in pinned:
        assert task.start is not None and first.start is not None
        if task.start > first.start + TIME_EPS:
            out.append(Violation("pinned", f"pinned task '{task.name}' starts at "
                                 f"{task.start:g} s, after '{first.name}', which the plan "
                                 f"placed, starts at {first.start:g} s: pinned work is history "
                                 "and comes first"))
    return out


def _precedence(plan: Plan, tasks: dict[str, PlanTask]) -> list[Violation]:
    out: list[Violation] = []
    chosen = {h.name: h for h in plan.hyperarcs if h.chosen}
    maker = {h.makes: h for h in chosen.values()}

    def before(first: PlanTask, then: PlanTask, kind: str, why: str) -> None:
        if first.end is None or then.start is None or (first.pinned and then.pinned):
            return
        if first.end > then.start + TIME_EPS:
            out.append(Violation(kind, f"'{first.name}' ends at {first.end:g} s, after "
                                 f"'{then.name}' starts at {then.start:g} s ({why})"))

    for arc in chosen.values():
        for earlier, later in zip(arc.stages, arc.stages[1:], strict=False):
            for a in (t for g in earlier for t in g):
                for b in (t for g in later for t in g):
                    before(tasks[a], tasks[b], "stage-order", f"stages of '{arc.name}'")
        if not arc.stages:
            continue
        first = [t for g in arc.stages[0] for t in g]
        for child in arc.from_:
            made_by = maker.get(child)
            if made_by is None or not made_by.stages:
                continue
            for a in (t for g in made_by.stages[-1] for t in g):
                for b in first:
                    before(tasks[a], tasks[b], "child-order",
                           f"'{child}' must be made before '{arc.name}' starts")
    return out


def _together(plan: Plan, tasks: dict[str, PlanTask]) -> list[Violation]:
    out: list[Violation] = []
    for arc in plan.hyperarcs:
        if not arc.chosen:
            continue
        for group in (g for stage in arc.stages for g in stage if len(g) > 1):
            members = [tasks[t] for t in group]
            if all(m.pinned for m in members):
                continue
            starts = [m.start for m in members if m.start is not None]
            if starts and max(starts) - min(starts) > TIME_EPS:
                out.append(Violation("together-start", f"the together group ({', '.join(group)}) "
                                     "does not start at one time"))
            names = [m.agent for m in members if m.agent is not None]
            if len(set(names)) < len(names):
                out.append(Violation("together-agents", f"the together group ({', '.join(group)})"
                                     " gives one agent two of its tasks"))
    return out


def _objective(plan: Plan, tasks: dict[str, PlanTask],
               chosen_tasks: list[PlanTask]) -> list[Violation]:
    out: list[Violation] = []
    totals: dict[str, float] = {}
    for task in chosen_tasks:
        entry = task.costs.get(task.agent or "")
        if entry is not None and entry.total is not None:
            totals[task.name] = entry.total
    for arc in plan.hyperarcs:
        if arc.chosen and all(t in totals for t in arc.tasks):
            own = math.fsum(totals[t] for t in arc.tasks)
            if arc.cost is None or not _close(arc.cost, own):
                out.append(Violation("hyperarc-cost", f"'{arc.name}' says it costs {arc.cost}, "
                                     f"its tasks cost {own:.6g}"))
    if len(totals) == len(chosen_tasks):
        cost = math.fsum(totals[t.name] for t in chosen_tasks)
        if not _close(plan.objective.cost, cost):
            out.append(Violation("objective-cost", f"the plan says it costs "
                                 f"{plan.objective.cost:.6g}, its chosen tasks cost {cost:.6g}"))
    for level in plan.solver.levels:
        # The plan's objective holds each objective's value under its name (plan.md), so the
        # verifier needs nothing of the solver's to read it.
        value = getattr(plan.objective, level.name)
        if not _close(level.value, value):
            out.append(Violation("objective-" + level.name, f"the solver's {level.name} "
                                 f"{level.value:g} differs from the objective's {value:g}"))
    ends = [t.end for t in chosen_tasks if t.end is not None]
    if ends and abs(plan.objective.makespan - max(ends)) > TIME_EPS:
        out.append(Violation("makespan", f"the plan says its makespan is "
                             f"{plan.objective.makespan:g} s, its last task ends at "
                             f"{max(ends):g} s"))
    return out

