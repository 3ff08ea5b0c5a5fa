"""A run's state, frozen, and what a run never changes (its context).

`RunState` is everything an event can change: the allocation in force and its structure, where
each task stands, the clock, the pairs a worker refused, the betas in force, the replan awaited,
the messages, the cycle of a shift and every joint's fatigue. It is a frozen value (its mappings
read-only, its fatigue arrays unwritable), so the only way to a new state is a transition
(compiler.execution.transitions): the Session, the dashboard and a replay can read it, none can
write it. `RunContext` is what a run is of and never changes: the plan, its AND/OR graph, the
team's fatigue models, the betas the plan was priced with, the cycles, the simulated worker and
its seed (both in the log's header: they decide the events) and the injected solver.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np

from compiler.andor.graph import AndOrGraph
from compiler.execution.allocation import Allocation, Replan, ReplanRequest
from compiler.execution.events import ReplayError, Status, TaskRun, WorkerSim
from compiler.execution.fatigue_track import FatigueState, RunFatigue
from compiler.execution.structure import TaskStructure
from compiler.plan.model import Plan
from compiler.solve.problem import Pin

Weights = Mapping[str, float]
"""complexity, dexterity, effort: the betas of eq. (7)."""


@dataclass(frozen=True)
class RunContext:
    """What a run is of: nothing in it changes while the run goes on."""

    plan: Plan
    graph: AndOrGraph
    fatigue: RunFatigue
    betas: Mapping[str, Weights]
    """The betas of eq. (7) the plan's costs were computed with."""
    cycles: int
    """Cycles of the plan this run carries out (a shift; 1 for one assembly)."""
    sim: WorkerSim
    seed: int
    replan: Replan | None

    @staticmethod
    def of(plan: Plan, *, sim: WorkerSim, seed: int, replan: Replan | None, cycles: int
           ) -> RunContext:
        if cycles < 1:
            raise ValueError("a run has at least one cycle")
        return RunContext(plan, plan.graph(), RunFatigue(plan, plan.fatigue_models()),
                          MappingProxyType({a: MappingProxyType(b) for a, b in
                                            plan.betas().items()}),
                          cycles, sim, seed, replan)


@dataclass(frozen=True)
class RunState:
    """Where a run stands after its last event. Only a transition makes another."""

    allocation: Allocation
    structure: TaskStructure
    runs: Mapping[str, TaskRun]
    weights: Mapping[str, Mapping[str, float]]
    """The betas in force (a what-if adopted changes them)."""
    fatigue: FatigueState
    clock: float = 0.0
    """time of the last event"""
    finished: bool = False
    forbidden: frozenset[tuple[str, str]] = frozenset()
    """(task, worker) pairs a worker declined: a replan leaves them out."""
    replan_pending: tuple[str, str] | None = None
    messages: tuple[str, ...] = ()
    cycle: int = 1
    """The cycle under way, 1-based."""
    cycle_starts: tuple[float, ...] = (0.0,)
    """When each cycle so far started."""

    # -- reading ---------------------------------------------------------------------------------

    def status(self, task: str) -> Status | None:
        run = self.runs.get(task)
        return None if run is None else run.status

    def is_blocked(self, task: str) -> bool:
        run = self.runs.get(task)
        return run is not None and run.blocked

    def agent_of(self, task: str) -> str | None:
        placed = self.allocation.tasks.get(task)
        return None if placed is None else placed[0]

    def current(self, agent: str) -> str | None:
        """The task the agent is doing (running, or waiting for a gesture)."""
        for t in self.structure.order[agent]:
            if self.runs[t].status in (Status.RUNNING, Status.AWAITING):
                return t
        return None

    def upcoming(self, agent: str) -> str | None:
        """The agent's next task not yet started, in the plan's order."""
        for t in self.structure.order[agent]:
            if self.runs[t].status is Status.PENDING:
                return t
        return None

    def busy(self, agent: str) -> tuple[str, float] | None:
        """(the task the agent is doing, when it started), or None: what its joints carry."""
        task = self.current(agent)
        if task is None:
            return None
        start = self.runs[task].start
        assert start is not None
        return task, start

    def all_done(self) -> bool:
        return all(r.status is Status.DONE for r in self.runs.values())

    def done_count(self) -> tuple[int, int]:
        done = sum(r.status is Status.DONE for r in self.runs.values())
        return done, len(self.runs)

    def pending_acks(self, task_order: Mapping[str, int]) -> list[tuple[str, str, float, int]]:
        """(task, worker, waiting since, warnings) for every gesture the run waits for."""
        out = []
        for t, run in self.runs.items():
            worker = self.structure.gesture_by.get(t)
            if run.status is Status.AWAITING and worker is not None:
                out.append((t, worker, run.end if run.end is not None else self.clock,
                            run.gestures))
        return sorted(out, key=lambda x: (x[2], task_order[x[0]]))

    def replan_request(self, costs: Mapping[str, Mapping[str, float | None]] | None = None
                       ) -> ReplanRequest:
        """Done and running work pinned as it happened; nothing new before the clock."""
        pinned: dict[str, Pin] = {}
        for t, run in self.runs.items():
            if run.status is Status.PENDING:
                continue
            assert run.start is not None
            end = run.end if run.status is Status.DONE and run.end is not None else max(
                run.start + run.duration, self.clock)
            pinned[t] = (run.agent, run.start, end)
        return ReplanRequest(pinned, self.forbidden, self.clock, costs)


def initial_state(context: RunContext, initial_fatigue: Mapping[str, np.ndarray] | None = None
                  ) -> RunState:
    """The run before its first event: the plan file's allocation, every task pending."""
    empty = Allocation((), {})
    state = RunState(
        allocation=empty, structure=TaskStructure.of(context.plan, context.graph, empty),
        runs=MappingProxyType({}),
        weights=MappingProxyType({a: MappingProxyType(dict(b)) for a, b in context.betas.items()}),
        fatigue=context.fatigue.rested(initial_fatigue))
    return with_allocation(context, state, Allocation.of_plan(context.plan))


def with_allocation(context: RunContext, state: RunState, allocation: Allocation) -> RunState:
    """`allocation` in force from now on: started work stays as it is, pending work follows it."""
    runs: dict[str, TaskRun] = {}  # the tasks kept in their order, then the new ones
    for task, run in state.runs.items():
        if task in allocation.tasks:
            runs[task] = run
        elif run.status is not Status.PENDING:
            raise ReplayError(f"a replan drops task '{task}', which has started")
    for task, (agent, start, end) in allocation.tasks.items():
        kept = runs.get(task)
        if kept is None:
            runs[task] = TaskRun(agent, end - start)
        elif kept.status is Status.PENDING:
            runs[task] = replace(kept, agent=agent, duration=end - start)
    structure = TaskStructure.of(context.plan, context.graph, allocation)
    return replace(state, allocation=allocation, structure=structure,
                   runs=MappingProxyType(runs))


def next_cycle(context: RunContext, state: RunState) -> RunState:
    """The next cycle from the clock: every task pending again, on the plan file's allocation
    with its times moved to the clock (the fatigue carries on as it is)."""
    plan = Allocation.of_plan(context.plan)
    offset = state.clock
    moved = Allocation(plan.chosen,
                       {t: (a, s + offset, e + offset) for t, (a, s, e) in plan.tasks.items()},
                       plan.cost, plan.makespan)
    fresh = replace(state, cycle=state.cycle + 1, cycle_starts=(*state.cycle_starts, offset),
                    runs=MappingProxyType({}))
    return with_allocation(context, fresh, moved)


def with_weights(state: RunState, weights: Mapping[str, Mapping[str, float]]) -> RunState:
    """The betas in force with `weights` over them (agents absent keep theirs)."""
    merged = {**state.weights, **{a: MappingProxyType(dict(b)) for a, b in weights.items()}}
    return replace(state, weights=MappingProxyType(merged))
