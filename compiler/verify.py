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
graph is the spec's. `compiler.verify_costs` recomputes them from the spec (`verify --spec`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from compiler.plan import Plan, PlanTask

TIME_EPS = 1e-6
"""s: times are compared to this tolerance (float sums of durations)."""


@dataclass(frozen=True)
class Violation:
    kind: str
    """structure, number, cost-terms, solver, goal, alternative, unneeded, unassigned,
    unchosen-scheduled, unknown-agent, infinite-cost, duration, overlap, pinned, stage-order,
    child-order, together-start, together-agents, hyperarc-cost, objective-cost,
    objective-makespan, makespan; and from compiler/verify_physics.py physics-model,
    configuration, torque, fatigue, cost-terms"""
    message: str
    subjects: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"{self.kind}: {self.message}"


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b))


def verify_plan(plan: Plan) -> list[Violation]:
    """Every violated constraint of the plan; an empty list means the plan is valid."""
    found: list[Violation] = []
    tasks = {t.name: t for t in plan.tasks}
    agents = {a.name for a in plan.agents}
    found.extend(_duplicates(plan))
    found.extend(_structure(plan, tasks))
    found.extend(_graph(plan))
    if any(v.kind == "structure" for v in found):
        return found
    found.extend(_numbers(plan))
    found.extend(_cost_terms(plan))
    found.extend(_solver(plan))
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
    module, which loads the agents' models only for a plan that carries what they need."""
    if plan.physics is None:
        return []
    from compiler.verify_physics import physics_violations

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
                                 "tasks", (arc.name,)))
        for task in arc.tasks:
            if task not in tasks:
                out.append(Violation("structure", f"'{arc.name}' lists an unknown task '{task}'",
                                     (arc.name, task)))
            elif tasks[task].hyperarc != arc.name:
                out.append(Violation("structure", f"task '{task}' says it belongs to "
                                     f"'{tasks[task].hyperarc}', not '{arc.name}'", (task,)))
            if task in owner:
                out.append(Violation("structure", f"task '{task}' is in two hyperarcs", (task,)))
            owner[task] = arc.name
        for child in arc.from_:
            if child not in nodes:
                out.append(Violation("structure", f"'{arc.name}' uses an unknown node "
                                     f"'{child}'", (arc.name, child)))
    for task in tasks:
        if task not in owner:
            out.append(Violation("structure", f"task '{task}' is in no hyperarc", (task,)))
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
                                 f"alternatives: {', '.join(picked) or 'none'}", (node,)))
        for name in picked:
            stack.extend(chosen[name].from_)
    for arc in chosen.values():
        if arc.makes not in needed:
            out.append(Violation("unneeded", f"'{arc.name}' is chosen but the plan does not need "
                                 f"'{arc.makes}'", (arc.name,)))
    return out


def _assignments(plan: Plan, agents: set[str]) -> list[Violation]:
    out: list[Violation] = []
    chosen = {h.name for h in plan.hyperarcs if h.chosen}
    for task in plan.tasks:
        timed = (task.agent, task.start, task.end)
        if task.hyperarc not in chosen:
            if any(v is not None for v in timed):
                out.append(Violation("unchosen-scheduled", f"task '{task.name}' of a hyperarc "
                                     "not chosen has an agent or times", (task.name,)))
            continue
        if any(v is None for v in timed):
            out.append(Violation("unassigned", f"task '{task.name}' of a chosen hyperarc lacks an "
                                 "agent, a start or an end", (task.name,)))
            continue
        if task.agent not in agents:
            out.append(Violation("unknown-agent", f"task '{task.name}' goes to an unknown agent "
                                 f"'{task.agent}'", (task.name,)))
            continue
        entry = task.costs.get(task.agent or "")
        if entry is None or entry.total is None:
            reason = entry.reason if entry is not None else "no cost for this agent"
            out.append(Violation("infinite-cost", f"task '{task.name}' goes to '{task.agent}', "
                                 f"who cannot do it ({reason})", (task.name,)))
    return out


def _durations(timed: list[PlanTask]) -> list[Violation]:
    out: list[Violation] = []
    for task in timed:
        assert task.start is not None and task.end is not None and task.agent is not None
        if task.end < task.start - TIME_EPS:
            what = "pinned task" if task.pinned else "task"
            out.append(Violation("duration", f"{what} '{task.name}' ends at {task.end:g} s, "
                                 f"before it starts at {task.start:g} s", (task.name,)))
            continue
        if task.pinned:
            continue
        entry = task.costs.get(task.agent)
        if entry is None:
            continue
        if abs((task.end - task.start) - entry.duration) > TIME_EPS:
            out.append(Violation("duration", f"task '{task.name}' lasts "
                                 f"{task.end - task.start:g} s on '{task.agent}', who needs "
                                 f"{entry.duration:g} s", (task.name,)))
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
                                     f"'{task.name}' at once", (latest.name, task.name)))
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
                                 "and comes first", (task.name, first.name)))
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
                                 f"'{then.name}' starts at {then.start:g} s ({why})",
                                 (first.name, then.name)))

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
                                     "does not start at one time", tuple(group)))
            names = [m.agent for m in members if m.agent is not None]
            if len(set(names)) < len(names):
                out.append(Violation("together-agents", f"the together group ({', '.join(group)})"
                                     " gives one agent two of its tasks", tuple(group)))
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
                                     f"its tasks cost {own:.6g}", (arc.name,)))
    if len(totals) == len(chosen_tasks):
        cost = math.fsum(totals[t.name] for t in chosen_tasks)
        if not _close(plan.objective.cost, cost):
            out.append(Violation("objective-cost", f"the plan says it costs "
                                 f"{plan.objective.cost:.6g}, its chosen tasks cost {cost:.6g}"))
    for level in plan.solver.levels:
        value = plan.objective.cost if level.name == "cost" else plan.objective.makespan
        if not _close(level.value, value):
            out.append(Violation("objective-" + level.name, f"the solver's {level.name} "
                                 f"{level.value:g} differs from the objective's {value:g}"))
    ends = [t.end for t in chosen_tasks if t.end is not None]
    if ends and abs(plan.objective.makespan - max(ends)) > TIME_EPS:
        out.append(Violation("makespan", f"the plan says its makespan is "
                             f"{plan.objective.makespan:g} s, its last task ends at "
                             f"{max(ends):g} s"))
    return out


# -- what must hold before any constraint is worth checking -------------------------------------


MAX_SEED = 2**31 - 1
"""CP-SAT's seed is 32 bits; a replan of the plan (rolecast run) passes the plan's seed on."""
MAX_WORKERS = 256
"""Threads a replan asks CP-SAT for; more is a typo or an attack, not a machine."""
COST_EPS = 1e-6
"""Relative tolerance of a total against its weighted terms (they are rounded floats)."""


def _duplicates(plan: Plan) -> list[Violation]:
    """Every name once: a second entry would be silently dropped by a dict, or run twice."""
    out: list[Violation] = []
    lists: list[tuple[str, list[str]]] = [
        ("task", [t.name for t in plan.tasks]),
        ("hyperarc", [h.name for h in plan.hyperarcs]),
        ("agent", [a.name for a in plan.agents]),
        ("node", [n.name for n in plan.nodes]),
    ]
    for what, names in lists:
        seen: set[str] = set()
        for name in names:
            if name in seen:
                out.append(Violation("structure", f"{what} '{name}' is listed twice", (name,)))
            seen.add(name)
    for arc in plan.hyperarcs:
        if len(set(arc.tasks)) < len(arc.tasks):
            out.append(Violation("structure", f"'{arc.name}' lists a task twice", (arc.name,)))
    return out


def _graph(plan: Plan) -> list[Violation]:
    """The nodes and hyperarcs describe one AND/OR graph, without a cycle."""
    out: list[Violation] = []
    arcs = {h.name: h for h in plan.hyperarcs}
    agents = {a.name for a in plan.agents}
    nodes = {n.name: n for n in plan.nodes}
    if plan.nodes and plan.goal not in nodes:
        out.append(Violation("structure", f"the goal '{plan.goal}' is not a node"))
    for node in plan.nodes:
        for name in node.hyperarcs:
            arc = arcs.get(name)
            if arc is None:
                out.append(Violation("structure", f"node '{node.name}' lists an unknown "
                                     f"hyperarc '{name}'", (node.name,)))
            elif arc.makes != node.name:
                out.append(Violation("structure", f"node '{node.name}' lists '{name}', which "
                                     f"makes '{arc.makes}'", (node.name, name)))
    if plan.nodes:
        for arc in plan.hyperarcs:
            maker = nodes.get(arc.makes)
            if maker is None or arc.name not in maker.hyperarcs:
                out.append(Violation("structure", f"'{arc.name}' makes '{arc.makes}', whose "
                                     "node does not list it", (arc.name,)))
    for task in plan.tasks:
        for agent in task.costs:
            if agent not in agents:
                out.append(Violation("structure", f"task '{task.name}' has a cost for an "
                                     f"unknown agent '{agent}'", (task.name,)))
        for agent in sorted(agents - set(task.costs)):
            out.append(Violation("structure", f"task '{task.name}' has no cost for agent "
                                 f"'{agent}'", (task.name,)))
    cycle = _cycle(plan)
    if cycle:
        out.append(Violation("structure", "the hyperarcs make a cycle: " + " -> ".join(cycle),
                             tuple(cycle)))
    return out


def _cycle(plan: Plan) -> list[str]:
    """A node that is needed, through the hyperarcs, to make itself (empty when none is)."""
    children: dict[str, list[str]] = {}
    for arc in plan.hyperarcs:
        children.setdefault(arc.makes, []).extend(arc.from_)
    state: dict[str, int] = {}
    for root in sorted(children):
        if state.get(root):
            continue
        path: list[str] = []
        stack: list[tuple[str, int]] = [(root, 0)]
        while stack:
            node, index = stack.pop()
            if index == 0:
                if state.get(node) == 1:
                    return path[path.index(node):] + [node]
                if state.get(node) == 2:
                    continue
                state[node] = 1
                path.append(node)
            below = children.get(node, [])
            if index < len(below):
                stack.append((node, index + 1))
                stack.append((below[index], 0))
            else:
                state[node] = 2
                path.pop()
    return []


def _bad(value: float | None, *, low: float | None = 0.0, high: float | None = None) -> str:
    """Why a number is not one the plan can hold ('' when it is fine)."""
    if value is None:
        return ""
    if not math.isfinite(value):
        return "not a finite number"
    if low is not None and value < low:
        return f"less than {low:g}"
    if high is not None and value > high:
        return f"more than {high:g}"
    return ""


def _numbers(plan: Plan) -> list[Violation]:
    """Every number a time, cost, count or share can be: finite, and not below its floor."""
    out: list[Violation] = []

    def check(subject: str, field: str, value: float | None, subjects: tuple[str, ...] = (),
              low: float | None = 0.0, high: float | None = None) -> None:
        why = _bad(value, low=low, high=high)
        if why:
            out.append(Violation("number", f"{subject}: {field} is {value!r}, {why}", subjects))

    for task in plan.tasks:
        where, names = f"task '{task.name}'", (task.name,)
        check(where, "start", task.start, names)
        check(where, "end", task.end, names)
        for agent, entry in task.costs.items():
            at = f"{where}, cost for '{agent}'"
            for field in ("total", "complexity", "dexterity", "effort", "duration"):
                check(at, field, getattr(entry, field), names)
            check(at, "V", entry.V, names, high=1.0)
            for k, step in enumerate(entry.steps, 1):
                on = f"{at}, step {k} ({step.skill})"
                for field in ("duration", "load", "force"):
                    check(on, field, getattr(step, field), names)
                check(on, "V", step.V, names, high=1.0)
                for joint, tau in step.tau.items():
                    check(on, f"tau[{joint}]", tau, names, low=None)
                if step.reach is not None:
                    check(on, "reach D", step.reach.D, names, high=1.0)
                    check(on, "reach N", step.reach.N, names, low=1)
                    check(on, "reach R", step.reach.R, names, high=step.reach.N)
                    for joint, q in step.reach.q.items():
                        check(on, f"q[{joint}]", q, names, low=None)
    for arc in plan.hyperarcs:
        check(f"hyperarc '{arc.name}'", "cost", arc.cost, (arc.name,))
        check(f"hyperarc '{arc.name}'", "subtree_cost", arc.subtree_cost, (arc.name,))
    for member in plan.agents:
        where, names = f"agent '{member.name}'", (member.name,)
        for value in member.capacity:
            check(where, "capacity", value, names, low=None)
            if math.isfinite(value) and value <= 0:
                out.append(Violation("number", f"{where}: capacity is {value!r}, not more "
                                     "than zero", names))
        check(where, "recovery", member.recovery, names)
        for value in member.threshold:
            check(where, "threshold", value, names,
                  high=1.0 if member.threshold_unit == "%" else None)
        for field in ("complexity", "dexterity", "effort"):
            check(where, f"weights.{field}", getattr(member.weights, field), names)
    check("the objective", "cost", plan.objective.cost)
    check("the objective", "makespan", plan.objective.makespan)
    return out


def _cost_terms(plan: Plan) -> list[Violation]:
    """A total is its weighted terms (plan.md: `complexity + dexterity + effort`); an infinite
    one (null) says why, and a finite one has every term."""
    out: list[Violation] = []
    for task in plan.tasks:
        for agent, entry in task.costs.items():
            at, names = f"task '{task.name}', cost for '{agent}'", (task.name,)
            terms = (entry.complexity, entry.dexterity, entry.effort)
            if entry.total is None:
                if not entry.reason:
                    out.append(Violation("cost-terms", f"{at}: infinite (null) without a "
                                         "reason", names))
                continue
            if any(t is None for t in terms):
                out.append(Violation("cost-terms", f"{at}: a total of {entry.total:g} with an "
                                     "infinite (null) term", names))
                continue
            own = math.fsum(t for t in terms if t is not None)
            if not math.isfinite(own) or abs(own - entry.total) > COST_EPS * max(1.0, abs(own)):
                out.append(Violation("cost-terms", f"{at}: the total {entry.total:.6g} is not "
                                     f"its weighted terms (complexity + dexterity + effort = "
                                     f"{own:.6g})", names))
    return out


def _solver(plan: Plan) -> list[Violation]:
    """The numbers a replan passes on to CP-SAT, and the rest of the solver's record."""
    out: list[Violation] = []
    solver = plan.solver
    if not 0 <= solver.seed <= MAX_SEED:
        out.append(Violation("number", f"the solver's seed {solver.seed} is not 0 to "
                             f"{MAX_SEED} (CP-SAT takes 32 bits)"))
    if not 1 <= solver.workers <= MAX_WORKERS:
        out.append(Violation("number", f"the solver's workers {solver.workers} is not 1 to "
                             f"{MAX_WORKERS}"))
    if solver.iterations < 0:
        out.append(Violation("number", f"the solver's iterations {solver.iterations} is "
                             "negative"))
    for field in ("wall_s", "bound", "gap"):
        why = _bad(getattr(solver, field), low=None if field == "bound" else 0.0)
        if why:
            out.append(Violation("number", f"the solver's {field} is {why}"))
    for field in ("time_resolution", "cost_resolution"):
        value = getattr(solver, field)
        if not (math.isfinite(value) and value > 0):
            out.append(Violation("number", f"the solver's {field} {value!r} is not more than "
                                 "zero"))
    for level in solver.levels:
        for field in ("value", "bound", "gap"):
            why = _bad(getattr(level, field), low=None)
            if why:
                out.append(Violation("number", f"the solver's {level.name} {field} is {why}"))
    return out
