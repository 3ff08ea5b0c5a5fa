"""Which tasks of a plan end on a worker's gesture, and whose.

The rule is execution's (compiler.execute.Session): a human's task ends on that worker's
gesture; a robot's task ends on a worker's gesture at a hand-over, when it is in a `together`
group with a human's task (it holds while the worker works) or when a task that directly follows
it is a human's (it releases the part to the worker). Execution applies the rule to its own
view of a plan; this module applies it to the plan model, and a test holds the two to the same
answer on every example, so the report's Gantt chart marks exactly the waits a run will have.
"""

from __future__ import annotations

from compiler.plan import Plan


def _predecessors(plan: Plan) -> tuple[dict[str, list[str]], dict[str, tuple[str, ...]]]:
    """(task -> the tasks that end right before it, task -> its together group), over the
    chosen hyperarcs: inside a hyperarc the previous stage; a hyperarc's first stage follows
    the last stage of the chosen hyperarc of each of its children."""
    chosen = [h for h in plan.hyperarcs if h.chosen]
    maker = {h.makes: h for h in chosen}
    before: dict[str, list[str]] = {}
    groups: dict[str, tuple[str, ...]] = {}
    for arc in chosen:
        previous: list[str] = []
        for child in arc.from_:
            made = maker.get(child)
            if made is not None and made.stages:
                previous.extend(t for group in made.stages[-1] for t in group)
        for stage in arc.stages:
            for group in stage:
                for task in group:
                    before[task] = list(dict.fromkeys(previous))
                    groups[task] = tuple(group)
            previous = [t for group in stage for t in group]
    return before, groups


def gesture_waits(plan: Plan) -> dict[str, str | None]:
    """For every assigned task, the worker whose gesture ends it (None: it ends by itself)."""
    kinds = {a.name: a.kind for a in plan.agents}
    agent_of = {t.name: t.agent for t in plan.tasks if t.agent is not None}
    before, groups = _predecessors(plan)
    after: dict[str, list[str]] = {t: [] for t in agent_of}
    for task, previous in before.items():
        for p in previous:
            after.setdefault(p, []).append(task)
    out: dict[str, str | None] = {}
    for task, agent in agent_of.items():
        if kinds.get(agent) == "human":
            out[task] = agent
            continue
        out[task] = None
        peers = [p for p in groups.get(task, ()) if p != task] + after.get(task, [])
        for peer in peers:
            other = agent_of.get(peer)
            if other is not None and kinds.get(other) == "human":
                out[task] = other
                break
    return out
