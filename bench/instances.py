"""Seeded random AND/OR instances of any size, for the solver's tests and benchmarks.

An instance is what the solver reads after the cost stage: an `AndOrGraph` and a `CostTable`. The
graph follows the rules graph.py enforces on a real spec (alternatives cover the same parts,
children share none), so the DP's tree argument holds. It starts from a random binary assembly
tree and adds OR nodes of the two kinds real assemblies have: another assembly order (the rotation
((A B) C) -> (A (B C))) and another way to feed a part. Agents of one type cost the same for a task,
as identical cobots would, which is what leaves the makespan something to choose.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, replace

from compiler.andor.graph import AndOrGraph, Hyperarc, Node, Stage, TaskNode
from compiler.base.diagnostics import Span
from compiler.cost.table import AgentTaskCost, CostTable
from compiler.language.spec import (
    SKILLS,
    Agent,
    Assembly,
    Placement,
    Settings,
    Spec,
    Threshold,
    Weights,
)

FILE = "bench.asm"


@dataclass(frozen=True)
class Params:
    parts: int = 6
    agents: int = 3
    agent_types: int | None = None
    """Agents of one type share costs and durations; None: every agent its own type."""
    rotations: int = 0
    """Attempts at another assembly order for a node (each may add an OR node)."""
    feed_alternatives: int = 0
    """Parts that get a second feed."""
    or_target: int | None = None
    """Stop adding assembly orders once this many nodes have alternatives."""
    in_place: float = 0.2
    """Share of parts already in place (no feed)."""
    max_stages: int = 3
    together: float = 0.2
    parallel: float = 0.2
    infeasible: float = 0.15
    """Chance that an agent type cannot do a task."""
    feasible: bool = True
    """Repair the instance so that a plan exists (every task and group has agents)."""
    seed: int = 0


@dataclass
class Instance:
    graph: AndOrGraph
    costs: CostTable
    agents: tuple[str, ...]
    params: Params

    def describe(self) -> str:
        g = self.graph
        return (f"{len(g.hyperarcs)} hyperarcs, {len(g.or_nodes())} OR nodes, "
                f"{len(g.tasks)} tasks, {len(self.agents)} agents")


def span(line: int, column: int = 1) -> Span:
    return Span(file=FILE, line=line, column=column, end_line=line, end_column=column + 1)


class _Builder:
    def __init__(self, params: Params) -> None:
        self.p = params
        self.rng = random.Random(params.seed)
        self.nodes: dict[frozenset[str], str] = {}
        self.makers: dict[str, list[str]] = {}
        self.arcs: dict[str, Hyperarc] = {}
        self.task_names: list[str] = []
        self.line = 1

    def next_span(self) -> Span:
        self.line += 1
        return span(self.line)

    def stages(self, arc: str) -> tuple[Stage, ...]:
        count = [0]

        def task() -> str:
            count[0] += 1
            name = f"{arc}_t{count[0]}"
            self.task_names.append(name)
            return name

        result: list[Stage] = []
        for _ in range(self.rng.randint(1, self.p.max_stages)):
            roll = self.rng.random()
            if roll < self.p.together and self.p.agents > 1:
                size = min(3 if self.rng.random() < 0.15 else 2, self.p.agents)
                result.append((tuple(task() for _ in range(size)),))
            elif roll < self.p.together + self.p.parallel:
                groups: list[tuple[str, ...]] = [(task(),), (task(),)]
                if self.rng.random() < 0.3:
                    groups[1] = (groups[1][0], task())
                result.append(tuple(groups))
            else:
                result.append(((task(),),))
        return tuple(result)

    def add_arc(self, kind: str, makes: str, children: tuple[str, ...]) -> str:
        base = f"{kind}_{makes}"
        name = base if base not in self.arcs else f"{base}_{len(self.makers[makes]) + 1}"
        if kind == "feed":
            stages: tuple[Stage, ...] = (((self._feed_task(name),),),)
        else:
            stages = self.stages(name)
        self.arcs[name] = Hyperarc(name, kind, makes, children, stages, self.next_span())
        self.makers.setdefault(makes, []).append(name)
        return name

    def _feed_task(self, arc: str) -> str:
        name = f"{arc}_t1"
        self.task_names.append(name)
        return name

    def node(self, parts: list[str], goal: bool = False) -> str:
        key = frozenset(parts)
        if key in self.nodes:
            return self.nodes[key]
        if len(parts) == 1:
            self.nodes[key] = parts[0]
            return parts[0]
        name = "goal" if goal else f"S{len(self.nodes)}"
        self.nodes[key] = name
        cut = self.rng.randint(1, len(parts) - 1)
        self.add_arc("join", name, (self.node(parts[:cut]), self.node(parts[cut:])))
        return name

    def parts_of(self, name: str) -> frozenset[str]:
        return next(k for k, v in self.nodes.items() if v == name)

    def rotate(self) -> None:
        """X = (A B), A = (A1 A2)  ->  X = (A1 N), N = (A2 B)."""
        joins = [a for a in self.arcs.values() if a.kind == "join" and len(a.children) == 2]
        single = [a for a in joins if len(self.makers[a.makes]) == 1]
        arc = self.rng.choice(single or joins)
        first, second = arc.children if self.rng.random() < 0.5 else arc.children[::-1]
        inner = [a for a in self.makers.get(first, []) if self.arcs[a].kind == "join"]
        if not inner:
            return
        a1, a2 = self.arcs[self.rng.choice(inner)].children
        merged = sorted(self.parts_of(a2) | self.parts_of(second))
        key = frozenset(merged)
        if key not in self.nodes:
            name = f"S{len(self.nodes)}"
            self.nodes[key] = name
            self.add_arc("join", name, (a2, second))
        children = (a1, self.nodes[key])
        if any(set(self.arcs[h].children) == set(children) for h in self.makers[arc.makes]):
            return
        self.add_arc("join", arc.makes, children)


def generate(params: Params) -> Instance:
    b = _Builder(params)
    parts = [f"P{i}" for i in range(params.parts)]
    fed = [p for p in parts if b.rng.random() >= params.in_place] or parts[:1]
    for part in parts:
        b.nodes[frozenset([part])] = part
    for part in fed:
        b.add_arc("feed", part, ())
    for part in b.rng.sample(fed, min(params.feed_alternatives, len(fed))):
        b.add_arc("feed", part, ())
    shuffled = parts[:]
    b.rng.shuffle(shuffled)
    b.node(shuffled, goal=True)
    for _ in range(params.rotations):
        if params.or_target is not None and sum(
            len(m) > 1 for m in b.makers.values()
        ) >= params.or_target:
            break
        b.rotate()

    graph = _graph(b, parts)
    agents = tuple(f"agent{i}" for i in range(params.agents))
    costs = _costs(b.rng, graph, agents, params)
    return Instance(graph, costs, agents, params)


def _graph(b: _Builder, parts: list[str]) -> AndOrGraph:
    nodes: dict[str, Node] = {}
    for key, name in b.nodes.items():
        nodes[name] = Node(name, key, name in parts, tuple(b.makers.get(name, [])), span(1))
    order: list[str] = []
    state: dict[str, int] = {}

    def visit(name: str) -> None:
        if state.get(name):
            return
        state[name] = 1
        for arc in nodes[name].hyperarcs:
            for child in b.arcs[arc].children:
                visit(child)
        order.append(name)

    for name in sorted(nodes, key=lambda n: len(nodes[n].parts)):
        visit(name)
    tasks: dict[str, TaskNode] = {}
    for arc in b.arcs.values():
        for task in arc.tasks:
            skill = SKILLS[sum(map(ord, task)) % len(SKILLS)]
            tasks[task] = TaskNode(task, arc.name, arc.span, (skill,))
    return AndOrGraph("goal", nodes, dict(b.arcs), tasks, order)


def _costs(rng: random.Random, graph: AndOrGraph, agents: tuple[str, ...],
           params: Params) -> CostTable:
    types = params.agent_types or len(agents)
    speed = [rng.choice((1.0, 1.0, 1.5, 2.0)) for _ in range(types)]
    table: dict[str, dict[str, AgentTaskCost]] = {}
    for task in graph.tasks:
        base = rng.choice((5.0, 10.0, 15.0, 20.0, 30.0, 60.0))
        per_type = []
        for t in range(types):
            duration = base * speed[t]
            if rng.random() < params.infeasible:
                per_type.append(AgentTaskCost.infinite(f"agent type {t} lacks the skill",
                                                       duration))
            else:
                per_type.append(_finite(round(rng.uniform(0.05, 3.0), 4), duration))
        table[task] = {a: per_type[i % types] for i, a in enumerate(agents)}
    if params.feasible:
        _repair(rng, graph, agents, table)
    return CostTable(costs=table)


def _finite(total: float, duration: float) -> AgentTaskCost:
    dexterity = round(total * 0.6, 6)
    return AgentTaskCost(total=total, complexity=0.0, dexterity=dexterity,
                         effort=total - dexterity, duration=duration)


def _repair(rng: random.Random, graph: AndOrGraph, agents: tuple[str, ...],
            table: dict[str, dict[str, AgentTaskCost]]) -> None:
    """Every task gets an agent; a together group gets enough distinct agents."""
    for arc in graph.hyperarcs.values():
        for group in (g for stage in arc.stages for g in stage):
            used: set[str] = set()
            for task in group:
                able = [a for a in agents if table[task][a].total is not None and a not in used]
                if not able:
                    pool = [a for a in agents if a not in used] or list(agents)
                    agent = rng.choice(pool)
                    entry = table[task][agent]
                    table[task][agent] = _finite(round(rng.uniform(0.05, 3.0), 4),
                                                 entry.duration)
                    able = [agent]
                used.add(rng.choice(able))


def sized(hyperarcs: int, agents: int, *, or_nodes: int | None = None, seed: int = 0,
          **overrides: object) -> Instance:
    """An instance with about `hyperarcs` hyperarcs and `or_nodes` OR nodes (default 40% of
    the hyperarcs' count, as in the anchor measurements: 1,000 hyperarcs, 400 OR nodes)."""
    target_or = int(hyperarcs * 0.4) if or_nodes is None else or_nodes
    base = Params(agents=agents, seed=seed, agent_types=max(2, agents // 2))
    base = replace(base, **overrides)  # type: ignore[arg-type]
    low, high = 2, max(4, hyperarcs)
    best: Instance | None = None
    while low <= high:
        parts = (low + high) // 2
        inst = generate(replace(base, parts=parts, rotations=20 * hyperarcs,
                                feed_alternatives=min(parts, (target_or * 3) // 5),
                                or_target=target_or))
        count = len(inst.graph.hyperarcs)
        if best is None or abs(count - hyperarcs) < abs(len(best.graph.hyperarcs) - hyperarcs):
            best = inst
        if count < hyperarcs:
            low = parts + 1
        elif count > hyperarcs:
            high = parts - 1
        else:
            break
    assert best is not None
    return best


def with_tasks(tasks: int, agents: int, *, seed: int = 0, **overrides: object) -> Instance:
    """An instance with about `tasks` tasks (for the A* comparisons, which count tasks)."""
    best: Instance | None = None
    for parts in range(2, tasks + 2):
        params = replace(Params(agents=agents, seed=seed, parts=parts, rotations=parts // 2,
                                feed_alternatives=parts // 4), **overrides)  # type: ignore[arg-type]
        inst = generate(params)
        if best is None or abs(len(inst.graph.tasks) - tasks) < abs(len(best.graph.tasks) - tasks):
            best = inst
        if len(inst.graph.tasks) >= tasks:
            break
    assert best is not None
    return best


def spec_for(instance: Instance) -> Spec:
    """A minimal spec around a generated instance: enough for build_plan (agents, path, hash)."""
    where = span(1)
    agents = {
        name: Agent(
            name=name, type="bench", kind="robot", urdf=None, body=None,
            base=Placement(position=(0.0, 0.0, 0.0), span=where), tcp=(), skills=SKILLS,
            capacity=(100.0,), recovery=1.0, threshold=Threshold(value=0.0, unit="Nm"),
            weights=Weights(), spans={}, span=where,
        )
        for name in instance.agents
    }
    assembly = Assembly(name=instance.graph.goal, feeds=(), joins=(), span=where)
    return Spec(path=FILE, sha256=f"seed-{instance.params.seed}", files=(FILE,), poses={},
                parts={}, types={}, agents=agents, assembly=assembly, settings=Settings())


TABLE_II: dict[str, tuple[float | None, float | None]] = {
    "feed_SP": (1.360, None),
    "feed_CJ": (0.870, None),
    "align_cj": (None, 1.708),
    "screw_cj": (None, 0.799),
    "feed_LP": (0.842, None),
    "align_lp": (None, 1.736),
    "hold_lp": (0.313, 0.454),
    "screw_lp": (None, 1.427),
}
"""The paper's Table II: (cobot, operator) cost of each action, None for infinity."""


def paper_frame() -> Instance:
    """The corner-joint frame of the paper (examples/aluminium_frame.asm) with Table II's costs.

    Durations follow the example: 20 s transports between 5 s pickups and places, 15 s aligns,
    30 s screwing, a 60 s hold.
    """
    durations = {"feed_SP": 30.0, "feed_CJ": 30.0, "feed_LP": 30.0, "align_cj": 15.0,
                 "screw_cj": 30.0, "align_lp": 15.0, "hold_lp": 60.0, "screw_lp": 30.0}
    skills = {"feed_SP": "pickup", "feed_CJ": "pickup", "feed_LP": "pickup", "align_cj": "align",
              "screw_cj": "tool", "align_lp": "align", "hold_lp": "hold", "screw_lp": "tool"}
    lines = {name: i + 31 for i, name in enumerate(TABLE_II)}
    arcs = {
        "feed_SP": Hyperarc("feed_SP", "feed", "SP", (), ((("feed_SP",),),), span(31)),
        "feed_CJ": Hyperarc("feed_CJ", "feed", "CJ", (), ((("feed_CJ",),),), span(32)),
        "feed_LP": Hyperarc("feed_LP", "feed", "LP", (), ((("feed_LP",),),), span(35)),
        "join_half": Hyperarc("join_half", "join", "half", ("SP", "CJ"),
                              ((("align_cj",),), (("screw_cj",),)), span(37)),
        "join_frame": Hyperarc("join_frame", "join", "frame", ("half", "LP"),
                               ((("align_lp",),), (("hold_lp", "screw_lp"),)), span(41)),
    }
    nodes = {
        "SP": Node("SP", frozenset({"SP"}), True, ("feed_SP",), span(20)),
        "CJ": Node("CJ", frozenset({"CJ"}), True, ("feed_CJ",), span(22)),
        "LP": Node("LP", frozenset({"LP"}), True, ("feed_LP",), span(21)),
        "half": Node("half", frozenset({"SP", "CJ"}), False, ("join_half",), span(37)),
        "frame": Node("frame", frozenset({"SP", "CJ", "LP"}), False, ("join_frame",), span(41)),
    }
    tasks: dict[str, TaskNode] = {}
    for arc in arcs.values():
        for name in arc.tasks:
            where = span(lines[name], 5)
            tasks[name] = TaskNode(name, arc.name, where, (skills[name],))
    agents = ("cobot", "operator")
    table = {
        name: {
            agent: (_finite(cost, durations[name]) if cost is not None else
                    AgentTaskCost.infinite(f"skill '{skills[name]}' is not in {agent}'s skills",
                                           durations[name]))
            for agent, cost in zip(agents, TABLE_II[name], strict=True)
        }
        for name in TABLE_II
    }
    graph = AndOrGraph("frame", nodes, arcs, tasks, ["SP", "CJ", "LP", "half", "frame"])
    return Instance(graph, CostTable(costs=table), agents, Params(agents=2))
