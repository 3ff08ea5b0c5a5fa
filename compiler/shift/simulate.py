"""A shift: N cycles of one assembly, the team's fatigue carried from cycle to cycle.

Each cycle starts from the joints' V the last one ended with, rested over the time between them
(an idle takt, a break: compiler.shift.clock). How the allocation follows that fatigue is the
`adapt` mode:

- `never`: the first cycle's plan, the same tasks on the same agents at the same times, all
  shift; only its costs and V change, carried from each cycle's state.
- `cycle`: every cycle solved again (CP-SAT, through compiler.pipeline.solve_analysis) from
  the state it starts in, its costs carried along its own schedule from that state.
- `threshold V`: the plan in force is kept while no agent's V would pass V during the next
  cycle with it; when one would, the cycle is solved again from its state.

Whenever a cycle's allocation differs from the one before, each task that changed agent is kept
with the comparison that moved it: its cost on the old agent had the old plan been kept from
this state, against its cost on the new one.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from compiler.base import defaults
from compiler.base.choices import AdaptMode
from compiler.cost.analysis import Analysis
from compiler.pipeline import solve_analysis
from compiler.shift.breaks import BreakRule
from compiler.shift.clock import ShiftClock
from compiler.shift.cycle import Outcome, State, Team, carry_out
from compiler.shift.model import Shift, ShiftCycle, ShiftMove, ShiftSolver, ShiftTask
from compiler.shift.records import ShiftRecorder
from compiler.solve.errors import NoFeasiblePlan

CycleProgress = Callable[[int, int], None]
"""progress(cycles done, cycles asked for)"""


@dataclass(frozen=True)
class ShiftRequest:
    """What `rolecast shift` was asked for."""

    cycles: int
    takt: float | None = None
    breaks: tuple[BreakRule, ...] = ()
    breaks_text: str | None = None
    adapt: AdaptMode = defaults.SHIFT_ADAPT
    threshold: float | None = None
    """The V of `adapt threshold`."""
    time_limit: float | None = None
    """s per solve (default: the spec's)."""
    near_one: float = defaults.SHIFT_NEAR_ONE

    def __post_init__(self) -> None:
        if self.cycles < 1:
            raise ValueError("a shift has at least one cycle")
        if (self.adapt == "threshold") != (self.threshold is not None):
            raise ValueError("a threshold goes with adapt 'threshold', and only with it")
        if self.threshold is not None and not 0.0 < self.threshold < 1.0:
            raise ValueError("the threshold is a V between 0 and 1")


@dataclass(frozen=True)
class Decision:
    outcome: Outcome
    solved: bool
    why: str
    kept: Outcome | None
    """The previous plan carried from this cycle's state (None for the first cycle)."""
    wall_s: float = 0.0


class _Stop(Exception):
    """No allocation exists from the team's fatigue: the shift ends here."""


def run_shift(analysis: Analysis, request: ShiftRequest,
              progress: CycleProgress | None = None) -> Shift:
    """Simulate the shift; every cycle's allocation through the project's solve entry point."""
    began = time.perf_counter()
    team = Team.of(analysis)
    clock = ShiftClock(request.takt, request.breaks)
    recorder = ShiftRecorder(analysis, team, request)
    state = team.rested()
    previous: Outcome | None = None
    ended = 0.0
    for index in range(1, request.cycles + 1):
        start, taken = clock.next_start()
        state = recorder.between(state, ended, start, taken)
        try:
            decision = _decide(analysis, team, request, index, previous, state)
        except _Stop as stop:
            recorder.stop(f"cycle {index} has no feasible allocation from the team's fatigue "
                          f"at its start: {stop}")
            break
        outcome = decision.outcome
        ended = start + outcome.makespan
        clock.cycle_ran(start, ended)
        recorder.cycle(_record(team, request, index, start, decision, previous))
        recorder.along(outcome, start)
        state = outcome.end
        previous = outcome
        if progress is not None:
            progress(index, request.cycles)
    return recorder.shift(time.perf_counter() - began)


def _solve(analysis: Analysis, team: Team, request: ShiftRequest, state: State
           ) -> tuple[Outcome, float]:
    began = time.perf_counter()
    try:
        solution = solve_analysis(analysis, initial_fatigue=state, time_limit=request.time_limit)
    except NoFeasiblePlan as error:
        first = error.diagnostics[0].message if error.diagnostics else "no feasible plan"
        raise _Stop(first) from None
    return carry_out(analysis, team, solution, state), time.perf_counter() - began


def _decide(analysis: Analysis, team: Team, request: ShiftRequest, index: int,
            previous: Outcome | None, state: State) -> Decision:
    if previous is None:
        outcome, wall = _solve(analysis, team, request, state)
        return Decision(outcome, True, "the first cycle, solved from rest", None, wall)
    kept = carry_out(analysis, team, previous.solution, state)
    if request.adapt == "never":
        return Decision(kept, False, "adapt never: the first cycle's plan", kept)
    if request.adapt == "threshold":
        assert request.threshold is not None
        peaks = {a: kept.peak(team, a) for a in team.params}
        over = {a: v for a, v in peaks.items() if v > request.threshold}
        if not over:
            top = max(peaks, key=lambda a: (peaks[a], a))
            return Decision(kept, False, f"plan kept: every V stays at or under "
                            f"{request.threshold:g} with it (the highest, {top}'s, "
                            f"{peaks[top]:.3f})", kept)
        words = ", ".join(f"{a}'s to {v:.3f}" for a, v in sorted(over.items()))
        outcome, wall = _solve(analysis, team, request, state)
        return Decision(outcome, True, f"solved again: with the plan kept V would rise over "
                        f"{request.threshold:g} ({words})", kept, wall)
    outcome, wall = _solve(analysis, team, request, state)
    return Decision(outcome, True, "solved again from the team's fatigue at the cycle's start",
                    kept, wall)


def _record(team: Team, request: ShiftRequest, index: int, start: float, decision: Decision,
            previous: Outcome | None) -> ShiftCycle:
    outcome, kept = decision.outcome, decision.kept
    allocation = outcome.allocation
    changed = previous is not None and allocation != previous.allocation
    moves: list[ShiftMove] = []
    if changed and previous is not None and kept is not None:
        before = previous.allocation
        for task, agent in allocation.items():
            old = before.get(task)
            if old is None or old == agent:
                continue
            was, now = kept.cost_of(task, old), outcome.cost_of(task)
            moves.append(ShiftMove.model_validate({
                "task": task, "from": old, "to": agent, "kept_cost": was.total,
                "new_cost": now.total, "kept_V": was.V, "new_V": now.V,
                "why": (f"kept on {old} it would cost {_cost(was.total)} (V {was.V:.3f} at its "
                        f"end); on {agent} it costs {_cost(now.total)} (V {now.V:.3f})"
                        + _dearer(was.total, now.total))}))
    tasks = []
    for task, a in sorted(outcome.solution.assignment.items(),
                          key=lambda kv: (kv[1].start, kv[0])):
        cost = outcome.cost_of(task)
        tasks.append(ShiftTask(task=task, agent=a.agent, hand=cost.hand, tcps=list(cost.tcps),
                               start=start + a.start,
                               end=start + a.end, cost=cost.total, V=cost.V,
                               reason=cost.reason if cost.total is None else None))
    infinite = outcome.infinite()
    reason = "; ".join(f"{t} on {a}: {why}" for t, a, why in infinite) or None
    why = decision.why
    if changed and kept is not None:
        why += (f"; {len(moves)} task{'s' if len(moves) != 1 else ''} moved, the cycle costs "
                f"{_cost(outcome.cost)} against {_cost(kept.cost)} with the plan kept")
    solver = outcome.solution
    return ShiftCycle(
        index=index, start=start, end=start + outcome.makespan, makespan=outcome.makespan,
        allocation=allocation, tasks=tasks, cost=outcome.cost, reason=reason,
        V={a: team.V(a, v) for a, v in outcome.end.items()},
        V_start={a: team.V(a, v) for a, v in outcome.start.items()},
        peak={a: outcome.peak(team, a) for a in team.params},
        joints={a: [float(x) for x in v] for a, v in outcome.end.items()},
        changed=changed, solved=decision.solved, why=why,
        kept_cost=kept.cost if (kept is not None and decision.solved) else None,
        moves=moves,
        takt_missed=request.takt is not None and outcome.makespan > request.takt + 1e-9,
        solver=ShiftSolver(status=solver.status, iterations=solver.iterations,
                           converged=solver.converged, wall_s=decision.wall_s)
        if decision.solved else None,
    )


def _dearer(kept: float | None, new: float | None) -> str:
    """When a moved task costs more on its new agent: what the move buys instead."""
    if new is None or (kept is not None and new <= kept):
        return ""
    return ("; dearer on its own, but the cycle is cheaper: the rest it gives its old agent "
            "lowers the cost of its other tasks")


def _cost(value: float | None) -> str:
    return "∞" if value is None else f"{value:.3f}"
