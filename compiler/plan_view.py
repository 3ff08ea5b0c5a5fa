"""The plan as execution sees it: tasks, agents, hyperarcs and costs, read from the plan's JSON.

A Session runs over this small view rather than over `compiler.plan.Plan`, for two reasons. The
view is built from the plan file's JSON keys (../shared/design/plan.md, the contract), so the
dashboard starts without importing the pydantic plan model and, through it, OR-Tools (about 0.8 s).
And it holds exactly what execution needs: per (task, agent) the duration, the steps' torques for
the fatigue model and the cost terms of eq. (7), which the what-if panel re-weights.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from compiler.bodies import fatigue

Weights = dict[str, float]
"""complexity, dexterity, effort: the betas of eq. (7)."""


@dataclass(frozen=True)
class Step:
    """One skill of a task as one agent does it: how long, and the static torques it costs."""

    skill: str
    pose: str | None
    duration: float
    tau: Mapping[str, float]
    D: float | None
    V: float


@dataclass(frozen=True)
class CostTerms:
    """c(w, task) of eq. (7) as the plan explains it; the weighted terms and the raw indices."""

    total: float | None
    complexity: float | None
    dexterity: float | None
    effort: float | None
    reason: str | None
    duration: float
    V: float
    steps: tuple[Step, ...]
    betas: Mapping[str, float]
    """The weights the plan's terms were computed with (the agent's, in the plan)."""

    def raw(self) -> tuple[float, float, float]:
        """T, sum |log D| and |log(1 - V)| before weighting (inf where a term is infinite).

        Each is the plan's own weighted term divided by the plan's beta, so a what-if with the
        plan's weights gives back the plan's totals exactly; only a term whose beta was 0 (and
        so is 0 in the plan) is recomputed from the steps' D and V.
        """
        t_raw = 0.0 if self.complexity is not None else math.inf
        if self.dexterity is not None and self.betas.get("dexterity", 0.0) > 0:
            d_raw = self.dexterity / self.betas["dexterity"]
        else:
            d_raw = 0.0
            for step in self.steps:
                if step.D is not None:
                    d_raw = math.inf if step.D <= 0 else d_raw + abs(math.log(step.D))
        if self.effort is not None and self.betas.get("effort", 0.0) > 0:
            v_raw = self.effort / self.betas["effort"]
        elif self.effort is None and self.total is None and self.complexity is not None and (
                self.dexterity is not None):
            v_raw = math.inf
        else:
            v_raw = fatigue.effort_term(self.V)
        return t_raw, d_raw, v_raw

    def reweighted(self, weights: Mapping[str, float]) -> float | None:
        """Eq. (7) with other betas; None when the cost is infinite whatever the weights."""
        if self.total is None:
            return None
        t_raw, d_raw, v_raw = self.raw()
        total = (weights["complexity"] * t_raw + weights["dexterity"] * d_raw
                 + weights["effort"] * v_raw)
        return None if math.isinf(total) or math.isnan(total) else total


@dataclass(frozen=True)
class AgentInfo:
    name: str
    kind: str
    """'robot' or 'human'"""
    joints: tuple[str, ...]
    """The joints whose fatigue the plan's torques describe (union over the agent's steps)."""
    arms: tuple[tuple[int, ...], ...]
    """Index sets V is averaged over (eq. 6); the agent's V is the larger mean (the loaded arm)."""
    capacity: np.ndarray
    threshold: np.ndarray
    recovery: float
    weights: Weights

    @property
    def is_human(self) -> bool:
        return self.kind == "human"


@dataclass(frozen=True)
class TaskInfo:
    name: str
    hyperarc: str
    index: int
    skills: tuple[str, ...]
    source: str | None
    costs: Mapping[str, CostTerms]


@dataclass(frozen=True)
class ArcInfo:
    name: str
    kind: str
    makes: str
    children: tuple[str, ...]
    tasks: tuple[str, ...]
    stages: tuple[tuple[tuple[str, ...], ...], ...] | None
    """As the plan gives them; None for an older plan (then inferred from the start times)."""
    cost: float | None


Placement = tuple[str, float, float]
"""(agent, start, end) of one task."""


@dataclass(frozen=True)
class Assignment:
    """Which hyperarcs are chosen and where and when every one of their tasks goes."""

    chosen: tuple[str, ...]
    tasks: Mapping[str, Placement]
    cost: float | None = None
    makespan: float | None = None

    def to_event(self) -> dict[str, Any]:
        return {"chosen": list(self.chosen),
                "assignment": {t: [a, s, e] for t, (a, s, e) in self.tasks.items()},
                "cost": self.cost, "makespan": self.makespan}

    @staticmethod
    def from_event(event: Mapping[str, Any]) -> Assignment:
        return Assignment(
            tuple(event["chosen"]),
            {t: (str(p[0]), float(p[1]), float(p[2])) for t, p in event["assignment"].items()},
            event.get("cost"), event.get("makespan"),
        )


@dataclass(frozen=True)
class PlanView:
    """Everything a Session needs of a plan, read once from the plan file's JSON."""

    name: str
    goal: str
    agents: Mapping[str, AgentInfo]
    tasks: Mapping[str, TaskInfo]
    hyperarcs: Mapping[str, ArcInfo]
    nodes: Mapping[str, tuple[str, ...]]
    """node -> the hyperarcs that make it (empty: a part already in place)."""
    assignment: Assignment

    def reweighted_costs(
        self, weights: Mapping[str, Mapping[str, float]]
    ) -> dict[str, dict[str, float | None]]:
        """Every c(w, task) again with eq. (7) and the given betas (agents absent keep theirs)."""
        out: dict[str, dict[str, float | None]] = {}
        for name, task in self.tasks.items():
            out[name] = {}
            for agent, terms in task.costs.items():
                betas = weights.get(agent, self.agents[agent].weights)
                out[name][agent] = terms.reweighted(betas)
        return out


class PlanDataError(ValueError):
    """A file that is not a rolecast plan this version can run."""


MAX_SHOWN = 20
"""Violations listed when a run refuses a plan (the rest are counted)."""


def read_plan_data(path: str | Path) -> dict[str, Any]:
    """A plan file's JSON, checked exactly as `rolecast verify` checks it.

    A run starts only on a plan that verifies: a plan edited by hand or by another tool reaches
    the Session whole and consistent, never as a traceback in the dashboard, a half log or a
    run that waits forever (two tasks of a `together` on one agent). The pydantic model and
    the verifier cost the start about 0.15 s; OR-Tools is still loaded only for a replan.
    """
    from compiler.plan.model import PlanFileError
    from compiler.plan.read import plan_from_json, read_plan_json
    from compiler.plan.verify import verify_plan

    where = str(path)
    try:
        data = read_plan_json(path)
        plan = plan_from_json(data, where)
    except PlanFileError as error:
        raise PlanDataError(str(error)) from None
    violations = verify_plan(plan)
    if violations:
        lines = [f"{where}: violation: {v}" for v in violations[:MAX_SHOWN]]
        if len(violations) > MAX_SHOWN:
            lines.append(f"... and {len(violations) - MAX_SHOWN} more")
        count = f"{len(violations)} violation{'s' if len(violations) != 1 else ''}"
        raise PlanDataError(f"{where} does not verify ({count}; `rolecast verify` says the "
                            "same), so it is not run:\n" + "\n".join(lines))
    try:
        view_from_dict(data)
    except (KeyError, TypeError, ValueError, StopIteration) as error:
        raise PlanDataError(f"{where}: a corrupt rolecast plan ({type(error).__name__}: "
                            f"{error})") from None
    return data


def solver_notes(data: Mapping[str, Any]) -> list[str]:
    """What a run should tell the user about the plan it runs: a plan that is not proven optimal
    (or not the solver's own) says so, with the plan's own reasons."""
    solver = data.get("solver")
    if not isinstance(solver, Mapping):
        return []
    status = solver.get("status")
    notes = [str(n) for n in solver.get("notes") or [] if isinstance(n, str)]
    if status == "OPTIMAL" and not notes:
        return []
    what = {"FEASIBLE": "not proven optimal", "HEURISTIC": "HEURISTIC (not the solver's plan)"}
    head = f"the plan is {what.get(str(status), str(status))}" if status != "OPTIMAL" else (
        "about the plan")
    return [f"{head}: {note}" for note in notes] or [head]


def _per_joint(values: list[float], joints: tuple[str, ...]) -> np.ndarray:
    """One value for all joints, one per joint, or one per arm joint shared by both arms."""
    if not joints:
        return np.zeros(0)
    if len(values) == len(joints):
        return np.asarray(values, dtype=float)
    if len(values) > 1:
        roles = list(dict.fromkeys(_role(j) for j in joints))
        if len(values) == len(roles):
            by_role = dict(zip(roles, values, strict=True))
            return np.asarray([by_role[_role(j)] for j in joints], dtype=float)
    return np.full(len(joints), float(values[0]) if values else 1.0)


def _role(joint: str) -> str:
    for side in ("left_", "right_"):
        if joint.startswith(side):
            return joint[len(side):]
    return joint


def _terms(entry: Mapping[str, Any], betas: Mapping[str, float]) -> CostTerms:
    steps = []
    for s in entry.get("steps") or []:
        reach = s.get("reach") or None
        steps.append(Step(str(s.get("skill", "")), s.get("pose"), float(s.get("duration", 0.0)),
                          {j: float(v) for j, v in (s.get("tau") or {}).items()},
                          None if reach is None else float(reach.get("D", 0.0)),
                          float(s.get("V", 0.0))))
    duration = entry.get("duration")
    if duration is None:
        duration = sum(s.duration for s in steps)
    v_end = entry.get("V")
    if v_end is None:
        v_end = steps[-1].V if steps else 0.0
    return CostTerms(entry.get("total"), entry.get("complexity"), entry.get("dexterity"),
                     entry.get("effort"), entry.get("reason"), float(duration), float(v_end),
                     tuple(steps), betas)


def _weights(agent: Mapping[str, Any]) -> Weights:
    given = agent.get("weights") or {}
    return {k: float(given.get(k, 1.0)) for k in ("complexity", "dexterity", "effort")}


def view_from_dict(data: Mapping[str, Any], name: str = "plan") -> PlanView:
    """The execution view of a plan file's JSON (plan.md keys; `stages` and `nodes` if present)."""
    betas = {a["name"]: _weights(a) for a in data["agents"]}
    tasks: dict[str, TaskInfo] = {}
    for index, t in enumerate(data["tasks"]):
        source = t.get("source")
        where = f"{source['file']}:{source['line']}:{source['column']}" if source else None
        tasks[t["name"]] = TaskInfo(t["name"], t["hyperarc"], index, tuple(t.get("skills", ())),
                                    where, {a: _terms(c, betas[a]) for a, c in t["costs"].items()})
    agents: dict[str, AgentInfo] = {}
    for a in data["agents"]:
        joints: dict[str, None] = {}
        arm_sets: dict[tuple[str, ...], None] = {}
        for task in tasks.values():
            terms = task.costs.get(a["name"])
            for step in terms.steps if terms else ():
                if step.tau:
                    joints.update(dict.fromkeys(step.tau))
                    arm_sets[tuple(step.tau)] = None
        names = tuple(joints)
        index_of = {j: k for k, j in enumerate(names)}
        arms = tuple(tuple(index_of[j] for j in arm) for arm in arm_sets)
        arms = arms or (tuple(range(len(names))),)
        threshold = [float(v) for v in a.get("threshold") or [0.0]]
        if a.get("threshold_unit") == "%":
            threshold = [0.0]  # a share of effort limits only the URDF knows: count any load
        agents[a["name"]] = AgentInfo(
            a["name"], a["kind"], names, arms, _per_joint(list(a["capacity"]), names),
            _per_joint(threshold, names), float(a.get("recovery", 1.0)),
            betas[a["name"]],
        )
    arcs: dict[str, ArcInfo] = {}
    for h in data["hyperarcs"]:
        stages = h.get("stages")
        arcs[h["name"]] = ArcInfo(
            h["name"], h.get("kind", "join"), h["makes"], tuple(h.get("from", ())),
            tuple(h["tasks"]),
            None if stages is None else tuple(tuple(tuple(g) for g in s) for s in stages),
            h.get("cost"),
        )
    nodes: dict[str, tuple[str, ...]] = {}
    for n in data.get("nodes") or []:
        nodes[n["name"]] = tuple(n["hyperarcs"])
    if not nodes:
        for arc in arcs.values():
            nodes.setdefault(arc.makes, ())
            nodes[arc.makes] += (arc.name,)
            for child in arc.children:
                nodes.setdefault(child, ())
    goal = data.get("goal")
    if goal is None:
        used = {c for arc in arcs.values() for c in arc.children}
        goal = next(n for n in nodes if n not in used and nodes[n])
    placed = {t["name"]: (t["agent"], float(t["start"]), float(t["end"]))
              for t in data["tasks"] if t.get("agent") is not None}
    chosen = tuple(h["name"] for h in data["hyperarcs"] if h.get("chosen"))
    objective = data.get("objective") or {}
    return PlanView(name, goal, agents, tasks, arcs, nodes,
                    Assignment(chosen, placed, objective.get("cost"), objective.get("makespan")))


@dataclass(frozen=True)
class ReplanRequest:
    """What a replan must respect: the work that happened, the pairs refused, the clock."""

    pinned: Mapping[str, Placement]
    forbidden: frozenset[tuple[str, str]]
    release_time: float
    costs: Mapping[str, Mapping[str, float | None]] | None = None
    """Costs to solve with instead of the plan's (the what-if panel's new weights)."""


Replan = Callable[[ReplanRequest], Assignment | None]
"""Solve the rest of the plan; None when no plan exists (the session says so and waits)."""



# -- the real solver behind a Session's `replan` ------------------------------------------------


class SolverReplan:
    """A `Replan` that re-solves with CP-SAT from the plan file alone (no spec needed).

    The plan carries its whole AND/OR graph (nodes, hyperarcs with stages) and cost table, so the
    graph is rebuilt from it; the solver reads only names, structure and spans from a graph. The
    imports happen in `prepare()`, on the first call at the latest: a Session that never replans
    never loads OR-Tools, and a dashboard can prepare in a background thread.
    """

    def __init__(self, data: Mapping[str, Any], *, time_limit: float = 10.0) -> None:
        self.data = data
        self.time_limit = time_limit
        self._ready: tuple[Any, Any, Any] | None = None

    def prepare(self) -> tuple[Any, Any, Any]:
        if self._ready is None:
            from compiler.cost.table import CostTable
            from compiler.plan.model import Plan
            from compiler.solve.api import solve  # noqa: F401  (the import is the slow part

            plan = Plan.model_validate(dict(self.data))
            costs = CostTable(costs={t.name: dict(t.costs) for t in plan.tasks})
            self._ready = (plan, graph_from_plan(plan), costs)
        return self._ready

    def __call__(self, request: ReplanRequest) -> Assignment | None:
        from compiler.solve.api import solve
        from compiler.solve.errors import NoFeasiblePlan

        plan, graph, costs = self.prepare()
        if request.costs is not None:
            costs = _with_totals(costs, request.costs)
        try:
            found = solve(
                graph, costs, objective=tuple(plan.solver.objective), time_limit=self.time_limit,
                workers=plan.solver.workers, seed=plan.solver.seed, pinned=dict(request.pinned),
                forbidden=set(request.forbidden), release_time=request.release_time,
            )
        except NoFeasiblePlan as error:
            first = error.diagnostics[0].message if error.diagnostics else "no feasible plan"
            raise ValueError(first) from None
        return Assignment(
            tuple(found.chosen),
            {t: (a.agent, a.start, a.end) for t, a in found.assignment.items()},
            found.cost, found.makespan,
        )


def solver_replan(data: Mapping[str, Any], *, time_limit: float = 10.0) -> SolverReplan:
    return SolverReplan(data, time_limit=time_limit)


def _with_totals(costs: Any, totals: Mapping[str, Mapping[str, float | None]]) -> Any:
    from compiler.cost.table import CostTable

    rows: dict[str, dict[str, Any]] = {}
    for task, row in costs.costs.items():
        rows[task] = {}
        for agent, entry in row.items():
            total = totals.get(task, {}).get(agent, entry.total)
            rows[task][agent] = entry if total == entry.total else entry.model_copy(
                update={"total": total, "reason": entry.reason or (
                    "infinite with the what-if weights" if total is None else None)})
    return CostTable(costs=rows)


def graph_from_plan(plan: Any) -> Any:
    """The AND/OR graph a plan file describes, as compiler.andor.graph builds it from a spec."""
    from compiler.andor.graph import AndOrGraph, Hyperarc, Node, TaskNode
    from compiler.base.diagnostics import Span
    from compiler.language.spec import Task

    def span(source: Any = None) -> Span:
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
