"""Execution: a plan carried out in simulated time, as an event-driven state machine (a Session).

A Session holds a run's state: the allocation in force and its structure (structure.py), where
each task stands (events.py), every agent's fatigue (fatigue_track.py). It changes only through
events: the next one the state leads to by itself (clockwork.py), a person's action, or a
replan (replanning.py); one transition function (transitions.py) applies each, live or replayed.

Determinism is what makes `--resume` exact. Every change of state is an event (and so is the
clock where a run was stopped, `stop`), and one transition function serves the live run and the
replay of a log. A replan's event carries the whole new allocation, so a replay never runs the
solver. The solver is injected (`Replan`), so this package imports neither it nor any UI; the
plan it runs is the plan file's model (compiler.plan.model), the contract.

A shift (`rolecast run --shift N`) is N cycles of the plan in one Session: when every task of a
cycle is done, a `cycle` event starts the next one at that moment with the plan file's
allocation again (its times moved to the cycle's start), and the fatigue tracker carries every
joint's V across, recovering while an agent waits; the last cycle ends with `end`. The log holds
the `cycle` events like any other, so a resume continues the shift where it was cut.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping

import numpy as np

from compiler.execution import actions, audit, clockwork, transitions
from compiler.execution.allocation import Allocation, Replan, ReplanRequest
from compiler.execution.events import (
    ActionError,
    Event,
    EventSink,
    ReplayError,
    Status,
    TaskRun,
    WorkerSim,
    draw,
)
from compiler.execution.fatigue_track import FatigueTracker
from compiler.execution.structure import TaskStructure
from compiler.execution.team import Weights, betas_of, team_of
from compiler.plan.graph import graph_of
from compiler.plan.model import Plan
from compiler.solve.problem import Pin


class Session:
    """One execution of a plan. Drivers call `advance_to`/`step`; people call the actions."""

    def __init__(
        self,
        plan: Plan,
        *,
        sim: WorkerSim | None = None,
        seed: int = 0,
        replan: Replan | None = None,
        log: EventSink | None = None,
        on_event: Callable[[Event], None] | None = None,
        name: str = "plan",
        cycles: int = 1,
        initial_fatigue: Mapping[str, np.ndarray] | None = None,
    ) -> None:
        if cycles < 1:
            raise ValueError("a run has at least one cycle")
        self.plan = plan
        self.name = name
        """How the dashboard names the run (the plan file's name)."""
        self.graph = graph_of(plan)
        self.sim = sim or WorkerSim()
        self.seed = seed
        self.replan = replan
        self.log = log
        self.on_event = on_event
        self.events: list[Event] = []
        self.clock = 0.0
        """time of the last event"""
        self.now = 0.0
        """the driver's simulated time (>= clock)"""
        self.finished = False
        self.forbidden: set[tuple[str, str]] = set()
        self.betas: dict[str, Weights] = betas_of(plan)
        """The betas of eq. (7) the plan's costs were computed with."""
        self.weights: dict[str, Weights] = {a: dict(b) for a, b in self.betas.items()}
        """The betas in force (a what-if adopted changes them)."""
        self.replan_pending: tuple[str, str] | None = None
        self.messages: list[str] = []
        self.runs: dict[str, TaskRun] = {}
        self._next: Event | None = None
        self.cycles = cycles
        """Cycles of the plan this run carries out (a shift; 1 for one assembly)."""
        self.cycle = 1
        """The cycle under way, 1-based."""
        self.cycle_starts: list[float] = [0.0]
        """When each cycle so far started."""
        self.fatigue_track = FatigueTracker(plan, team_of(plan), self._busy, initial_fatigue)
        self.history = self.fatigue_track.history
        self.set_allocation(Allocation.of_plan(plan))

    # -- the allocation in force and its structure ----------------------------------------------

    def set_allocation(self, allocation: Allocation) -> None:
        """Run `allocation` from now on: started work stays as it is, pending work follows it."""
        self.allocation = allocation
        for task in list(self.runs):
            if task not in allocation.tasks:
                if self.runs[task].status is not Status.PENDING:
                    raise ReplayError(f"a replan drops task '{task}', which has started")
                del self.runs[task]
        for task, (agent, start, end) in allocation.tasks.items():
            run = self.runs.get(task)
            if run is None:
                self.runs[task] = TaskRun(agent, end - start)
            elif run.status is Status.PENDING:
                run.agent, run.duration = agent, end - start
        structure = TaskStructure.of(self.plan, self.graph, allocation)
        self.preds, self.succs, self.groups = structure.preds, structure.succs, structure.groups
        self.order, self.gesture_by = structure.order, structure.gesture_by
        self.structure = structure
        self._next = None

    def next_cycle(self) -> None:
        """Start the next cycle now: every task pending again, on the plan file's allocation
        with its times moved to the clock (the fatigue tracker carries on as it is)."""
        plan = Allocation.of_plan(self.plan)
        offset = self.clock
        self.cycle += 1
        self.cycle_starts.append(offset)
        self.runs = {}
        self.set_allocation(Allocation(
            plan.chosen, {t: (a, s + offset, e + offset) for t, (a, s, e) in plan.tasks.items()},
            plan.cost, plan.makespan))

    def forget_next(self) -> None:
        """The state changed: the next event is to be found again."""
        self._next = None

    # -- reading the state ----------------------------------------------------------------------

    def status(self, task: str) -> Status | None:
        run = self.runs.get(task)
        return None if run is None else run.status

    def run_of(self, task: str) -> TaskRun | None:
        return self.runs.get(task)

    def is_blocked(self, task: str) -> bool:
        run = self.runs.get(task)
        return run is not None and run.blocked

    def agent_of(self, task: str) -> str | None:
        placed = self.allocation.tasks.get(task)
        return None if placed is None else placed[0]

    def current(self, agent: str) -> str | None:
        """The task the agent is doing (running, or waiting for a gesture)."""
        for t in self.order[agent]:
            if self.runs[t].status in (Status.RUNNING, Status.AWAITING):
                return t
        return None

    def _busy(self, agent: str) -> tuple[str, float] | None:
        task = self.current(agent)
        if task is None:
            return None
        start = self.runs[task].start
        assert start is not None
        return task, start

    def upcoming(self, agent: str) -> str | None:
        """The agent's next task not yet started, in the plan's order."""
        for t in self.order[agent]:
            if self.runs[t].status is Status.PENDING:
                return t
        return None

    def pending_acks(self) -> list[tuple[str, str, float, int]]:
        """(task, worker, waiting since, warnings) for every gesture the session waits for."""
        out = []
        for t, run in self.runs.items():
            worker = self.gesture_by.get(t)
            if run.status is Status.AWAITING and worker is not None:
                out.append((t, worker, run.end if run.end is not None else self.clock,
                            run.gestures))
        return sorted(out, key=lambda x: (x[2], self.plan.task_order[x[0]]))

    def done_count(self) -> tuple[int, int]:
        done = sum(r.status is Status.DONE for r in self.runs.values())
        return done, len(self.runs)

    def projection(self) -> dict[str, tuple[float, float]]:
        """Expected (start, end) of every task from now (what the timeline draws)."""
        return self.structure.projection(self.runs, self.now)

    def fatigue(self, agent: str, at: float | None = None) -> float:
        """The agent's V (eq. 6) at `at` (default: now)."""
        return self.fatigue_track.at(agent, self.now if at is None else at)

    def fatigue_series(self, agent: str, count: int, until: float | None = None) -> list[float]:
        """V sampled at `count` evenly spaced times from 0 to `until` (the sparkline's data)."""
        return self.fatigue_track.series(agent, count, self.now if until is None else until)

    def costs_now(self, task: str) -> dict[str, float | None]:
        """c(w, task) for every agent with the weights in force (after any what-if)."""
        from compiler.cost.weights import reweighted

        return {a: reweighted(cost, self.betas[a], self.weights[a])
                for a, cost in self.plan.task(task).costs.items()}

    # -- events ---------------------------------------------------------------------------------

    def peek(self) -> Event | None:
        """The next event the state leads to by itself (None: waiting for a person, or over)."""
        if self._next is None and not self.finished:
            self._next = clockwork.next_event(self)
        return self._next

    def emit(self, event: Event) -> Event:
        """Log an event, then apply it (the log never lags the state)."""
        event = {"n": len(self.events), **{k: v for k, v in event.items() if k != "n"}}
        if self.log is not None:
            self.log.append(event)
        transitions.apply(self, event)
        self.events.append(event)
        if self.on_event is not None:
            self.on_event(event)
        return event

    def replay(self, events: Iterable[Event]) -> None:
        """Apply a log's events without writing them again (the first half of --resume); each
        is first checked to be one this run can make there (compiler.execution.audit)."""
        for event in events:
            if event.get("n") != len(self.events):
                raise ReplayError(f"event numbered {event.get('n')} where {len(self.events)} "
                                  "was expected")
            problem = audit.logged_event_problem(self, event)
            if problem is not None:
                raise ReplayError(f"event {event['n']} ({event.get('type')}): {problem}")
            transitions.apply(self, event)
            self.events.append(event)

    def replan_request(
        self, costs: Mapping[str, Mapping[str, float | None]] | None = None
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
        return ReplanRequest(pinned, frozenset(self.forbidden), self.clock, costs)

    # -- driving --------------------------------------------------------------------------------

    def step(self) -> Event | None:
        """Apply the next event, whenever it is due (the dashboard's `n`)."""
        event = self.peek()
        if event is None:
            return None
        return self.emit(event)

    def advance_to(self, t: float, *, until_replan: bool = False) -> list[Event]:
        """Apply every event due by `t` and move the clock there.

        With `until_replan`, stop before a replan (the clock stays at the rejection) so that a
        dashboard can run the solver in a thread; the next call carries on.
        """
        applied: list[Event] = []
        while True:
            if until_replan and self.replan_pending is not None:
                return applied
            event = self.peek()
            if event is None or event["t"] > t:
                break
            applied.append(self.emit(event))
        if not self.finished:
            self.now = max(self.now, t)
        return applied

    def stop(self) -> Event | None:
        """Log where the driver's clock stands, before the run is left (the dashboard's `q`).

        Between events the clock runs on unlogged: stopped 14 s into a 30 s task, a log without
        this event resumes at the task's start, and the 14 s the dashboard showed are lost. The
        `stop` event carries the time to the log; replaying it moves the clock there, and since
        every event due by then was applied first, the events after it are the ones the
        uninterrupted run has (a stop only adds itself). Nothing is logged when the clock has not
        moved since the last event, the run is over, or a replan is pending (the clock waits at
        the rejection until the solver answers).
        """
        if self.finished or self.replan_pending is not None:
            return None
        self.advance_to(self.now, until_replan=True)
        if self.finished or self.replan_pending is not None or self.now <= self.clock + 1e-9:
            return None
        return self.emit({"t": self.now, "type": "stop"})

    def run_to_end(self, limit: int = 1_000_000) -> None:
        """Run with the simulated worker until the end or until a person is needed."""
        for _ in range(limit):
            if self.step() is None:
                return

    # -- a person's actions (compiler.execution.actions) ---------------------------------------

    def acknowledge(self, task: str | None = None) -> Event:
        """The worker's gesture: ends a task that waits for one (or a worker's running task)."""
        return actions.acknowledge(self, task)

    def reject(self, task: str | None = None) -> Event:
        """The worker declines a task of theirs: replan the rest with it forbidden to them."""
        return actions.reject(self, task)

    def what_if(self, weights: Mapping[str, Mapping[str, float]]) -> Allocation | None:
        """The rest of the plan with other betas (eq. 7), without changing anything yet."""
        return actions.what_if(self, weights)

    def adopt(self, allocation: Allocation, weights: Mapping[str, Mapping[str, float]]) -> Event:
        """Run the what-if's answer from now on (logged whole, like any replan)."""
        return actions.adopt(self, allocation, weights)


__all__ = [
    "ActionError", "Allocation", "Event", "EventSink", "Replan", "ReplanRequest", "ReplayError",
    "Session", "Status", "WorkerSim", "draw",
]
