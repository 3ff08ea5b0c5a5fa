"""A change of route between two cycles: a node of the AND/OR graph made by another hyperarc.

A task that keeps its name from one cycle to the next and changes agent is a move
(compiler.shift.simulate). When the solver picks another alternative for a node, the old
alternative's tasks leave the plan and the new one's come in under other names: no task moved,
yet the work did, often to another agent (a press-in done by the worker at one fixture becomes
the cobot's at another). Such a change is reported at the highest node whose hyperarc changed,
with every task that left the plan under it and every task that came in, and their costs from
this cycle's fatigue: the old ones had the previous plan been kept, the new ones in the new plan.
"""

from __future__ import annotations

import math

from compiler.andor.graph import AndOrGraph
from compiler.shift.cycle import Outcome
from compiler.shift.model import ShiftRoute


def route_changes(graph: AndOrGraph, kept: Outcome, new: Outcome) -> list[ShiftRoute]:
    """Every highest node made by another hyperarc in `new` than in `kept` (the previous plan
    carried from this cycle's state), parents before children, in the graph's order."""
    old_maker = _makers(graph, kept.solution.chosen)
    new_maker = _makers(graph, new.solution.chosen)
    old_tasks, new_tasks = set(kept.solution.assignment), set(new.solution.assignment)
    covered: set[str] = set()
    routes: list[ShiftRoute] = []
    for node in reversed(graph.topological_nodes()):  # the goal first
        was, now = old_maker.get(node), new_maker.get(node)
        if node in covered or was is None or now is None or was == now:
            continue
        covered |= _below(graph, old_maker, node) | _below(graph, new_maker, node)
        left = [t for t in _tasks(graph, old_maker, node) if t not in new_tasks]
        came = [t for t in _tasks(graph, new_maker, node) if t not in old_tasks]
        kept_cost = _sum([kept.cost_of(t).total for t in left])
        new_cost = _sum([new.cost_of(t).total for t in came])
        old_on = {t: kept.solution.assignment[t].agent for t in left}
        new_on = {t: new.solution.assignment[t].agent for t in came}
        routes.append(ShiftRoute.model_validate({
            "node": node, "from": was, "to": now, "kept_tasks": old_on, "new_tasks": new_on,
            "kept_cost": kept_cost, "new_cost": new_cost,
            "why": _why(node, was, now, old_on, new_on, kept_cost, new_cost)}))
    return routes


def _makers(graph: AndOrGraph, chosen: list[str]) -> dict[str, str]:
    """node -> the chosen hyperarc that makes it."""
    return {graph.hyperarcs[h].makes: h for h in chosen}


def _below(graph: AndOrGraph, maker: dict[str, str], node: str) -> set[str]:
    """The node and every node under it along the chosen hyperarcs."""
    out, todo = set(), [node]
    while todo:
        at = todo.pop()
        out.add(at)
        if at in maker:
            todo.extend(graph.hyperarcs[maker[at]].children)
    return out


def _tasks(graph: AndOrGraph, maker: dict[str, str], node: str) -> list[str]:
    """The tasks of the chosen hyperarcs under `node` (its own first), in the graph's order."""
    out: list[str] = []
    todo = [node]
    while todo:
        at = todo.pop(0)
        if at in maker:
            arc = graph.hyperarcs[maker[at]]
            out.extend(arc.tasks)
            todo.extend(arc.children)
    return out


def _sum(costs: list[float | None]) -> float | None:
    if any(c is None for c in costs):
        return None
    return math.fsum(c for c in costs if c is not None)


def _cost(value: float | None) -> str:
    return "∞" if value is None else f"{value:.3f}"


def _on(tasks: dict[str, str]) -> str:
    return ", ".join(f"{t} on {a}" for t, a in tasks.items()) or "no task of its own"


def _why(node: str, was: str, now: str, old_on: dict[str, str], new_on: dict[str, str],
         kept: float | None, new: float | None) -> str:
    """The route change in words: which alternative replaced which, and the cost difference."""
    words = (f"{node} is made by {now} ({_on(new_on)}) instead of {was} ({_on(old_on)}): "
             f"kept, {was} would cost {_cost(kept)} from this cycle's fatigue; {now} costs "
             f"{_cost(new)}")
    if kept is not None and new is not None:
        words += f" ({new - kept:+.3f})"
        if new > kept:
            words += ("; dearer on its own, but the cycle is cheaper: the rest it gives its "
                      "old agents lowers the cost of their other tasks")
    return words
