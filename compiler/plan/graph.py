"""What a plan carries besides its answer: its whole AND/OR graph and its cost table, as the
solver reads them, so that a run can replan from the plan file alone (no spec, no cost stage).

`graph_of` is the one function that turns a Plan back into an AndOrGraph: the solver reads only
names, structure and spans from a graph, and a plan has them all (a task's span is where its
source says it was written).
"""

from __future__ import annotations

from compiler.andor.graph import AndOrGraph, Hyperarc, Node, TaskNode
from compiler.base.diagnostics import Span
from compiler.cost.table import CostTable
from compiler.language.spec import Task
from compiler.plan.model import Plan, Source


def graph_of(plan: Plan) -> AndOrGraph:
    """The AND/OR graph a plan file describes, as compiler.andor.graph builds it from a spec."""

    def span(source: Source | None = None) -> Span:
        if source is None:
            return Span(file=plan.spec.path, line=1, column=1, end_line=1, end_column=1)
        return Span(file=source.file, line=source.line, column=source.column,
                    end_line=source.line, end_column=source.column + 1)

    tasks = {t.name: t for t in plan.tasks}
    hyperarcs = {
        h.name: Hyperarc(
            h.name, h.kind, h.makes, tuple(h.from_),
            tuple(tuple(tuple(g) for g in stage) for stage in h.stages),
            span(tasks[h.tasks[0]].source) if h.tasks else span(),
        )
        for h in plan.hyperarcs
    }
    parts = {n.name for n in plan.nodes if not n.hyperarcs} | {
        h.makes for h in plan.hyperarcs if h.kind == "feed"}
    nodes = {
        n.name: Node(n.name, frozenset(n.parts), n.name in parts, tuple(n.hyperarcs),
                     hyperarcs[n.hyperarcs[0]].span if n.hyperarcs else span())
        for n in plan.nodes
    }
    task_nodes = {
        t.name: TaskNode(t.name, t.hyperarc, Task(name=t.name, chain=(), named=True,
                                                   span=span(t.source)))
        for t in plan.tasks
    }
    return AndOrGraph(plan.goal, nodes, hyperarcs, task_nodes, [n.name for n in plan.nodes])


def costs_of(plan: Plan) -> CostTable:
    """The cost table the plan keeps: every task's cost for every agent."""
    return CostTable(costs={t.name: dict(t.costs) for t in plan.tasks})
