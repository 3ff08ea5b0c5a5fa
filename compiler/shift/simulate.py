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

With `min_saving` (hysteresis), a solved plan replaces the plan in force only when it saves at
least that fraction of the kept plan's cost from this cycle's state: a near tie does not move a
task back and forth every cycle.

Whenever a cycle's allocation differs from the one before, each task that changed agent is kept
with the comparison that moved it: its cost on the old agent had the old plan been kept from
this state, against its cost on the new one; so is each node of the AND/OR graph now made by
another alternative (a route change, compiler.shift.routes). With `cycle` or `threshold` the
same shift is also run with `never` (the first plan kept, no solve after the first), so that
what adapting bought is set against what it cost (`summary.never`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from compiler.base import defaults
from compiler.base.choices import AdaptMode
from compiler.cost.analysis import Analysis
from compiler.pipeline import solve_analysis
from compiler.shift.breaks import BreakRule
from compiler.shift.clock import ShiftClock
from compiler.shift.cycle import Outcome, State, Team, carry_out
from compiler.shift.model import (
    Shift,
    ShiftComparison,
    ShiftCycle,
    ShiftMove,
    ShiftSolver,
    ShiftTask,
)
from compiler.shift.records import ShiftRecorder
from compiler.shift.routes import route_changes
from compiler.solve.errors import NoFeasiblePlan
from compiler.solve.solution import Solution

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
    min_saving: float = 0.0
    """A solved plan is adopted only when it saves at least this fraction of the cost of the
    plan in force (from the cycle's state); 0: whenever it differs."""

    def __post_init__(self) -> None:
        if self.cycles < 1:
            raise ValueError("a shift has at least one cycle")
        if (self.adapt == "threshold") != (self.threshold is not None):
            raise ValueError("a threshold goes with adapt 'threshold', and only with it")
        if self.threshold is not None and not 0.0 < self.threshold < 1.0:
            raise ValueError("the threshold is a V between 0 and 1")
        if not 0.0 <= self.min_saving < 1.0:
            raise ValueError("the least saving is a fraction from 0 up to 1 (not included)")


@dataclass(frozen=True)
class Decision:
    outcome: Outcome
    solved: bool
    why: str
    kept: Outcome | None
    """The previous plan carried from this cycle's state (None for the first cycle)."""
    wall_s: float = 0.0
    solve: Solution | None = None
    """This cycle's solve (None: none ran); with a plan declined, not `outcome`'s."""
    declined: Outcome | None = None
    """The solved plan turned down for saving less than `min_saving`."""


class _Stop(Exception):
    """No allocation exists from the team's fatigue: the shift ends here."""


def run_shift(analysis: Analysis, request: ShiftRequest,
              progress: CycleProgress | None = None) -> Shift:
    """Simulate the shift; every cycle's allocation through the project's solve entry point.
    Adapting (`cycle`, `threshold`), the same shift with the first plan kept is run too, and
    its cost, throughput and peaks kept beside the shift's (`summary.never`)."""
    began = time.perf_counter()
    team = Team.of(analysis)
    recorder, first = _simulate(analysis, team, request, progress)
    never = None
    if request.adapt != "never" and first is not None:
        baseline, _ = _simulate(analysis, team, replace(
            request, adapt="never", threshold=None, min_saving=0.0), None, first)
        never = _comparison(baseline)
    return recorder.shift(time.perf_counter() - began, never)


def _simulate(analysis: Analysis, team: Team, request: ShiftRequest,
              progress: CycleProgress | None, first: Solution | None = None
              ) -> tuple[ShiftRecorder, Solution | None]:
    """The cycles, one after the other; `first`: the first cycle's plan, already solved."""
    clock = ShiftClock(request.takt, request.breaks)
    recorder = ShiftRecorder(analysis, team, request)
    state = team.rested()
    previous: Outcome | None = None
    ended = 0.0
    for index in range(1, request.cycles + 1):
        start, taken = clock.next_start()
        state = recorder.between(state, ended, start, taken)
        try:
            if previous is None and first is not None:
                decision = Decision(carry_out(analysis, team, first, state), False,
                                    "the first cycle's plan", None)
            else:
                decision = _decide(analysis, team, request, index, previous, state)
        except _Stop as stop:
            recorder.stop(f"cycle {index} has no feasible allocation from the team's fatigue "
                          f"at its start: {stop}")
            break
        outcome = decision.outcome
        ended = start + outcome.makespan
        clock.cycle_ran(start, ended)
        recorder.cycle(_record(analysis, team, request, index, start, decision, previous),
                       outcome.start)
        recorder.along(outcome, start)
        state = outcome.end
        previous = outcome
        first = first or outcome.solution
        if progress is not None:
            progress(index, request.cycles)
    recorder.breaks_due(clock.due(), ended)
    return recorder, first


def _comparison(baseline: ShiftRecorder) -> ShiftComparison:
    summary = baseline.summary(0.0)
    return ShiftComparison(
        cycles_completed=summary.cycles_completed, duration=summary.duration,
        throughput_per_hour=summary.throughput_per_hour, cost=summary.cost,
        peak={a: v.peak for a, v in summary.V.items()})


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
        return Decision(outcome, True, "the first cycle, solved from rest", None, wall,
                        outcome.solution)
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
        return _adopt(request, Decision(
            outcome, True, f"solved again: with the plan kept V would rise over "
            f"{request.threshold:g} ({words})", kept, wall, outcome.solution))
    outcome, wall = _solve(analysis, team, request, state)
    return _adopt(request, Decision(
        outcome, True, "solved again from the team's fatigue at the cycle's start", kept, wall,
        outcome.solution))


def _adopt(request: ShiftRequest, decision: Decision) -> Decision:
    """The solved plan, unless it differs from the plan in force and saves less than
    `min_saving` of its cost (hysteresis): then the plan in force is kept, and the solve's
    answer recorded as declined. A kept plan that has become infinite is always replaced."""
    new, kept = decision.outcome, decision.kept
    if request.min_saving <= 0 or kept is None or kept.cost is None or (
            new.allocation == kept.allocation and new.solution.chosen == kept.solution.chosen):
        return decision
    saving = _saving(kept.cost, new.cost)
    if saving is not None and saving >= request.min_saving:
        return replace(decision, why=decision.why + f"; the plan found saves {saving:.1%} "
                       f"(at least --min-saving {request.min_saving:.1%})")
    words = "is infinite" if saving is None else f"saves {saving:.1%}"
    return replace(decision, outcome=kept, declined=new, why=(
        decision.why + f"; the plan found ({_cost(new.cost)} against {_cost(kept.cost)}) "
        f"{words}, less than --min-saving {request.min_saving:.1%}: the plan in force kept"))


def _saving(kept: float, new: float | None) -> float | None:
    """The fraction of `kept` a plan costing `new` saves (None: `new` is infinite)."""
    if new is None:
        return None
    return (kept - new) / kept if kept > 0 else 0.0  # nothing costs less than a free plan


def _record(analysis: Analysis, team: Team, request: ShiftRequest, index: int, start: float,
            decision: Decision, previous: Outcome | None) -> ShiftCycle:
    outcome, kept = decision.outcome, decision.kept
    allocation = outcome.allocation
    changed = previous is not None and (allocation != previous.allocation
                                        or outcome.solution.chosen != previous.solution.chosen)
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
    routes = route_changes(analysis.graph, kept, outcome) if changed and kept else []
    why = decision.why
    if changed and kept is not None:
        what = [f"{len(moves)} task{'s' if len(moves) != 1 else ''} moved"]
        if routes:
            what.append(f"{len(routes)} route{'s' if len(routes) != 1 else ''} changed")
        why += (f"; {', '.join(what)}, the cycle costs {_cost(outcome.cost)} against "
                f"{_cost(kept.cost)} with the plan kept")
    solver = decision.solve
    return ShiftCycle(
        index=index, start=start, end=start + outcome.makespan, makespan=outcome.makespan,
        allocation=allocation, tasks=tasks, cost=outcome.cost, reason=reason,
        V={a: team.V(a, v) for a, v in outcome.end.items()},
        V_start={a: team.V(a, v) for a, v in outcome.start.items()},
        peak={a: outcome.peak(team, a) for a in team.params},
        joints={a: [float(x) for x in v] for a, v in outcome.end.items()},
        changed=changed, solved=decision.solved, why=why,
        kept_cost=kept.cost if (kept is not None and decision.solved) else None,
        declined_cost=decision.declined.cost if decision.declined is not None else None,
        moves=moves, routes=routes,
        takt_missed=request.takt is not None and outcome.makespan > request.takt + 1e-9,
        solver=ShiftSolver(status=solver.status, iterations=solver.iterations,
                           converged=solver.converged, wall_s=decision.wall_s)
        if solver is not None else None,
    )


def _dearer(kept: float | None, new: float | None) -> str:
    """When a moved task costs more on its new agent: what the move buys instead."""
    if new is None or (kept is not None and new <= kept):
        return ""
    return ("; dearer on its own, but the cycle is cheaper: the rest it gives its old agent "
            "lowers the cost of its other tasks")


def _cost(value: float | None) -> str:
    return "∞" if value is None else f"{value:.3f}"
