"""The cost optimum as a bottom-up dynamic programme over the AND/OR graph.

With independent fatigue a task's cost does not depend on what else its agent does, and the
children of a join share no parts, so a chosen plan is a tree and its cost adds up node by node:

    cost(node)      = 0 for a part already in place, else min over its alternatives of
    cost(hyperarc)  = own(hyperarc) + sum of cost(child)
    own(hyperarc)   = sum over its groups of the cheapest assignment of distinct agents

A plan has the optimal cost exactly when every needed node takes an alternative that attains its
minimum and every group an assignment of least cost. That is what lets CP-SAT keep only the
*tight* hyperarcs and agents when cost comes first, and leaves it nothing to do but the schedule.
The same pass explains infeasibility: the tasks no agent can do, the groups that lack agents, the
OR nodes whose every alternative is blocked.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from compiler.base.diagnostics import Diagnostic
from compiler.solve.problem import Problem, min_cost_assignment


@dataclass
class HyperarcCost:
    """The hyperarc's own tasks at their cheapest: integer steps, true cost, the agents used."""

    steps: int | None
    cost: float | None
    agents: dict[str, str]
    blocked: list[Diagnostic] = field(default_factory=list)


@dataclass
class DPResult:
    own: dict[str, HyperarcCost]
    node_steps: dict[str, int | None]
    arc_steps: dict[str, int | None]
    """own + children: the cost of the cheapest sub-plan that uses this hyperarc (None: blocked)."""
    node_cost: dict[str, float | None]
    """True (unscaled) cost of the sub-plan the DP picks for each node."""
    arc_cost: dict[str, float | None]
    best: dict[str, str]
    """node -> its first alternative of least cost."""
    allowed: dict[str, list[str]]
    """node -> alternatives compatible with the pinned work."""
    goal: str

    @property
    def feasible(self) -> bool:
        return self.node_steps[self.goal] is not None

    @property
    def optimum(self) -> int:
        steps = self.node_steps[self.goal]
        assert steps is not None
        return steps

    def tree(self, problem: Problem) -> list[str]:
        """The hyperarcs of the DP's own optimal plan, goal first."""
        chosen: list[str] = []
        stack = [self.goal]
        while stack:
            node = stack.pop()
            if not problem.graph.nodes[node].hyperarcs:
                continue
            arc = self.best[node]
            chosen.append(arc)
            stack.extend(reversed(problem.graph.hyperarcs[arc].children))
        return chosen

    def tight_hyperarcs(self, problem: Problem) -> list[str]:
        """Every hyperarc that some plan of optimal cost chooses, goal side first."""
        graph = problem.graph
        reachable = {self.goal}
        tight: list[str] = []
        for node in reversed(graph.topological_nodes()):
            if node not in reachable:
                continue
            for arc in self.allowed[node]:
                if self.arc_steps[arc] is not None and self.arc_steps[arc] == self.node_steps[node]:
                    tight.append(arc)
                    reachable.update(graph.hyperarcs[arc].children)
        return tight


def hyperarc_cost(problem: Problem, arc_name: str) -> HyperarcCost:
    arc = problem.graph.hyperarcs[arc_name]
    steps, cost, agents = 0, 0.0, {}
    blocked: list[Diagnostic] = []
    for stage in arc.stages:
        for group in stage:
            rows = [{a: o.steps for a, o in problem.options[t].items()} for t in group]
            found = min_cost_assignment(rows, problem.agents)
            if found is None:
                blocked.append(_explain_group(problem, group))
                continue
            steps += found[0]
            for task, agent in zip(group, found[1], strict=True):
                agents[task] = agent
                cost += problem.options[task][agent].cost
    if blocked:
        return HyperarcCost(None, None, {}, blocked)
    return HyperarcCost(steps, cost, agents)


def tight_agents(problem: Problem, group: tuple[str, ...]) -> dict[str, list[str]]:
    """The agents each task of a group has in some least-cost assignment of the group."""
    rows = [{a: o.steps for a, o in problem.options[t].items()} for t in group]
    if len(group) == 1:
        row = rows[0]
        least = min(row.values())
        return {group[0]: [a for a in problem.agents if row.get(a) == least]}
    best = min_cost_assignment(rows, problem.agents)
    assert best is not None
    result: dict[str, list[str]] = {}
    for i, task in enumerate(group):
        result[task] = []
        for agent in problem.agents:
            if agent not in rows[i]:
                continue
            rest = [{a: c for a, c in row.items() if a != agent}
                    for j, row in enumerate(rows) if j != i]
            others = tuple(a for a in problem.agents if a != agent)
            found = min_cost_assignment(rest, others)
            if found is not None and rows[i][agent] + found[0] == best[0]:
                result[task].append(agent)
    return result


def run_dp(problem: Problem) -> DPResult:
    graph = problem.graph
    own = {name: hyperarc_cost(problem, name) for name in graph.hyperarcs}
    forced_nodes = {graph.hyperarcs[h].makes for h in problem.forced}
    node_steps: dict[str, int | None] = {}
    node_cost: dict[str, float | None] = {}
    arc_steps: dict[str, int | None] = {}
    arc_cost: dict[str, float | None] = {}
    best: dict[str, str] = {}
    allowed: dict[str, list[str]] = {}
    for name in graph.topological_nodes():
        node = graph.nodes[name]
        if not node.hyperarcs:
            node_steps[name], node_cost[name] = 0, 0.0
            allowed[name] = []
            continue
        allowed[name] = _compatible(problem, name, forced_nodes)
        for arc_name in node.hyperarcs:
            arc = graph.hyperarcs[arc_name]
            parts = [own[arc_name].steps] + [node_steps[c] for c in arc.children]
            if arc_name not in allowed[name] or any(p is None for p in parts):
                arc_steps[arc_name] = arc_cost[arc_name] = None
                continue
            arc_steps[arc_name] = sum(p for p in parts if p is not None)
            reals = [own[arc_name].cost] + [node_cost[c] for c in arc.children]
            arc_cost[arc_name] = sum(r for r in reals if r is not None)
        candidates = [a for a in allowed[name] if arc_steps[a] is not None]
        if not candidates:
            node_steps[name] = node_cost[name] = None
            continue
        choice = min(candidates, key=lambda a: arc_steps[a] or 0)
        best[name] = choice
        node_steps[name], node_cost[name] = arc_steps[choice], arc_cost[choice]
    return DPResult(own, node_steps, arc_steps, node_cost, arc_cost, best, allowed, graph.goal)


def _compatible(problem: Problem, node: str, forced_nodes: set[str]) -> list[str]:
    """Alternatives of `node` that keep every pinned sub-assembly inside it in the plan."""
    graph = problem.graph
    alternatives = graph.nodes[node].hyperarcs
    pinned_here = [a for a in alternatives if a in problem.forced]
    if pinned_here:
        return pinned_here
    parts = graph.nodes[node].parts
    inside = [f for f in forced_nodes if f != node and graph.nodes[f].parts <= parts]
    keep = []
    for arc_name in alternatives:
        children = graph.hyperarcs[arc_name].children
        if all(any(f == c or graph.nodes[f].parts < graph.nodes[c].parts for c in children)
               for f in inside):
            keep.append(arc_name)
    return keep


def _explain_group(problem: Problem, group: tuple[str, ...]) -> Diagnostic:
    graph, costs = problem.graph, problem.costs
    if len(group) == 1:
        task = group[0]
        hints = []
        for agent in problem.agents:
            entry = costs.costs[task].get(agent)
            if (task, agent) in problem.forbidden:
                hints.append(f"{agent}: excluded for this task (rejected or forbidden)")
            elif entry is None:
                hints.append(f"{agent}: no cost was computed")
            elif entry.total is None:
                hints.append(f"{agent}: {entry.reason or 'infinite cost'}")
            elif task in problem.pinned:
                hints.append(f"{agent}: the task is pinned to {problem.pinned[task][0]}")
        return Diagnostic(graph.tasks[task].span, f"no agent can do task '{task}'", tuple(hints))
    able = sorted({a for t in group for a in problem.options[t]}, key=problem.agents.index)
    able_by_task = tuple(
        f"'{t}' can be done by: " + (", ".join(problem.options[t]) or "no agent") for t in group
    )
    message = (
        f"the together group ({', '.join(group)}) needs {len(group)} different agents at once, "
        f"but no assignment of distinct agents exists ({len(able)} of {len(problem.agents)} "
        "agents can do any of its tasks)"
    )
    return Diagnostic(graph.tasks[group[0]].span, message, able_by_task)


def explain(problem: Problem, dp: DPResult) -> list[Diagnostic]:
    """Why the goal cannot be made: root causes first, then the OR nodes they block."""
    graph = problem.graph
    found: dict[tuple[object, ...], Diagnostic] = {}
    visited: set[str] = set()

    def visit(node: str) -> None:
        if node in visited or dp.node_steps[node] is not None:
            return
        visited.add(node)
        hints: list[str] = []
        for arc_name in graph.nodes[node].hyperarcs:
            arc = graph.hyperarcs[arc_name]
            if arc_name not in dp.allowed[node]:
                hints.append(f"'{arc_name}' would discard work that is already done")
                continue
            reasons: list[str] = []
            for diagnostic in dp.own[arc_name].blocked:
                found.setdefault((diagnostic.span, diagnostic.message), diagnostic)
                reasons.append(diagnostic.message)
            for child in arc.children:
                if dp.node_steps[child] is None:
                    visit(child)
                    reasons.append(f"'{child}' cannot be made")
            hints.append(f"'{arc_name}' is blocked: " + "; ".join(reasons))
        if len(graph.nodes[node].hyperarcs) > 1 or not found:
            message = f"no alternative can make '{node}'"
            found.setdefault((node, message), Diagnostic(graph.nodes[node].span, message,
                                                          tuple(hints)))

    visit(dp.goal)
    return list(found.values())
