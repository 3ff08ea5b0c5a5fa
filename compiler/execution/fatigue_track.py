"""Fatigue along a run (eqs. 4-6): each agent's V integrated over what really happens.

While an agent does a task its joints carry the plan's torques step by step, a transport's point
by point (a robot past its steps keeps holding with its last torque; a worker rests); otherwise
they recover. V is committed at every event and recorded as a curve, so the dashboard reads the
past off the curve and integrates only the stretch since the last event.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Callable, Mapping

import numpy as np

from compiler.bodies import fatigue
from compiler.execution.team import AgentFatigue
from compiler.plan.model import Plan

Busy = Callable[[str], "tuple[str, float] | None"]
"""agent -> (the task it is doing, when it started), or None when it is idle."""


def interpolate(points: list[tuple[float, float]], t: float) -> float:
    """The curve's value at t, straight between its points, flat beyond its ends."""
    k = bisect_right(points, (t, math.inf))
    if k == 0:
        return points[0][1]
    if k >= len(points):
        return points[-1][1]
    (ta, va), (tb, vb) = points[k - 1], points[k]
    return va if tb <= ta else va + (vb - va) * (t - ta) / (tb - ta)


class FatigueTracker:
    """V of every joint of every agent, committed up to `time`, and each agent's curve."""

    def __init__(self, plan: Plan, team: Mapping[str, AgentFatigue], busy: Busy,
                 initial: Mapping[str, np.ndarray] | None = None) -> None:
        """`initial`: every agent's fatigue joints at time 0 (in the order of its parameters'
        joints); rest when not given."""
        self.plan = plan
        self.team = team
        self.busy = busy
        self.v = {a: np.zeros(len(f.params.joints)) for a, f in team.items()}
        for agent, joints in (initial or {}).items():
            given = np.asarray(joints, dtype=float)
            if given.shape != self.v[agent].shape:
                raise ValueError(f"{agent}: an initial fatigue state of {given.size} joints, "
                                 f"its model has {self.v[agent].size}")
            self.v[agent] = given
        self.time = 0.0
        self.history: dict[str, list[tuple[float, float]]] = {
            a: [(0.0, self._mean(a, self.v[a]))] for a in team}
        """agent -> (t, V) at every event so far: the curve the dashboard draws."""

    def _segments(self, agent: str, t0: float, t1: float) -> list[tuple[float, np.ndarray | None]]:
        """(end time, torque) pieces of [t0, t1]; torque None means rest."""
        doing = self.busy(agent)
        if doing is None:
            return [(t1, None)]
        task, start = doing
        joints = self.team[agent].params.joints
        steps = self.plan.task(task).costs[agent].steps
        pieces: list[tuple[float, np.ndarray | None]] = []
        edge = start
        last: np.ndarray | None = None
        # each step's constant-torque stretches, a transport's path point by point (as the cost
        # stage integrates them), so that a run on the plan's times reaches the plan's V
        stretches = [stretch for step in steps for stretch in (
            [(p.duration, p.tau) for p in step.path] or [(step.duration, step.tau)])]
        for duration, tau in stretches:
            vector = np.array([tau.get(j, 0.0) for j in joints])
            edge += duration
            last = vector
            if edge > t0:
                pieces.append((min(edge, t1), vector))
            if edge >= t1:
                return pieces
        # past its steps: a robot keeps holding with its last torque; a worker rests
        pieces.append((t1, last if not self.plan.agent(agent).is_human else None))
        return pieces

    def _integrate(self, agent: str, v: np.ndarray, t0: float, t1: float,
                   record: list[tuple[float, float]] | None) -> np.ndarray:
        params = self.team[agent].params
        t = t0
        for end, tau in self._segments(agent, t0, t1):
            if end <= t:
                continue
            if tau is None:
                v = fatigue.rest(v, end - t, params.capacity, params.recovery)
            else:
                v = fatigue.integrate(v, tau, end - t, params.capacity, params.recovery,
                                      params.threshold)
            t = end
            if record is not None:
                record.append((t, self._mean(agent, v)))
        return v

    def _mean(self, agent: str, v: np.ndarray) -> float:
        return fatigue.arm_fatigue(v, self.team[agent].arms)

    def commit(self, t: float) -> None:
        """Integrate every agent up to t (before an event changes what they do)."""
        if t <= self.time:
            return
        for agent in self.team:
            self.v[agent] = self._integrate(agent, self.v[agent], self.time, t,
                                            self.history[agent])
        self.time = t

    def joints_at(self, agent: str, t: float) -> np.ndarray:
        """V of every fatigue joint of the agent at t >= the last committed event (in the order
        of the plan's `fatigue_joints`)."""
        if t < self.time:
            raise ValueError(f"the joints' V at {t:g} s: only from {self.time:g} s on")
        return self._integrate(agent, self.v[agent], self.time, t, None)

    def at(self, agent: str, t: float) -> float:
        """The agent's V (eq. 6) at t."""
        if t <= self.time:
            return interpolate(self.history[agent], t)
        return self._mean(agent, self._integrate(agent, self.v[agent], self.time, t, None))

    def series(self, agent: str, count: int, end: float) -> list[float]:
        """V sampled at `count` evenly spaced times from 0 to `end` (the sparkline's data).

        What happened up to the last event is read off the recorded curve; only the stretch
        since then is integrated, once, with its own break points.
        """
        if count <= 1 or end <= 0:
            return [self.at(agent, end)] * max(count, 1)
        tail: list[tuple[float, float]] = []
        if end > self.time:
            self._integrate(agent, self.v[agent], self.time, end, tail)
        points = self.history[agent] + tail
        return [interpolate(points, end * k / (count - 1)) for k in range(count)]
