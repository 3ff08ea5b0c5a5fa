"""The shift file built as the shift runs: its cycles, its breaks, V along it, the warnings.

V along the shift (the `curve`) is exact where it changes under load (every segment's end, from
the cost stage's own track) and sampled at most REST_SAMPLE s apart where the agent rests (an
exponential decay, eq. 5 with no load), so a chart drawn from it is the model's, not a sketch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from compiler.cost.analysis import Analysis
from compiler.plan.model import SpecRef
from compiler.shift.clock import TakenBreak
from compiler.shift.cycle import Outcome, State, Team
from compiler.shift.model import (
    AgentSummary,
    Shift,
    ShiftAgent,
    ShiftBreak,
    ShiftBreakRule,
    ShiftCycle,
    ShiftJoint,
    ShiftProfile,
    ShiftSegment,
    ShiftSettings,
    ShiftSummary,
)

if TYPE_CHECKING:
    from compiler.shift.simulate import ShiftRequest

REST_SAMPLE = 60.0
"""s: the longest stretch of rest between two points of the curve."""


class ShiftRecorder:
    """Collects what the shift file holds, cycle after cycle."""

    def __init__(self, analysis: Analysis, team: Team, request: ShiftRequest) -> None:
        self.analysis = analysis
        self.team = team
        self.request = request
        self.cycles: list[ShiftCycle] = []
        self.breaks: list[ShiftBreak] = []
        self.curve: dict[str, list[list[float]]] = {a: [[0.0, 0.0]] for a in team.params}
        self.warnings: list[str] = []
        self.stopped: str | None = None
        self._warned: set[tuple[str, str]] = set()
        self._used: dict[tuple[str, str, tuple[str, ...]], None] = {}

    # -- along the shift ------------------------------------------------------------------------

    def _point(self, agent: str, t: float, joints: np.ndarray) -> None:
        point = [round(t, 3), round(self.team.V(agent, joints), 6)]
        if self.curve[agent][-1] != point:
            self.curve[agent].append(point)

    def _rest(self, agent: str, joints: np.ndarray, t0: float, t1: float,
              marks: Sequence[float] = ()) -> None:
        """Points of the curve while the agent rests from t0 to t1 (t1 included)."""
        if t1 <= t0:
            return
        steps = max(1, math.ceil((t1 - t0) / REST_SAMPLE))
        times = sorted({t0 + (t1 - t0) * k / steps for k in range(1, steps + 1)}
                       | {m for m in marks if t0 < m < t1})
        for t in times:
            self._point(agent, t, self.team.rest(agent, joints, t - t0))

    def between(self, state: State, ended: float, start: float,
                taken: Sequence[TakenBreak]) -> State:
        """The rest from one cycle's end to the next one's start, through the breaks taken:
        the state the next cycle starts with."""
        for b in taken:
            self.breaks.append(ShiftBreak(start=b.start, end=b.end, rule=str(b.rule)))
        marks = [t for b in taken for t in (b.start, b.end)]
        for agent, joints in state.items():
            self._rest(agent, joints, ended, start, marks)
        return self.team.rest_all(state, start - ended)

    def along(self, outcome: Outcome, start: float) -> None:
        """The curve through a cycle that started at `start` (shift time)."""
        for agent in self.team.params:
            track = outcome.tracks.get(agent) or [(0.0, outcome.start[agent])]
            starts = {a.start for a in outcome.solution.assignment.values()
                      if a.agent == agent}
            at, joints = track[0]
            for t, after in track[1:]:
                if t in starts and t > at:
                    self._rest(agent, joints, start + at, start + t)
                else:
                    self._point(agent, start + t, after)
                at, joints = t, after
            self._rest(agent, joints, start + at, start + outcome.makespan)
        for task, a in outcome.solution.assignment.items():
            self._used[(task, a.agent, tuple(outcome.cost_of(task).tcps))] = None

    # -- cycles and what to warn about ----------------------------------------------------------

    def _warn(self, key: tuple[str, str], message: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.warnings.append(message)

    def cycle(self, record: ShiftCycle) -> None:
        self.cycles.append(record)
        for agent, v in record.V_start.items():
            if v >= self.request.near_one:
                self._warn((agent, "near one"), (
                    f"{agent} starts cycle {record.index} with V = {v:.3f}: it no longer "
                    "recovers between cycles (eq. 4 saturates at 1), so this allocation is not "
                    "sustainable"))
        for task in record.tasks:
            if task.cost is None:
                self._warn((task.agent, "infinite"), (
                    f"cycle {record.index}: {task.task} is beyond {task.agent} "
                    f"({task.reason}): the allocation is not sustainable"))

    def stop(self, reason: str) -> None:
        self.stopped = reason
        self.warnings.append(f"the shift stops: {reason}")

    # -- the file -------------------------------------------------------------------------------

    def _agents(self) -> list[ShiftAgent]:
        out = []
        for name, params in self.team.params.items():
            r = params.recovery
            joints = [ShiftJoint(name=j, capacity=float(c), threshold=float(th),
                                 recovery_time=float(c) / r if r > 0 else None)
                      for j, c, th in zip(params.joints, params.capacity, params.threshold,
                                          strict=True)]
            arms = {tcp: [params.joints[k] for k in index]
                    for tcp, index in self.team.arms[name].items()}
            kind = self.analysis.spec.agents[name].kind
            out.append(ShiftAgent(name=name, kind=kind, recovery=r, joints=joints, arms=arms))
        return out

    def _profiles(self) -> list[ShiftProfile]:
        """The plan's step torques of every (task, agent, hand) a cycle used: eq. (4)'s input."""
        builder = self.analysis.builder
        out = []
        for task, agent, tcps in self._used:
            option = next(o for o in builder.options[(task, agent)] if o.tcps == tcps)
            segments: list[ShiftSegment] = []
            for step in option.steps:
                if step.path:
                    segments.extend(ShiftSegment(duration=p.duration, tau=dict(p.tau))
                                    for p in step.path)
                else:
                    segments.append(ShiftSegment(duration=step.duration, tau=dict(step.tau)))
            out.append(ShiftProfile(
                task=task, agent=agent, hand=builder.hand_of(builder.spec.agents[agent], option),
                tcps=list(tcps), segments=segments))
        return out

    def _summary(self, wall_s: float) -> ShiftSummary:
        cycles = self.cycles
        duration = cycles[-1].end if cycles else 0.0
        per_agent = {}
        for agent in self.team.params:
            ends = [c.V[agent] for c in cycles]
            per_agent[agent] = AgentSummary(
                peak=max([c.peak[agent] for c in cycles], default=0.0),
                mean=math.fsum(ends) / len(ends) if ends else 0.0,
                end=ends[-1] if ends else 0.0)
        return ShiftSummary(
            cycles_requested=self.request.cycles, cycles_completed=len(cycles),
            duration=duration,
            throughput_per_hour=len(cycles) / (duration / 3600.0) if duration > 0 else 0.0,
            V=per_agent, changes=sum(c.changed for c in cycles),
            missed_takt=[c.index for c in cycles if c.takt_missed],
            warnings=list(self.warnings), stopped=self.stopped, wall_s=wall_s)

    def shift(self, wall_s: float) -> Shift:
        spec, request = self.analysis.spec, self.request
        settings = spec.settings
        return Shift(
            spec=SpecRef(path=spec.path, sha256=spec.sha256),
            settings=ShiftSettings(
                cycles=request.cycles, takt=request.takt, breaks=request.breaks_text,
                break_rules=[ShiftBreakRule(kind=r.kind, time=r.time, duration=r.duration)
                             for r in request.breaks],
                adapt=request.adapt, threshold=request.threshold, near_one=request.near_one,
                solver=settings.solver, seed=settings.seed,
                time_limit=request.time_limit or settings.time_limit),
            agents=self._agents(), profiles=self._profiles(), breaks=self.breaks,
            cycles=self.cycles, curve=self.curve, summary=self._summary(wall_s))
