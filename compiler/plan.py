"""The plan file, version 1: the contract other tools read (../shared/design/plan.md).

The keys of plan.md are kept exactly; this module adds only keys, never renames:
- `goal` and `nodes` (every node with its parts and its alternatives) and, per hyperarc, `kind`,
  `stages` (a list of stages, a stage a list of groups, a group the tasks that start together),
  `reason` (why `cost` is null) and `subtree_cost` (the least cost of making its node by this
  hyperarc: its own tasks at their least cost plus each child made at its least cost; the
  "through it" column of `rolecast compile`).
  With them a plan carries its whole AND/OR graph, so `verify_plan` can recheck every constraint
  and the objective without the spec, the cost stage or the solver.
- per task, `pinned` (done or running when the plan was made, so its times are history, not the
  cost table's duration).
- per agent, `threshold_unit` beside `threshold`: a threshold of "%" is a share of each joint's
  effort limit, which only the URDF knows.
- in `solver`, every level of the objective with its own bound, gap and proof, and what makes the
  plan reproducible (workers, seed, resolutions); `converged_reason` when, with accumulated
  fatigue, the plan and its recomputed costs may not agree; `notes`, why the plan is less than a
  proven, reproducible optimum; and the status `HEURISTIC` beside plan.md's two, for a plan that
  is the greedy list schedule CP-SAT's failure left (notes say which failure).
- what the physical checks of `rolecast verify` (compiler/verify_physics.py) need to recompute
  every finite cost without the spec: `poses` (world position, and orientation when the pose has
  one), `physics` (the effort model, gravity and the sampling of eq. 2) and, per agent, `base`,
  `body` (a human's stature and mass: the model is generated from them), `tcp` and
  `fatigue_joints` (each tracked joint's capacity and threshold in Nm, and the TCP whose arm it
  belongs to). Each step's `reach` names its `tcp`, and a transport's `path` lists its points.

A hyperarc's `cost` is the cost of its own tasks: as assigned when chosen, at their cheapest (the
DP's value) when not, null with a `reason` when no agent assignment exists. Infinite costs are
null everywhere; the file never holds inf or NaN.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from compiler.andor.graph import AndOrGraph
from compiler.base.atomic import write_text_atomic
from compiler.base.defaults import GRAVITY
from compiler.base.resources import display_path
from compiler.base.safe_read import PLAN_LIMIT, JSONError, ReadError, load_json, read_bytes
from compiler.cost.table import AgentTaskCost, CostTable, Triple
from compiler.language.spec import Spec

if TYPE_CHECKING:
    from compiler.cost.builder import CostBuilder
    from compiler.solve import Solution

FORMAT: Literal["rolecast-plan"] = "rolecast-plan"
VERSION: Literal[1] = 1


class _Model(BaseModel):
    model_config = ConfigDict(
        frozen=True, extra="forbid", validate_by_name=True, validate_by_alias=True,
        serialize_by_alias=True,
    )


class SpecRef(_Model):
    path: str
    sha256: str


class Source(_Model):
    file: str
    line: int
    column: int


class PlanWeights(_Model):
    complexity: float
    dexterity: float
    effort: float


class PlanPlacement(_Model):
    position: Triple
    """m, world frame"""
    rpy: Triple
    """rad, R = Rz(y) Ry(p) Rx(r)"""


class PlanBody(_Model):
    height: float
    """m"""
    mass: float
    """kg"""


class PlanJoint(_Model):
    """A joint whose fatigue is tracked (eqs. 4-6), with its parameters resolved."""

    name: str
    capacity: float
    """C_i of eq. (4), Nm s"""
    threshold: float
    """tau_th,i of eq. (4), Nm (a threshold in % already turned into Nm)"""
    arms: list[str]
    """The TCPs whose arm this joint belongs to: V of a step done with a TCP is the mean over
    its arm's joints (eq. 6)."""


class PlanAgent(_Model):
    name: str
    kind: Literal["robot", "human"]
    type: str
    urdf: str | None
    capacity: list[float]
    """One value for every joint, or one per joint."""
    recovery: float
    threshold: list[float]
    threshold_unit: Literal["Nm", "%"]
    weights: PlanWeights
    skills: list[str]
    base: PlanPlacement | None = None
    """Where the agent's base stands in the world (a human's: between the soles, on the floor)."""
    body: PlanBody | None = None
    """A human's stature and mass, from which the 31-DOF model is generated."""
    tcp: list[str] = Field(default_factory=list)
    """The TCP frames, in the agent's order (a human's hands; on a tie the first is taken)."""
    fatigue_joints: list[PlanJoint] = Field(default_factory=list)


class PlanPose(_Model):
    name: str
    position: Triple
    """m, world frame"""
    rpy: Triple | None
    """rad; None when the pose leaves the orientation to the sampling of eq. (2)."""


class PlanReachSettings(_Model):
    radius: float
    """m"""
    samples: int
    step: float
    """rad"""
    seed: int


class PlanPhysics(_Model):
    """The physical model the costs were computed with."""

    effort: Literal["external", "body"]
    """external: tau = J^T f_ext of the load and force; body: the agent's own weight, -g(q), too."""
    gravity: float
    """m/s^2"""
    reach: PlanReachSettings


class PlanNode(_Model):
    name: str
    parts: list[str]
    hyperarcs: list[str]
    """The alternatives that make this node; empty for a part already in place."""


class PlanHyperarc(_Model):
    name: str
    kind: Literal["feed", "join"]
    makes: str
    from_: list[str] = Field(alias="from")
    chosen: bool
    tasks: list[str]
    stages: list[list[list[str]]]
    cost: float | None
    reason: str | None = None
    subtree_cost: float | None = None


class PlanTask(_Model):
    name: str
    hyperarc: str
    skills: list[str]
    source: Source
    agent: str | None
    start: float | None
    end: float | None
    pinned: bool = False
    costs: dict[str, AgentTaskCost]


class PlanObjective(_Model):
    cost: float
    makespan: float


class PlanLevel(_Model):
    name: Literal["cost", "makespan"]
    value: float
    bound: float | None
    gap: float | None
    optimal: bool


class PlanSolver(_Model):
    name: Literal["cpsat", "astar"]
    status: Literal["OPTIMAL", "FEASIBLE", "HEURISTIC"]
    """HEURISTIC: not the solver's plan but the greedy list schedule it fell back on (notes)."""
    bound: float | None
    """Bound on the first level of the objective."""
    gap: float | None
    wall_s: float
    method: str
    objective: list[Literal["cost", "makespan"]]
    levels: list[PlanLevel]
    reproducible: bool
    workers: int
    seed: int
    time_resolution: float
    cost_resolution: float
    fatigue: Literal["independent", "accumulated"]
    iterations: int
    converged: bool
    converged_reason: str | None = None
    """Why the plan and its recomputed costs may not agree (accumulated fatigue, converged
    false)."""
    notes: list[str] = []
    """Why the plan is less than proven optimal and reproducible, in words (empty: it is both)."""


class Plan(_Model):
    format: Literal["rolecast-plan"] = FORMAT
    version: Literal[1] = VERSION
    spec: SpecRef
    agents: list[PlanAgent]
    goal: str
    nodes: list[PlanNode]
    hyperarcs: list[PlanHyperarc]
    tasks: list[PlanTask]
    objective: PlanObjective
    solver: PlanSolver
    poses: list[PlanPose] = Field(default_factory=list)
    physics: PlanPhysics | None = None

    def to_json(self) -> str:
        return self.model_dump_json(indent=2, by_alias=True) + "\n"


class PlanFileError(ValueError):
    """A file that is not a readable rolecast plan of this version."""


def build_plan(spec: Spec, graph: AndOrGraph, costs: CostTable, solution: Solution,
               builder: CostBuilder | None = None) -> Plan:
    """The plan file of a solved spec.

    `costs` is the table given to solve(); with accumulated fatigue the plan shows the recomputed
    costs the solution was measured with (solution.costs), as the objective does. `builder`, the
    cost stage that made the table, adds what the physical checks of verify need (the agents'
    TCPs and tracked joints); without it (a table from elsewhere) those keys stay empty.
    """
    table = solution.costs if solution.fatigue == "accumulated" else costs
    agents = [
        PlanAgent(
            name=a.name, kind=a.kind, type=a.type,
            urdf=display_path(a.urdf) if a.urdf else None, capacity=list(a.capacity),
            recovery=a.recovery, threshold=[a.threshold.value], threshold_unit=a.threshold.unit,
            weights=PlanWeights(**a.weights.model_dump()), skills=list(a.skills),
            base=PlanPlacement(position=list(a.base.position), rpy=list(a.base.rpy)),
            body=PlanBody(height=a.body.height, mass=a.body.mass) if (
                a.kind == "human" and a.body is not None) else None,
            **_agent_physics(a.name, builder),
        )
        for a in spec.agents.values()
    ]
    known = {a.name for a in agents}
    chosen = set(solution.chosen)
    hyperarcs = []
    for name, arc in graph.hyperarcs.items():
        cost = solution.hyperarc_cost.get(name)
        hyperarcs.append(PlanHyperarc.model_validate({
            "name": name, "kind": arc.kind, "makes": arc.makes, "from": list(arc.children),
            "chosen": name in chosen, "tasks": list(arc.tasks),
            "stages": [[list(group) for group in stage] for stage in arc.stages],
            "cost": cost, "reason": solution.blocked.get(name) if cost is None else None,
            "subtree_cost": solution.subtree_cost.get(name),
        }))
    tasks = []
    for name, node in graph.tasks.items():
        row = table.costs[name]
        unknown = set(row) - known
        if unknown:
            raise ValueError(f"the cost table names agents the spec lacks: {sorted(unknown)}")
        done = solution.assignment.get(name)
        span = node.span
        tasks.append(PlanTask(
            name=name, hyperarc=node.hyperarc, skills=[u.skill for u in node.task.chain],
            source=Source(file=span.file, line=span.line, column=span.column),
            agent=done.agent if done else None, start=done.start if done else None,
            end=done.end if done else None, pinned=done.pinned if done else False,
            costs=dict(row),
        ))
    levels = [PlanLevel(**lv.model_dump()) for lv in solution.levels]
    settings = spec.settings
    return Plan(
        spec=SpecRef(path=spec.path, sha256=spec.sha256),
        agents=agents,
        goal=graph.goal,
        nodes=[PlanNode(name=n.name, parts=sorted(n.parts), hyperarcs=list(n.hyperarcs))
               for n in (graph.nodes[k] for k in graph.topological_nodes())],
        hyperarcs=hyperarcs,
        tasks=tasks,
        objective=PlanObjective(cost=solution.cost, makespan=solution.makespan),
        solver=PlanSolver(
            name=solution.solver, status=solution.status, bound=solution.bound,
            gap=solution.gap, wall_s=solution.wall_s, method=solution.method,
            objective=list(solution.objective), levels=levels,
            reproducible=solution.reproducible, workers=solution.workers, seed=solution.seed,
            time_resolution=solution.time_resolution, cost_resolution=solution.cost_resolution,
            fatigue=solution.fatigue, iterations=solution.iterations,
            converged=solution.converged, converged_reason=solution.converged_reason,
            notes=list(solution.notes),
        ),
        poses=[PlanPose(name=name, position=list(pose.placement.position),
                        rpy=list(pose.placement.rpy) if pose.oriented else None)
               for name, pose in spec.poses.items()],
        physics=PlanPhysics(effort=settings.effort, gravity=GRAVITY, reach=PlanReachSettings(
            radius=settings.reach_radius, samples=settings.samples, step=settings.step,
            seed=settings.seed)),
    )


def _agent_physics(agent: str, builder: CostBuilder | None) -> dict[str, Any]:
    """`tcp` and `fatigue_joints` of an agent, from the cost stage that priced it."""
    if builder is None or agent not in builder.parameters:
        return {}
    kin = builder.kin
    params = builder.parameters[agent]
    tcps = kin.tcps(agent)
    arms = {tcp: set(kin.arm_joints(agent, tcp)) for tcp in tcps}
    return {
        "tcp": list(tcps),
        "fatigue_joints": [
            PlanJoint(name=joint, capacity=float(params.capacity[k]),
                      threshold=float(params.threshold[k]),
                      arms=[tcp for tcp in tcps if joint in arms[tcp]])
            for k, joint in enumerate(params.joints)
        ],
    }


def write_plan(plan: Plan, path: str | Path) -> None:
    """Write atomically: a reader sees the old file or the new one, never half of either."""
    write_text_atomic(path, plan.to_json())


def read_plan_json(path: str | Path) -> dict[str, Any]:
    """A plan file's JSON object, read as any input is (compiler.base.safe_read: a regular file of
    at most PLAN_LIMIT bytes; bounded integers and nesting); PlanFileError says what is wrong."""
    where = str(path)
    try:
        raw = read_bytes(path, limit=PLAN_LIMIT, what="a plan")
    except ReadError as error:
        raise PlanFileError(f"{where}: cannot read the plan file: {error.reason}") from None
    try:
        data: Any = load_json(raw)
    except JSONError as error:
        raise PlanFileError(f"{where}: not a plan file: not JSON ({error})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise PlanFileError(f"{where}: not a rolecast plan (no \"format\": \"{FORMAT}\")")
    version = data.get("version")
    # `True == 1` in Python, and pydantic's Literal[1] takes it: the type is checked here.
    if type(version) is not int or version != VERSION:
        raise PlanFileError(
            f"{where}: a rolecast plan of version {version!r}; "
            f"this rolecast reads version {VERSION}"
        )
    return data


_LISTS = {"tasks": "task", "hyperarcs": "hyperarc", "agents": "agent", "nodes": "node"}


def _place(data: Any, loc: tuple[int | str, ...]) -> str:
    """Where a validation error is, in the plan's words: `task 'align_cj': start`."""
    if len(loc) >= 2 and loc[0] in _LISTS and isinstance(loc[1], int):
        items = data.get(str(loc[0])) if isinstance(data, dict) else None
        item = items[loc[1]] if isinstance(items, list) and 0 <= loc[1] < len(items) else None
        name = item.get("name") if isinstance(item, dict) else None
        what = _LISTS[str(loc[0])]
        head = f"{what} {name!r}" if isinstance(name, str) else f"{what} number {loc[1] + 1}"
        rest = ".".join(str(p) for p in loc[2:])
        return f"{head}: {rest}" if rest else head
    return ".".join(str(p) for p in loc) or "(top)"


def plan_from_json(data: dict[str, Any], where: str) -> Plan:
    """The Plan model of a plan file's JSON, validated strictly: `true` is not a number, `1.0`
    is not a count, and an unknown key is an error; each problem named by its task or agent."""
    try:
        return Plan.model_validate(data, strict=True)
    except ValidationError as error:
        problems = [f"{_place(data, tuple(e['loc']))}: {e['msg']}" for e in error.errors()[:5]]
        more = error.error_count() - len(problems)
        tail = f" (and {more} more)" if more > 0 else ""
        raise PlanFileError(f"{where}: a corrupt rolecast plan: " + "; ".join(problems)
                            + tail) from None
    except RecursionError:
        raise PlanFileError(f"{where}: a corrupt rolecast plan: nested too deeply") from None


def read_plan(path: str | Path) -> Plan:
    """Read a plan file; PlanFileError says plainly what is wrong with anything else."""
    return plan_from_json(read_plan_json(path), str(path))


def plan_json_schema() -> dict[str, Any]:
    """The JSON Schema of a version 1 plan (`rolecast schema`)."""
    schema = Plan.model_json_schema(by_alias=True)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "rolecast plan, version 1"
    return schema
