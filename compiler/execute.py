"""Execution: a plan carried out in simulated time, as an event-driven state machine (a Session).

Tasks become ready when their predecessors are done (stage order inside a hyperarc, the child's
last tasks before the parent's first), start on their agent in the plan's per-agent order (a
`together` group when all its tasks are ready and all its agents free), run for their duration and
finish. A robot's task finishes by itself, except at a hand-over: when the robot releases a part to
the worker (its direct successor is a human's task) or holds while the worker works (a `together`
with a human's task), it finishes on that worker's gesture, as in the paper's experiment where a
gesture releases the corner joint from the gripper. A human's task finishes only on the worker's
gesture acknowledgement.

Determinism is what makes `--resume` exact. Every change of state is an event (and so is the
clock where a run was stopped, `stop`), and one `_apply`
serves the live run and the replay of a log. Live events are a function of the state alone: an
event's time is the exact time it happens (a task's start plus its duration), never the time a UI
tick noticed it, and the simulated worker's randomness is drawn from a hash of (seed, task,
attempt, purpose), never from a sequential generator. A run resumed from any prefix of its log
therefore produces exactly the events the uninterrupted run would. A replan's event carries the
whole new assignment, so a replay never runs the solver.

The solver is injected (`Replan`), so this module imports neither it nor any UI; the view of the
plan it runs is built from the plan file's JSON (../shared/design/plan.md), the contract.
"""

from __future__ import annotations

import hashlib
import math
from bisect import bisect_right
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from enum import Enum
from typing import Any, Protocol

import numpy as np

from compiler.bodies import fatigue
from compiler.plan_view import (
    AgentInfo,
    Assignment,
    Placement,
    PlanView,
    Replan,
    ReplanRequest,
    Weights,
)

Event = dict[str, Any]
"""One line of the run log: `n` (its number), `t` (simulated s), `type`, and what it concerns."""


class EventSink(Protocol):
    """Where a Session writes each event before applying it (the run log)."""

    def append(self, event: Mapping[str, Any]) -> None: ...


class Status(str, Enum):
    PENDING = "pending"
    """not started: waiting for its predecessors, its agent, or its turn"""
    RUNNING = "running"
    AWAITING = "awaiting"
    """its duration is over; it waits for a worker's gesture"""
    DONE = "done"


@dataclass(frozen=True)
class WorkerSim:
    """The simulated worker: gestures after the nominal duration, sometimes late, sometimes not.

    Part of a run's identity (written in the log's header), because it decides the events.
    """

    enabled: bool = True
    """False with --manual: a person acknowledges."""
    delay: float = 2.0
    """s: a gesture comes up to this long after the task's nominal end (uniform)."""
    miss_rate: float = 0.05
    """Chance that a gesture is not recognised; the worker repeats it after the warning."""
    reject_rate: float = 0.0
    """Chance that the worker declines a task when it is presented."""
    timeout: float = 15.0
    """s without a gesture before the session warns."""

    def to_dict(self) -> dict[str, Any]:
        return {"enabled": self.enabled, "delay": self.delay, "miss_rate": self.miss_rate,
                "reject_rate": self.reject_rate, "timeout": self.timeout}

    @staticmethod
    def from_dict(data: Mapping[str, Any]) -> WorkerSim:
        return WorkerSim(**{k: data[k] for k in ("enabled", "delay", "miss_rate", "reject_rate",
                                                  "timeout") if k in data})


class ActionError(ValueError):
    """A person's action that does not fit the state (acknowledging a task nobody waits for)."""


class ReplayError(ValueError):
    """A logged event that does not fit the state: the log is not this plan's run."""


@dataclass
class _Run:
    agent: str
    duration: float
    status: Status = Status.PENDING
    start: float | None = None
    end: float | None = None
    attempt: int = 0
    gestures: int = 0
    """gestures tried and missed in the current wait (warnings given)"""
    gesture_base: float | None = None
    blocked: bool = False
    accepted: bool = False


_PRIORITY = {"replan": 0, "replan_failed": 0, "done": 1, "await": 1, "ack": 1, "warn": 2,
             "reject": 3, "start": 3, "end": 4}


def draw(seed: int, task: str, attempt: int, purpose: str) -> float:
    """A uniform number in [0, 1) that depends on its arguments only (no generator state)."""
    digest = hashlib.sha256(f"{seed}\x1f{task}\x1f{attempt}\x1f{purpose}".encode()).digest()
    return int.from_bytes(digest[:8], "big") / 2.0**64


class Session:
    """One execution of a plan. Drivers call `advance_to`/`step`; people call the actions."""

    def __init__(
        self,
        view: PlanView,
        *,
        sim: WorkerSim | None = None,
        seed: int = 0,
        replan: Replan | None = None,
        log: EventSink | None = None,
        on_event: Callable[[Event], None] | None = None,
    ) -> None:
        self.view = view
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
        self.weights: dict[str, Weights] = {a: dict(i.weights) for a, i in view.agents.items()}
        self.replan_pending: tuple[str, str] | None = None
        self.messages: list[str] = []
        self._next: Event | None = None
        self._runs: dict[str, _Run] = {}
        self._v = {a: np.zeros(len(i.joints)) for a, i in view.agents.items()}
        self._v_time = 0.0
        self.history: dict[str, list[tuple[float, float]]] = {a: [(0.0, 0.0)] for a in view.agents}
        self._set_assignment(view.assignment)

    # -- structure derived from the assignment ------------------------------------------------

    def _set_assignment(self, assignment: Assignment) -> None:
        self.assignment = assignment
        chosen = set(assignment.chosen)
        for task in list(self._runs):
            if task not in assignment.tasks:
                if self._runs[task].status is not Status.PENDING:
                    raise ReplayError(f"a replan drops task '{task}', which has started")
                del self._runs[task]
        for task, (agent, start, end) in assignment.tasks.items():
            run = self._runs.get(task)
            if run is None:
                self._runs[task] = _Run(agent, end - start)
            elif run.status is Status.PENDING:
                run.agent, run.duration = agent, end - start
        maker = {self.view.hyperarcs[h].makes: h for h in chosen}
        self.preds: dict[str, tuple[str, ...]] = {}
        self.groups: dict[str, tuple[str, ...]] = {}
        for name in assignment.chosen:
            arc = self.view.hyperarcs[name]
            before: list[str] = []
            for child in arc.children:
                if child in maker:
                    child_stages = self._stages(maker[child])
                    if child_stages:
                        before.extend(t for g in child_stages[-1] for t in g)
            for stage in self._stages(name):
                flat = [t for g in stage for t in g]
                for group in stage:
                    for t in group:
                        self.preds[t] = tuple(dict.fromkeys(before))
                        self.groups[t] = group
                before = flat
        self.succs: dict[str, list[str]] = {t: [] for t in self.preds}
        for t, ps in self.preds.items():
            for p in ps:
                self.succs[p].append(t)
        index = {t: self.view.tasks[t].index for t in assignment.tasks}
        self.order: dict[str, list[str]] = {a: [] for a in self.view.agents}
        for t in sorted(assignment.tasks, key=lambda t: (assignment.tasks[t][1], index[t])):
            self.order[assignment.tasks[t][0]].append(t)
        self.gesture_by: dict[str, str | None] = {t: self._gesturer(t) for t in assignment.tasks}
        self._next = None

    def _stages(self, arc_name: str) -> list[list[tuple[str, ...]]]:
        """The hyperarc's stages of groups; inferred from start times for a plan without them."""
        arc = self.view.hyperarcs[arc_name]
        if arc.stages is not None:
            return [[tuple(g) for g in s] for s in arc.stages]
        starts: dict[float, list[str]] = {}
        for t in arc.tasks:
            starts.setdefault(self.assignment.tasks[t][1], []).append(t)
        return [[tuple(starts[s])] for s in sorted(starts)]

    def _gesturer(self, task: str) -> str | None:
        """Whose gesture ends this task: its worker's, or the worker a robot hands over to."""
        agent = self.assignment.tasks[task][0]
        if self.view.agents[agent].is_human:
            return agent
        for peer in self.groups.get(task, ()):
            other = self.assignment.tasks[peer][0]
            if peer != task and self.view.agents[other].is_human:
                return other
        for after in self.succs.get(task, ()):
            other = self.assignment.tasks[after][0]
            if self.view.agents[other].is_human:
                return other
        return None

    # -- reading the state --------------------------------------------------------------------

    def status(self, task: str) -> Status | None:
        run = self._runs.get(task)
        return None if run is None else run.status

    def run_of(self, task: str) -> _Run | None:
        return self._runs.get(task)

    def is_blocked(self, task: str) -> bool:
        run = self._runs.get(task)
        return run is not None and run.blocked

    def agent_of(self, task: str) -> str | None:
        placed = self.assignment.tasks.get(task)
        return None if placed is None else placed[0]

    def current(self, agent: str) -> str | None:
        """The task the agent is doing (running, or waiting for a gesture)."""
        for t in self.order[agent]:
            if self._runs[t].status in (Status.RUNNING, Status.AWAITING):
                return t
        return None

    def upcoming(self, agent: str) -> str | None:
        """The agent's next task not yet started, in the plan's order."""
        for t in self.order[agent]:
            if self._runs[t].status is Status.PENDING:
                return t
        return None

    def pending_acks(self) -> list[tuple[str, str, float, int]]:
        """(task, worker, waiting since, warnings) for every gesture the session waits for."""
        out = []
        for t, run in self._runs.items():
            worker = self.gesture_by.get(t)
            if run.status is Status.AWAITING and worker is not None:
                out.append((t, worker, run.end if run.end is not None else self.clock,
                            run.gestures))
        return sorted(out, key=lambda x: (x[2], self.view.tasks[x[0]].index))

    def done_count(self) -> tuple[int, int]:
        done = sum(r.status is Status.DONE for r in self._runs.values())
        return done, len(self._runs)

    def projection(self) -> dict[str, tuple[float, float]]:
        """Expected (start, end) of every task from now: actual for what happened, else as early
        as predecessors, the agent's order and the clock allow (what the timeline draws)."""
        out: dict[str, tuple[float, float]] = {}
        free = {a: self.now for a in self.view.agents}
        for t, run in self._runs.items():
            if run.status is Status.DONE:
                assert run.start is not None and run.end is not None
                out[t] = (run.start, run.end)
            elif run.status is not Status.PENDING:
                assert run.start is not None
                end = max(run.start + run.duration, self.now)
                out[t] = (run.start, end)
                free[run.agent] = max(free[run.agent], end)
        position = {a: 0 for a in self.order}

        def head(agent: str) -> str | None:
            tasks = self.order[agent]
            while position[agent] < len(tasks) and tasks[position[agent]] in out:
                position[agent] += 1
            return tasks[position[agent]] if position[agent] < len(tasks) else None

        progressed = True
        while progressed:
            progressed = False
            for agent in self.order:
                task = head(agent)
                if task is None:
                    continue
                group = self.groups.get(task, (task,))
                agents = [self._runs[g].agent for g in group]
                if any(p not in out for g in group for p in self.preds[g]):
                    continue
                if any(head(a) != g for a, g in zip(agents, group, strict=True)):
                    continue
                start = max([self.now] + [out[p][1] for g in group for p in self.preds[g]]
                            + [free[a] for a in agents])
                for g, a in zip(group, agents, strict=True):
                    out[g] = (start, start + self._runs[g].duration)
                    free[a] = out[g][1]
                progressed = True
        for t in self._runs:  # a stalled plan: draw the rest after the clock
            if t not in out:
                out[t] = (self.now, self.now + self._runs[t].duration)
        return out

    # -- fatigue (eqs. 4-6) -------------------------------------------------------------------

    def _segments(self, agent: str, t0: float, t1: float) -> list[tuple[float, np.ndarray | None]]:
        """(end time, torque) pieces of [t0, t1]; torque None means rest."""
        info = self.view.agents[agent]
        task = self.current(agent)
        if task is None:
            return [(t1, None)]
        run = self._runs[task]
        assert run.start is not None
        steps = self.view.tasks[task].costs[agent].steps
        pieces: list[tuple[float, np.ndarray | None]] = []
        edge = run.start
        last: np.ndarray | None = None
        for step in steps:
            vector = np.array([step.tau.get(j, 0.0) for j in info.joints])
            edge += step.duration
            last = vector
            if edge > t0:
                pieces.append((min(edge, t1), vector))
            if edge >= t1:
                return pieces
        # past its steps: a robot keeps holding with its last torque; a worker rests
        pieces.append((t1, last if not info.is_human else None))
        return pieces

    def _integrate(self, agent: str, v: np.ndarray, t0: float, t1: float,
                   record: list[tuple[float, float]] | None) -> np.ndarray:
        info = self.view.agents[agent]
        t = t0
        for end, tau in self._segments(agent, t0, t1):
            if end <= t:
                continue
            if tau is None:
                v = fatigue.rest(v, end - t, info.capacity, info.recovery)
            else:
                v = fatigue.integrate(v, tau, end - t, info.capacity, info.recovery, info.threshold)
            t = end
            if record is not None:
                record.append((t, self._mean(info, v)))
        return v

    @staticmethod
    def _mean(info: AgentInfo, v: np.ndarray) -> float:
        if not v.size:
            return 0.0
        return max(fatigue.mean_fatigue(v[list(arm)]) for arm in info.arms if arm)

    def _commit_fatigue(self, t: float) -> None:
        if t <= self._v_time:
            return
        for agent in self.view.agents:
            self._v[agent] = self._integrate(agent, self._v[agent], self._v_time, t,
                                             self.history[agent])
        self._v_time = t

    def fatigue(self, agent: str, at: float | None = None) -> float:
        """The agent's V (eq. 6) at `at` (default: now)."""
        t = self.now if at is None else at
        info = self.view.agents[agent]
        if t <= self._v_time:
            return self._interpolate(agent, t)
        return self._mean(info, self._integrate(agent, self._v[agent], self._v_time, t, None))

    def _interpolate(self, agent: str, t: float) -> float:
        points = self.history[agent]
        k = bisect_right(points, (t, math.inf))
        if k == 0:
            return points[0][1]
        if k >= len(points):
            return points[-1][1]
        (ta, va), (tb, vb) = points[k - 1], points[k]
        return va if tb <= ta else va + (vb - va) * (t - ta) / (tb - ta)

    def fatigue_series(self, agent: str, count: int, until: float | None = None) -> list[float]:
        """V sampled at `count` evenly spaced times from 0 to `until` (the sparkline's data).

        What happened up to the last event is read off the recorded curve; only the stretch
        since then is integrated, once, with its own break points.
        """
        end = self.now if until is None else until
        if count <= 1 or end <= 0:
            return [self.fatigue(agent, end)] * max(count, 1)
        tail: list[tuple[float, float]] = []
        if end > self._v_time:
            self._integrate(agent, self._v[agent], self._v_time, end, tail)
        points = self.history[agent] + tail
        times = [p[0] for p in points]
        out = []
        for k in range(count):
            t = end * k / (count - 1)
            i = bisect_right(times, t)
            if i == 0:
                out.append(points[0][1])
            elif i >= len(points):
                out.append(points[-1][1])
            else:
                (ta, va), (tb, vb) = points[i - 1], points[i]
                out.append(va if tb <= ta else va + (vb - va) * (t - ta) / (tb - ta))
        return out

    # -- generating events --------------------------------------------------------------------

    def peek(self) -> Event | None:
        """The next event the state leads to by itself (None: waiting for a person, or over)."""
        if self._next is None and not self.finished:
            self._next = self._generate()
        return self._next

    def _generate(self) -> Event | None:
        if self.replan_pending is not None:
            return self._replan_event(*self.replan_pending)
        candidates: list[tuple[float, int, int, Event]] = []

        def offer(time: float, event: Event) -> None:
            task = event.get("task") or event.get("tasks", [""])[0]
            index = self.view.tasks[task].index if task in self.view.tasks else -1
            when = max(time, self.clock)
            candidates.append((when, _PRIORITY[event["type"]], index, {"t": when, **event}))

        for task, run in self._runs.items():
            if run.status is Status.RUNNING:
                assert run.start is not None
                due = run.start + run.duration
                kind = "done" if self.gesture_by[task] is None else "await"
                offer(due, {"type": kind, "task": task})
            elif run.status is Status.AWAITING and self.gesture_by[task] is None:
                offer(self.clock, {"type": "done", "task": task})  # a replan took the hand-over
            elif run.status is Status.AWAITING:
                self._offer_gesture(task, run, offer)
        group = self._startable()
        if group is not None:
            offer(self.clock, self._start_or_reject(group))
        if not candidates and all(r.status is Status.DONE for r in self._runs.values()):
            offer(self.clock, {"type": "end", "makespan": self.clock})
        if not candidates:
            return None
        return min(candidates, key=lambda c: c[:3])[3]

    def _offer_gesture(self, task: str, run: _Run, offer: Callable[[float, Event], None]) -> None:
        base = run.gesture_base if run.gesture_base is not None else self.clock
        worker = self.gesture_by[task]
        if self.sim.enabled:
            missed = draw(self.seed, task, run.attempt, f"miss{run.gestures}") < self.sim.miss_rate
            if not missed:
                delay = self.sim.delay * draw(self.seed, task, run.attempt, f"delay{run.gestures}")
                offer(base + delay, {"type": "ack", "task": task, "by": "sim"})
                return
        elif run.gestures > 0:
            return  # a person is at the keys: warn once, then wait
        since = run.end if run.end is not None else base
        waited = base + self.sim.timeout - since
        offer(base + self.sim.timeout, {
            "type": "warn", "task": task,
            "message": f"no gesture from {worker} for {task} after {waited:.0f} s",
        })

    def _startable(self) -> tuple[str, ...] | None:
        """The first group (in plan order) whose tasks are ready, agents free, and turn come."""
        busy = {r.agent for r in self._runs.values()
                if r.status in (Status.RUNNING, Status.AWAITING)}
        best: tuple[tuple[float, int], tuple[str, ...]] | None = None
        for agent in self.order:
            task = self.upcoming(agent)
            if task is None or agent in busy:
                continue
            group = self.groups.get(task, (task,))
            if any(self._runs[g].blocked for g in group):
                continue
            if any(self._runs[p].status is not Status.DONE for g in group for p in self.preds[g]):
                continue
            if any(self._runs[g].agent in busy or self.upcoming(self._runs[g].agent) != g
                   for g in group):
                continue
            key = (self.assignment.tasks[group[0]][1], self.view.tasks[group[0]].index)
            if best is None or key < best[0]:
                best = (key, group)
        return None if best is None else best[1]

    def _start_or_reject(self, group: tuple[str, ...]) -> Event:
        """Start the group, unless the simulated worker declines one of its tasks."""
        if self.sim.enabled and self.sim.reject_rate > 0:
            for task in group:
                run = self._runs[task]
                if self.view.agents[run.agent].is_human and not run.accepted:
                    if draw(self.seed, task, run.attempt, "reject") < self.sim.reject_rate:
                        return {"type": "reject", "task": task, "agent": run.agent, "by": "sim"}
        return {"type": "start", "tasks": list(group)}

    def _replan_event(self, task: str, agent: str) -> Event:
        """Solve the rest with the refused pair forbidden; the event keeps the whole answer."""
        if self.replan is None:
            return {"t": self.clock, "type": "replan_failed", "task": task, "agent": agent,
                    "message": "no solver is available to replan"}
        try:
            found = self.replan(self.replan_request())
        except Exception as error:  # the solver's word on an impossible request
            found, why = None, str(error).splitlines()[0] if str(error) else type(error).__name__
        else:
            why = "no plan exists without it"
        if found is None:
            return {"t": self.clock, "type": "replan_failed", "task": task, "agent": agent,
                    "message": f"cannot replan without {agent} doing {task}: {why}"}
        return {"t": self.clock, "type": "replan", "task": task, "agent": agent,
                "reason": "reject", **found.to_event()}

    def replan_request(
        self, costs: Mapping[str, Mapping[str, float | None]] | None = None
    ) -> ReplanRequest:
        """Done and running work pinned as it happened; nothing new before the clock."""
        pinned: dict[str, Placement] = {}
        for t, run in self._runs.items():
            if run.status is Status.PENDING:
                continue
            assert run.start is not None
            end = run.end if run.status is Status.DONE and run.end is not None else max(
                run.start + run.duration, self.clock)
            pinned[t] = (run.agent, run.start, end)
        return ReplanRequest(pinned, frozenset(self.forbidden), self.clock, costs)

    # -- emitting and applying ----------------------------------------------------------------

    def _emit(self, event: Event) -> Event:
        event = {"n": len(self.events), **{k: v for k, v in event.items() if k != "n"}}
        if self.log is not None:
            self.log.append(event)
        self._apply(event)
        self.events.append(event)
        if self.on_event is not None:
            self.on_event(event)
        return event

    def _apply(self, event: Event) -> None:
        """The one transition function, for live events and for a log's replay alike."""
        t = float(event["t"])
        if t < self.clock - 1e-9:
            raise ReplayError(f"event {event.get('n')} goes back in time ({t} < {self.clock})")
        self._commit_fatigue(t)
        self.clock = t
        self.now = max(self.now, t)
        self._next = None
        kind = event["type"]
        handler = getattr(self, f"_on_{kind}", None)
        if handler is None:
            raise ReplayError(f"unknown event type '{kind}'")
        handler(event)

    def _run(self, event: Event, *allowed: Status) -> _Run:
        task = event.get("task")
        run = self._runs.get(task) if isinstance(task, str) else None
        if run is None or (allowed and run.status not in allowed):
            state = "not in the plan" if run is None else run.status.value
            raise ReplayError(f"event {event.get('n')} ({event['type']}) on {task}: {state}")
        return run

    def _on_start(self, event: Event) -> None:
        for task in event["tasks"]:
            run = self._run({**event, "task": task}, Status.PENDING)
            run.status, run.start, run.attempt = Status.RUNNING, self.clock, run.attempt + 1
            run.gestures, run.gesture_base, run.end = 0, None, None

    def _on_done(self, event: Event) -> None:
        run = self._run(event, Status.RUNNING, Status.AWAITING)
        run.status, run.end = Status.DONE, self.clock

    def _on_await(self, event: Event) -> None:
        run = self._run(event, Status.RUNNING)
        run.status, run.end, run.gesture_base = Status.AWAITING, self.clock, self.clock

    def _on_ack(self, event: Event) -> None:
        run = self._run(event, Status.RUNNING, Status.AWAITING)
        run.status, run.end = Status.DONE, self.clock

    def _on_warn(self, event: Event) -> None:
        run = self._run(event, Status.AWAITING)
        run.gestures += 1
        run.gesture_base = self.clock
        self.messages.append(f"⚠ {event['message']}")

    def _on_reject(self, event: Event) -> None:
        run = self._run(event, Status.PENDING, Status.RUNNING, Status.AWAITING)
        task = event["task"]
        if run.status is not Status.PENDING:  # the group it started with goes back, too
            for peer in self.groups.get(task, (task,)):
                peer_run = self._runs[peer]
                peer_run.status, peer_run.start, peer_run.end = Status.PENDING, None, None
        else:
            run.attempt += 1
        self.forbidden.add((task, event["agent"]))
        self.replan_pending = (task, event["agent"])
        self.messages.append(f"✗ {event['agent']} declined {task}")

    def _on_replan(self, event: Event) -> None:
        self.replan_pending = None
        for agent, betas in (event.get("weights") or {}).items():
            self.weights[agent] = dict(betas)
        self._set_assignment(Assignment.from_event(event))
        self.messages.append(f"↻ replanned ({event.get('reason', 'reject')}): cost "
                             f"{_num(event.get('cost'))}, makespan {_num(event.get('makespan'))}")

    def _on_replan_failed(self, event: Event) -> None:
        self.replan_pending = None
        task, agent = event["task"], event["agent"]
        self.forbidden.discard((task, agent))
        self._runs[task].blocked = True
        self.messages.append(f"⚠ {event['message']}; {task} waits for {agent} (press a to accept)")

    def _on_accept(self, event: Event) -> None:
        run = self._run(event, Status.PENDING)
        run.blocked, run.accepted = False, True

    def _on_end(self, event: Event) -> None:
        self.finished = True
        self.messages.append(f"✓ assembly done at {self.clock:.1f} s")

    def _on_stop(self, event: Event) -> None:
        """The run was stopped here: nothing changes but the clock (set by `_apply`)."""

    # -- driving ------------------------------------------------------------------------------

    def replay(self, events: Iterable[Event]) -> None:
        """Apply a log's events without writing them again (the first half of --resume)."""
        for event in events:
            if event.get("n") != len(self.events):
                raise ReplayError(f"event numbered {event.get('n')} where {len(self.events)} "
                                  "was expected")
            self._apply(event)
            self.events.append(event)

    def step(self) -> Event | None:
        """Apply the next event, whenever it is due (the dashboard's `n`)."""
        event = self.peek()
        if event is None:
            return None
        return self._emit(event)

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
            applied.append(self._emit(event))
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
        return self._emit({"t": self.now, "type": "stop"})

    def run_to_end(self, limit: int = 1_000_000) -> None:
        """Run with the simulated worker until the end or until a person is needed."""
        for _ in range(limit):
            if self.step() is None:
                return

    # -- a person's actions -------------------------------------------------------------------

    def acknowledge(self, task: str | None = None) -> Event:
        """The worker's gesture: ends a task that waits for one (or a worker's running task)."""
        self.advance_to(self.now)
        if task is None:
            waiting = self.pending_acks()
            if waiting:
                task = waiting[0][0]
            else:
                running = [t for t, r in self._runs.items() if r.status is Status.RUNNING
                           and self.view.agents[r.agent].is_human]
                blocked = [t for t, r in self._runs.items() if r.blocked]
                if not running and not blocked:
                    raise ActionError("no task waits for a gesture")
                task = (running or blocked)[0]
        run = self._runs.get(task)
        if run is None:
            raise ActionError(f"{task} is not in the plan being run")
        if run.blocked:
            event = self._emit({"t": self.now, "type": "accept", "task": task, "by": "manual"})
        elif run.status is Status.AWAITING and self.gesture_by[task] is not None:
            event = self._emit({"t": self.now, "type": "ack", "task": task, "by": "manual"})
        elif run.status is Status.RUNNING and self.view.agents[run.agent].is_human:
            event = self._emit({"t": self.now, "type": "ack", "task": task, "by": "manual"})
        else:
            raise ActionError(f"{task} does not wait for a gesture ({run.status.value})")
        self.advance_to(self.now)
        return event

    def reject(self, task: str | None = None) -> Event:
        """The worker declines a task of theirs: replan the rest with it forbidden to them."""
        self.advance_to(self.now)
        if task is None:
            workers = [a for a, i in self.view.agents.items() if i.is_human]
            mine = [self.current(a) for a in workers] + [self.upcoming(a) for a in workers]
            found = [t for t in mine if t is not None]
            if not found:
                raise ActionError("no worker has a task to decline")
            task = found[0]
        run = self._runs.get(task)
        if run is None or run.status is Status.DONE:
            raise ActionError(f"{task} is not a task still to do")
        if not self.view.agents[run.agent].is_human:
            raise ActionError(f"{task} is {run.agent}'s, a robot's: only a worker declines")
        if self.replan_pending is not None:
            raise ActionError("a replan is already under way")
        event = self._emit({"t": self.now, "type": "reject", "task": task, "agent": run.agent,
                            "by": "manual"})
        self.advance_to(self.now)  # the replan and whatever it lets start, at once
        return event

    def what_if(self, weights: Mapping[str, Mapping[str, float]]) -> Assignment | None:
        """The rest of the plan with other betas (eq. 7), without changing anything yet."""
        if self.replan is None:
            return None
        merged = {**self.weights, **{a: dict(w) for a, w in weights.items()}}
        return self.replan(self.replan_request(self.view.reweighted_costs(merged)))

    def adopt(self, assignment: Assignment, weights: Mapping[str, Mapping[str, float]]) -> Event:
        """Run the what-if's answer from now on (logged whole, like any replan)."""
        self.advance_to(self.now)
        if self.finished:
            raise ActionError("the run is over")
        for task, run in self._runs.items():
            placed = assignment.tasks.get(task)
            if run.status is not Status.PENDING and (placed is None or placed[0] != run.agent):
                raise ActionError(f"the run has moved on ({task} has started): solve again")
        return self._emit({"t": self.now, "type": "replan", "reason": "what-if",
                           "weights": {a: dict(w) for a, w in weights.items()},
                           **assignment.to_event()})

    def costs_now(self, task: str) -> dict[str, float | None]:
        """c(w, task) for every agent with the weights in force (after any what-if)."""
        info = self.view.tasks[task]
        return {a: terms.reweighted(self.weights[a]) for a, terms in info.costs.items()}


def _num(value: object) -> str:
    return f"{float(value):.3f}" if isinstance(value, int | float) else "-"


__all__ = [
    "ActionError", "Event", "EventSink", "Replan", "ReplanRequest", "ReplayError", "Session",
    "Status", "WorkerSim", "draw",
]
