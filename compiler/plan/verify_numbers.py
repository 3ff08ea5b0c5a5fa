"""What must hold before any constraint of a plan is worth checking: every name once, the graph a
graph, every number a number (finite, not negative where that means nothing), every total its
weighted terms, the solver's settings ones a replan can use.
"""

from __future__ import annotations

import math

from compiler.base.defaults import MAX_SEED, MAX_WORKERS
from compiler.cost.table import AgentTaskCost
from compiler.cost.terms import TERMS
from compiler.plan.model import Plan
from compiler.plan.violation import Violation

COST_EPS = 1e-6
"""Relative tolerance of a total against its weighted terms (they are rounded floats)."""
TERM_NAMES = tuple(term.name for term in TERMS)
"""The terms of eq. (7) by their words: a cost's and the weights' fields (plan.md)."""


def duplicates(plan: Plan) -> list[Violation]:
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
                out.append(Violation("structure", f"{what} '{name}' is listed twice"))
            seen.add(name)
    for arc in plan.hyperarcs:
        if len(set(arc.tasks)) < len(arc.tasks):
            out.append(Violation("structure", f"'{arc.name}' lists a task twice"))
    return out


def graph(plan: Plan) -> list[Violation]:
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
                                     f"hyperarc '{name}'"))
            elif arc.makes != node.name:
                out.append(Violation("structure", f"node '{node.name}' lists '{name}', which "
                                     f"makes '{arc.makes}'"))
    if plan.nodes:
        for arc in plan.hyperarcs:
            maker = nodes.get(arc.makes)
            if maker is None or arc.name not in maker.hyperarcs:
                out.append(Violation("structure", f"'{arc.name}' makes '{arc.makes}', whose "
                                     "node does not list it"))
    for task in plan.tasks:
        for agent in task.costs:
            if agent not in agents:
                out.append(Violation("structure", f"task '{task.name}' has a cost for an "
                                     f"unknown agent '{agent}'"))
        for agent in sorted(agents - set(task.costs)):
            out.append(Violation("structure", f"task '{task.name}' has no cost for agent "
                                 f"'{agent}'"))
    cycle = _cycle(plan)
    if cycle:
        out.append(Violation("structure", "the hyperarcs make a cycle: " + " -> ".join(cycle)))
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


def numbers(plan: Plan) -> list[Violation]:
    """Every number a time, cost, count or share can be: finite, and not below its floor."""
    out: list[Violation] = []

    def check(subject: str, field: str, value: float | None, low: float | None = 0.0,
              high: float | None = None) -> None:
        why = _bad(value, low=low, high=high)
        if why:
            out.append(Violation("number", f"{subject}: {field} is {value!r}, {why}"))

    for task in plan.tasks:
        where = f"task '{task.name}'"
        check(where, "start", task.start)
        check(where, "end", task.end)
        for agent, entry in task.costs.items():
            at = f"{where}, cost for '{agent}'"
            for field in ("total", *TERM_NAMES, "duration"):
                check(at, field, getattr(entry, field))
            check(at, "V", entry.V, high=1.0)
            for k, step in enumerate(entry.steps, 1):
                on = f"{at}, step {k} ({step.skill})"
                for field in ("duration", "load", "force"):
                    check(on, field, getattr(step, field))
                check(on, "V", step.V, high=1.0)
                for joint, tau in step.tau.items():
                    check(on, f"tau[{joint}]", tau, low=None)
                if step.reach is not None:
                    check(on, "reach D", step.reach.D, high=1.0)
                    check(on, "reach N", step.reach.N, low=1)
                    check(on, "reach R", step.reach.R, high=step.reach.N)
                    for joint, q in step.reach.q.items():
                        check(on, f"q[{joint}]", q, low=None)
    for arc in plan.hyperarcs:
        check(f"hyperarc '{arc.name}'", "cost", arc.cost)
        check(f"hyperarc '{arc.name}'", "subtree_cost", arc.subtree_cost)
    for member in plan.agents:
        where = f"agent '{member.name}'"
        for value in member.capacity:
            check(where, "capacity", value, low=None)
            if math.isfinite(value) and value <= 0:
                out.append(Violation("number", f"{where}: capacity is {value!r}, not more "
                                     "than zero"))
        check(where, "recovery", member.recovery)
        for value in member.threshold:
            check(where, "threshold", value,
                  high=1.0 if member.threshold_unit == "%" else None)
        for field in TERM_NAMES:
            check(where, f"weights.{field}", getattr(member.weights, field))
    check("the objective", "cost", plan.objective.cost)
    check("the objective", "makespan", plan.objective.makespan)
    return out


def fatigue_model(plan: Plan) -> list[Violation]:
    """Each agent's `fatigue_joints` are its `capacity` and `threshold` resolved per joint, the
    model the costs, the run and the shift all read: a joint's capacity is one of the agent's
    capacities, its threshold in Nm one of its thresholds (a `%` threshold needs the URDF's
    effort limits, which `verify --spec` has). Without this a plan could say one capacity and
    carry another (x 10,000 passed, and the run showed V 0.0001 where the plan's model gave
    0.425)."""
    out: list[Violation] = []
    for member in plan.agents:
        where = f"agent '{member.name}'"
        for joint in member.fatigue_joints:
            if not _among(joint.capacity, member.capacity):
                out.append(Violation("fatigue-model", f"{where}: joint {joint.name}'s capacity "
                                     f"{joint.capacity:g} is none of the agent's capacity "
                                     f"{_listed(member.capacity)}"))
            if member.threshold_unit == "Nm" and not _among(joint.threshold, member.threshold):
                out.append(Violation("fatigue-model", f"{where}: joint {joint.name}'s threshold "
                                     f"{joint.threshold:g} Nm is none of the agent's threshold "
                                     f"{_listed(member.threshold)} Nm"))
            unknown = sorted(set(joint.arms) - set(member.tcp)) if member.tcp else []
            if unknown:
                out.append(Violation("fatigue-model", f"{where}: joint {joint.name} belongs to "
                                     f"the arm of {', '.join(unknown)}, not a tcp of the agent"))
    return out


def _among(value: float, values: list[float]) -> bool:
    return any(math.isclose(value, v, rel_tol=1e-9, abs_tol=1e-12) for v in values)


def _listed(values: list[float]) -> str:
    return ", ".join(f"{v:g}" for v in values[:8]) + (" ..." if len(values) > 8 else "")


def cost_terms(plan: Plan) -> list[Violation]:
    """A total is its weighted terms (plan.md: `complexity + dexterity + effort`); an infinite
    one (null) says why, and a finite one has every term."""
    return [Violation("cost-terms", f"task '{task.name}', cost for '{agent}': {problem}")
            for task in plan.tasks for agent, entry in task.costs.items()
            if (problem := _terms_problem(entry)) is not None]


def _terms_problem(entry: AgentTaskCost) -> str | None:
    """What is wrong with one cost's terms, in words (None: nothing)."""
    terms = [term.weighted(entry) for term in TERMS]
    if entry.total is None:
        return None if entry.reason else "infinite (null) without a reason"
    if any(t is None for t in terms):
        return f"a total of {entry.total:g} with an infinite (null) term"
    own = math.fsum(t for t in terms if t is not None)
    if not math.isfinite(own) or abs(own - entry.total) > COST_EPS * max(1.0, abs(own)):
        return (f"the total {entry.total:.6g} is not its weighted terms ({' + '.join(TERM_NAMES)}"
                f" = {own:.6g})")
    return None


def solver_settings(plan: Plan) -> list[Violation]:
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
