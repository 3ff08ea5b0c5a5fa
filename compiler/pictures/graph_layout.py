"""Where the AND/OR graph's nodes and hyperarcs go on the page: parts below, the goal on top.

A node's level is one more than the highest level among the children of any hyperarc that
makes it (a part in place or a fed part is level 0), so every hyperarc points upwards. Parts go
left to right in the order a walk down from the goal meets them (chosen hyperarcs first), and a
node above sits over the middle of its children, so the edges of a tree do not cross. A
hyperarc is drawn as a junction just below the node it makes, with a line from each child into
it; alternatives of one node sit side by side.
"""

from __future__ import annotations

from dataclasses import dataclass

from compiler.plan import Plan

JUNCTION_DROP = 0.45
"""How far below its node a hyperarc's junction sits, in levels."""
MIN_GAP = 0.9
"""The least distance between two nodes of one level (a part's place is 1 wide)."""


@dataclass(frozen=True)
class GraphLayout:
    nodes: dict[str, tuple[float, float]]
    """node -> (x, y); y is its level."""
    junctions: dict[str, tuple[float, float]]
    """hyperarc -> where its children meet."""


def layout(plan: Plan) -> GraphLayout:
    arcs = {h.name: h for h in plan.hyperarcs}
    makers: dict[str, list[str]] = {n.name: list(n.hyperarcs) for n in plan.nodes}
    for arc in plan.hyperarcs:
        makers.setdefault(arc.makes, [])
        if arc.name not in makers[arc.makes]:
            makers[arc.makes].append(arc.name)
        for child in arc.from_:
            makers.setdefault(child, [])
    level: dict[str, int] = {}

    def depth(node: str, seen: frozenset[str] = frozenset()) -> int:
        if node in level:
            return level[node]
        if node in seen:  # a cycle cannot come out of the graph stage; stay finite anyway
            return 0
        children = [c for h in makers.get(node, []) for c in arcs[h].from_]
        value = 1 + max((depth(c, seen | {node}) for c in children), default=-1)
        level[node] = value
        return value

    for node in makers:
        depth(node)
    leaves: list[str] = []

    def visit(node: str, seen: frozenset[str] = frozenset()) -> None:
        if node in seen:
            return
        ordered = sorted(makers.get(node, []), key=lambda h: not arcs[h].chosen)
        for h in ordered:
            for child in arcs[h].from_:
                visit(child, seen | {node})
        if level[node] == 0 and node not in leaves:
            leaves.append(node)

    visit(plan.goal)
    leaves += [n for n in makers if level[n] == 0 and n not in leaves]
    x: dict[str, float] = {node: k + 0.5 for k, node in enumerate(leaves)}
    for lv in sorted({level[n] for n in makers} - {0}):
        names = [n for n in makers if level[n] == lv]
        for node in names:
            arcs_of = sorted(makers[node], key=lambda h: not arcs[h].chosen)
            kids = [x[c] for h in arcs_of[:1] for c in arcs[h].from_ if c in x]
            x[node] = sum(kids) / len(kids) if kids else 0.5
        previous = None
        for node in sorted(names, key=lambda n: x[n]):
            if previous is not None and x[node] < previous + MIN_GAP:
                x[node] = previous + MIN_GAP
            previous = x[node]
    junctions: dict[str, tuple[float, float]] = {}
    for node, hyperarcs in makers.items():
        count = len(hyperarcs)
        for k, name in enumerate(hyperarcs):
            offset = (k - (count - 1) / 2) * 0.35
            junctions[name] = (x[node] + offset, level[node] - JUNCTION_DROP)
    return GraphLayout({n: (x[n], float(level[n])) for n in makers}, junctions)
