"""The AND/OR graph of an assembly: nodes, hyperarcs, tasks and the precedence between tasks.

A node is a part or a subassembly; a hyperarc is one way to make a node from its children (a
`join`) or to bring a part to the work area (a `feed`). Several hyperarcs making one node are
alternatives, and a plan takes exactly one of them for every node it needs. The steps of a hyperarc
become *stages*: stage i+1 starts after stage i has ended; inside a stage, *groups* have no order,
and the tasks of one group (a `together`) start at the same time on different agents.

This module also checks what only the graph can show: alternatives that cover different parts,
children that share parts, a goal that misses parts, cycles.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

from compiler.base.diagnostics import Collector, Span, did_you_mean
from compiler.language.spec import Join, Spec, TaskStep, TogetherStep

Group = tuple[str, ...]
"""Task names that start together (one name: an ordinary task)."""
Stage = tuple[Group, ...]
"""Groups with no order among them."""


@dataclass(frozen=True)
class Node:
    name: str
    parts: frozenset[str]
    is_part: bool
    hyperarcs: tuple[str, ...]
    """The alternatives that make this node; empty for a part that is already in place."""
    span: Span


@dataclass(frozen=True)
class Hyperarc:
    name: str
    kind: str
    """'feed' or 'join'"""
    makes: str
    children: tuple[str, ...]
    stages: tuple[Stage, ...]
    span: Span

    @property
    def tasks(self) -> tuple[str, ...]:
        return tuple(name for stage in self.stages for group in stage for name in group)

    @property
    def first_tasks(self) -> tuple[str, ...]:
        return tuple(name for group in self.stages[0] for name in group) if self.stages else ()

    @property
    def last_tasks(self) -> tuple[str, ...]:
        return tuple(name for group in self.stages[-1] for name in group) if self.stages else ()


@dataclass(frozen=True)
class TaskNode:
    """A task in the graph: its name, the hyperarc it belongs to, where it is written and the
    skills it uses, in order. Its chain of skill uses (poses, loads, forces) is the spec's
    (`Spec.task_by_name`), which only the cost stage reads: the solver, a run and a plan file
    need only these four, so a plan file carries the whole graph."""

    name: str
    hyperarc: str
    span: Span
    skills: tuple[str, ...]


@dataclass
class AndOrGraph:
    goal: str
    nodes: dict[str, Node]
    hyperarcs: dict[str, Hyperarc]
    tasks: dict[str, TaskNode]
    _order: list[str] = field(default_factory=list)

    def together_groups(self) -> Iterator[Group]:
        for arc in self.hyperarcs.values():
            for stage in arc.stages:
                for group in stage:
                    if len(group) > 1:
                        yield group

    def stage_precedence(self) -> Iterator[tuple[str, str]]:
        """(before, after) pairs inside each hyperarc: every task of a stage before the next's."""
        for arc in self.hyperarcs.values():
            for earlier, later in zip(arc.stages, arc.stages[1:], strict=False):
                for before in (t for group in earlier for t in group):
                    for after in (t for group in later for t in group):
                        yield before, after

    def child_precedence(self) -> Iterator[tuple[str, str, str]]:
        """(child hyperarc, parent hyperarc) links as task pairs (before, after, child hyperarc).

        The pair binds only when both hyperarcs are chosen: the last tasks of the alternative that
        made a child end before the first tasks of the join that uses it start.
        """
        for parent in self.hyperarcs.values():
            for child in parent.children:
                for alternative in self.nodes[child].hyperarcs:
                    for before in self.hyperarcs[alternative].last_tasks:
                        for after in parent.first_tasks:
                            yield before, after, alternative

    def predecessors(self, chosen: Iterable[str]) -> dict[str, tuple[str, ...]]:
        """The tasks that must end before each task of the chosen hyperarcs starts: the stage
        before it in its hyperarc, or for a first stage the last stage of the alternative chosen
        for each child. The one statement of precedence the schedulers and a run share."""
        chosen = list(chosen)
        maker = {self.hyperarcs[h].makes: h for h in chosen}
        preds: dict[str, tuple[str, ...]] = {}
        for name in chosen:
            arc = self.hyperarcs[name]
            before: list[str] = []
            for child in arc.children:
                if child in maker:
                    before.extend(self.hyperarcs[maker[child]].last_tasks)
            for stage in arc.stages:
                tasks = [t for group in stage for t in group]
                for task in tasks:
                    preds[task] = tuple(before)
                before = tasks
        return preds

    def topological_nodes(self) -> list[str]:
        """Nodes with every child before its parents (leaves first)."""
        return list(self._order)

    def or_nodes(self) -> list[str]:
        """Nodes with two or more alternatives: where the plan has a choice to make."""
        return [n.name for n in self.nodes.values() if len(n.hyperarcs) > 1]


def _join_stages(join: Join) -> tuple[Stage, ...]:
    stages: list[Stage] = []
    for step in join.steps:
        if isinstance(step, TaskStep):
            stages.append(((step.task.name,),))
        elif isinstance(step, TogetherStep):
            stages.append((tuple(t.name for t in step.tasks),))
        else:
            groups: list[Group] = []
            for item in step.items:
                if isinstance(item, TaskStep):
                    groups.append((item.task.name,))
                else:
                    groups.append(tuple(t.name for t in item.tasks))
            stages.append(tuple(groups))
    return tuple(stages)


def _hyperarc_names(spec: Spec) -> list[tuple[str, str]]:
    """Names for feeds and joins: `feed_P`/`join_X`, then `_2`, `_3` for further alternatives."""
    names: list[tuple[str, str]] = []
    seen: dict[str, int] = {}
    for feed in spec.assembly.feeds:
        base = f"feed_{feed.part}"
        seen[base] = seen.get(base, 0) + 1
        names.append(("feed", base if seen[base] == 1 else f"{base}_{seen[base]}"))
    for join in spec.assembly.joins:
        base = f"join_{join.makes}"
        seen[base] = seen.get(base, 0) + 1
        names.append(("join", base if seen[base] == 1 else f"{base}_{seen[base]}"))
    return names


def build_graph(spec: Spec) -> AndOrGraph:
    """The AND/OR graph of a lowered spec; raises SpecError for an inconsistent graph.

    A module (a spec without an assembly, such as specs/panda.asm) has an empty graph.
    """
    errors = Collector()
    assembly = spec.assembly
    if not assembly.name:
        return AndOrGraph(goal="", nodes={}, hyperarcs={}, tasks={})
    hyperarcs, makers, join_of = _hyperarcs_of(spec)
    tasks: dict[str, TaskNode] = {}
    for arc in hyperarcs.values():
        for task_name in arc.tasks:
            task = spec.task_by_name[task_name]
            tasks[task_name] = TaskNode(task_name, arc.name, task.span,
                                        tuple(use.skill for use in task.chain))
    _check_joins(spec, errors)
    errors.raise_if_any()

    order = _check_cycles(spec, join_of, hyperarcs, makers, errors)
    errors.raise_if_any()

    parts = _parts_of(spec, order, hyperarcs, makers, join_of, errors)
    goal_parts = parts.get(assembly.name, frozenset())
    missing = set(spec.parts) - goal_parts
    if assembly.name in parts and missing:
        errors.error(
            assembly.span,
            f"the goal '{assembly.name}' does not cover the parts {_set(missing)}",
            "every part must end up in the goal",
            notes=[(spec.parts[p].span, f"part '{p}' is declared here") for p in sorted(missing)],
        )
    errors.raise_if_any()

    nodes: dict[str, Node] = {}
    for name in order:
        is_part = name in spec.parts
        span = spec.parts[name].span if is_part else join_of[makers[name][0]].makes_span
        nodes[name] = Node(name, parts[name], is_part, tuple(makers.get(name, [])), span)
    return AndOrGraph(assembly.name, nodes, hyperarcs, tasks, order)


def _hyperarcs_of(spec: Spec) -> tuple[dict[str, Hyperarc], dict[str, list[str]], dict[str, Join]]:
    """A hyperarc for every feed and join, in the spec's order; the hyperarcs that make each
    node; the join of each join hyperarc."""
    assembly = spec.assembly
    names = iter(_hyperarc_names(spec))
    hyperarcs: dict[str, Hyperarc] = {}
    makers: dict[str, list[str]] = {}
    for feed in assembly.feeds:
        _, name = next(names)
        hyperarcs[name] = Hyperarc(name, "feed", feed.part, (), (((feed.task.name,),),), feed.span)
        makers.setdefault(feed.part, []).append(name)
    join_of: dict[str, Join] = {}
    for join in assembly.joins:
        _, name = next(names)
        hyperarcs[name] = Hyperarc(
            name, "join", join.makes, join.children, _join_stages(join), join.span
        )
        makers.setdefault(join.makes, []).append(name)
        join_of[name] = join
    return hyperarcs, makers, join_of


def _check_joins(spec: Spec, errors: Collector) -> None:
    """Every join makes a subassembly from known, distinct children, and one makes the goal."""
    assembly = spec.assembly
    subassemblies = {j.makes for j in assembly.joins}
    known = set(spec.parts) | subassemblies
    for join in assembly.joins:
        if join.makes in spec.parts:
            errors.error(
                join.makes_span,
                f"'{join.makes}' is a part: a join makes a subassembly, not a part",
                "give the subassembly a name of its own",
            )
        for child, child_span in zip(join.children, join.child_spans, strict=True):
            if child not in known:
                other = _other_kind(spec, child)
                if other:
                    errors.error(child_span, f"'{child}' is {other}, not a part or subassembly")
                else:
                    errors.error(
                        child_span,
                        f"unknown part or subassembly '{child}'",
                        did_you_mean(child, known),
                    )
        first_span: dict[str, Span] = {}
        for child, child_span in zip(join.children, join.child_spans, strict=True):
            if child in first_span:
                errors.error(
                    child_span,
                    f"'{child}' is named twice in the join that makes '{join.makes}'",
                    notes=[(first_span[child], "first named here")],
                )
            first_span.setdefault(child, child_span)
    if assembly.name not in subassemblies:
        errors.error(
            assembly.span,
            f"no join makes the goal '{assembly.name}'",
            f"add `join ... -> {assembly.name} {{ ... }}`",
        )


def _parts_of(
    spec: Spec, order: list[str], hyperarcs: dict[str, Hyperarc], makers: dict[str, list[str]],
    join_of: dict[str, Join], errors: Collector,
) -> dict[str, frozenset[str]]:
    """The parts each node covers, in topological order; errors where a join's children share
    parts or two alternatives of a node cover different parts."""
    parts: dict[str, frozenset[str]] = {p: frozenset((p,)) for p in spec.parts}
    first_arc: dict[str, str] = {}
    for node in order:
        if node in parts:
            continue
        for arc_name in makers[node]:
            arc = hyperarcs[arc_name]
            join = join_of[arc_name]
            covered: set[str] = set()
            seen: list[tuple[str, Span]] = []
            for child, child_span in zip(arc.children, join.child_spans, strict=True):
                shared = covered & parts[child]
                if shared and child not in (name for name, _ in seen):
                    other, other_span = next((n, s) for n, s in seen if parts[n] & shared)
                    errors.error(
                        child_span,
                        f"children of the join that makes '{node}' share parts: "
                        + ", ".join(sorted(shared)),
                        "the children of a join must be disjoint",
                        notes=[(other_span, f"'{other}' already contains {_set(shared)}")],
                    )
                covered |= parts[child]
                seen.append((child, child_span))
            if node not in parts:
                parts[node] = frozenset(covered)
                first_arc[node] = arc_name
            elif parts[node] != covered:
                first = join_of[first_arc[node]]
                errors.error(
                    join.makes_span,
                    f"this alternative for '{node}' covers parts {_set(covered)}, "
                    f"another covers {_set(parts[node])}",
                    "every alternative of a node must cover the same parts",
                    notes=[(first.makes_span, "the other alternative is here")],
                )
    return parts


def _other_kind(spec: Spec, name: str) -> str:
    """What else a name that is no node might be ("a pose"...), or an empty string."""
    if name in spec.poses:
        return "a pose"
    if name in spec.agents:
        return "an agent"
    if name in spec.types:
        return "an agent type"
    if any(task.name == name for task in spec.tasks()):
        return "a task"
    return ""


def _set(names: frozenset[str] | set[str]) -> str:
    return "{" + ", ".join(sorted(names)) + "}"


def _check_cycles(
    spec: Spec,
    join_of: dict[str, Join],
    hyperarcs: dict[str, Hyperarc],
    makers: dict[str, list[str]],
    errors: Collector,
) -> list[str]:
    """Nodes leaves first; a node made (through any alternative) from itself is an error."""
    state: dict[str, int] = {}
    order: list[str] = []
    reported: set[str] = set()

    def visit(node: str, path: list[str]) -> None:
        if state.get(node) == 2:
            return
        if state.get(node) == 1:
            cycle = path[path.index(node) :] + [node]
            if node not in reported:
                reported.update(cycle)
                arcs = [
                    next(a for a in makers[n] if hyperarcs[a].kind == "join") for n in cycle[:-1]
                ]
                errors.error(
                    join_of[arcs[0]].makes_span,
                    "the AND/OR graph has a cycle: " + " <- ".join(cycle),
                    "a node cannot be made, directly or indirectly, from itself",
                    notes=[
                        (join_of[a].makes_span, f"'{hyperarcs[a].makes}' is made here")
                        for a in arcs[1:]
                    ],
                )
            return
        state[node] = 1
        for arc_name in makers.get(node, []):
            for child in hyperarcs[arc_name].children:
                visit(child, path + [node])
        state[node] = 2
        order.append(node)

    for part in spec.parts:
        visit(part, [])
    for join in spec.assembly.joins:
        visit(join.makes, [])
    return order
