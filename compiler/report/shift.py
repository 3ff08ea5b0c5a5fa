"""A shift for people, in the terminal: the per-cycle table, the moves and why, the summary, and V
of every agent over the shift as a text chart (what `rolecast shift` prints).

Everything is read from the shift file's model (compiler.shift.model), never recomputed, so the
same pictures can be drawn from a SHIFT.json written earlier. Every meaning is carried by a bar,
a number or a word, never by colour alone.
"""

from __future__ import annotations

from collections.abc import Sequence

from rich.console import Group
from rich.table import Table
from rich.text import Text

from compiler.shift.breaks import clock
from compiler.shift.model import Shift, ShiftCycle

CHART_HEIGHT = 8
"""Rows of one agent's V chart (V from 0 to 1)."""
CHART_WIDTH = 60
"""Columns of the chart: each one a stretch of the shift, its bar the highest V in it."""
_EIGHTHS = " ▁▂▃▄▅▆▇█"


def _cost(value: float | None) -> str:
    return "∞" if value is None else f"{value:.3f}"


def _moved(cycle: ShiftCycle) -> str:
    if not cycle.moves:
        return "-"
    return ", ".join(f"{m.task} {m.from_}→{m.to}" for m in cycle.moves)


def cycle_table(shift: Shift) -> Table:
    """One row per cycle: when, how long, the allocation's cost (eq. 7 summed), V at its end per
    agent, what moved and whether it was solved again."""
    agents = [a.name for a in shift.agents]
    table = Table(title="Cycles of the shift (V = eq. 6 at each cycle's end)",
                  title_justify="left")
    table.add_column("cycle", justify="right")
    table.add_column("start", justify="right")
    table.add_column("makespan", justify="right")
    table.add_column("cost", justify="right")
    for agent in agents:
        table.add_column(f"V {agent}", justify="right")
    table.add_column("plan")
    table.add_column("moved")
    for cycle in shift.cycles:
        plan = "solved" if cycle.solved else "kept"
        plan += "".join(f" ({why})" for why in _degraded(cycle))
        if cycle.takt_missed:
            plan += ", missed takt"
        table.add_row(
            str(cycle.index), clock_short(cycle.start), f"{cycle.makespan:.1f} s",
            _cost(cycle.cost), *(f"{cycle.V[a]:.3f}" for a in agents), plan, _moved(cycle))
    return table


def clock_short(seconds: float) -> str:
    """h:mm:ss from the shift's start."""
    whole = int(round(seconds))
    hours, rest = divmod(whole, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}"


def moves_text(shift: Shift) -> Text:
    """Every task that changed agent, with the cost comparison that moved it."""
    text = Text()
    for cycle in shift.cycles:
        for move in cycle.moves:
            text.append(f"cycle {cycle.index}: {move.task} {move.from_} → {move.to}: {move.why}\n")
    if not text.plain:
        text.append("no task changed agent during the shift\n")
    return text


def summary_lines(shift: Shift) -> list[str]:
    """Cycles completed, throughput, peak and mean V per agent, how often the plan changed, and
    every warning (V near 1, a task beyond its agent, the shift stopped)."""
    s = shift.summary
    lines = [
        f"cycles completed: {s.cycles_completed} of {s.cycles_requested} in "
        f"{clock(round(s.duration))} ({clock_short(s.duration)}); throughput "
        f"{s.throughput_per_hour:.2f} cycles per hour",
        f"allocation changed in {s.changes} cycle{'s' if s.changes != 1 else ''} "
        f"(adapt {shift.settings.adapt}"
        + (f" {shift.settings.threshold:g}" if shift.settings.threshold is not None else "")
        + ")",
    ]
    for agent, v in s.V.items():
        lines.append(f"{agent}: V peak {v.peak:.3f}, mean at cycle ends {v.mean:.3f}, "
                     f"at the shift's end {v.end:.3f}")
    if s.missed_takt:
        lines.append(f"cycles that missed the takt: {', '.join(map(str, s.missed_takt))}")
    if shift.breaks:
        lines.append(f"breaks taken: {len(shift.breaks)} ("
                     + ", ".join(f"{clock_short(b.start)}-{clock_short(b.end)}"
                                 for b in shift.breaks[:6])
                     + (", ..." if len(shift.breaks) > 6 else "") + ")")
    lines.extend(f"warning: {w}" for w in s.warnings)
    weak = [c.index for c in shift.cycles if _degraded(c)]
    if weak:
        shown = ", ".join(map(str, weak[:12])) + (", ..." if len(weak) > 12 else "")
        lines.append(f"warning: {len(weak)} cycle plan{'s are' if len(weak) != 1 else ' is'} "
                     f"less than a solved, converged allocation (cycles {shown}; the table says "
                     "how): a task that moves in such a cycle may be the solver's, not the "
                     "team's, near tie")
    return lines


def _degraded(cycle: ShiftCycle) -> list[str]:
    """How a cycle's plan falls short of a proven, converged solve (empty: it does not)."""
    solver = cycle.solver
    if solver is None:
        return []
    out = []
    if solver.status == "HEURISTIC":
        out.append("heuristic: degraded")
    elif solver.status != "OPTIMAL":
        out.append("not proven optimal")
    if not solver.converged:
        out.append("fatigue recost not converged")
    return out


def _column_peaks(points: Sequence[Sequence[float]], end: float, width: int) -> list[float]:
    """The highest V of the curve in each of `width` equal stretches of [0, end]; a stretch
    without a point of its own takes the value the curve has there (the last point before)."""
    peaks = [-1.0] * width
    for t, v in points:
        k = min(int(t / end * width), width - 1) if end > 0 else 0
        peaks[k] = max(peaks[k], v)
    last = 0.0
    for k in range(width):
        if peaks[k] < 0:
            peaks[k] = last
        last = _last_before(points, (k + 1) * end / width)
    return peaks


def _last_before(points: Sequence[Sequence[float]], t: float) -> float:
    value = 0.0
    for at, v in points:
        if at > t:
            break
        value = v
    return value


def fatigue_chart(shift: Shift, width: int = CHART_WIDTH, height: int = CHART_HEIGHT) -> Group:
    """V (eq. 6) of every agent over the whole shift: one column chart per agent, each column the
    highest V in its stretch of time, breaks marked under the time axis."""
    end = shift.summary.duration
    parts: list[Text] = [Text("Fatigue V over the shift (eq. 6; 1 = exhausted)\n", style="bold")]
    if end <= 0:
        parts.append(Text("no cycle ran", style="dim"))
        return Group(*parts)
    for agent, points in shift.curve.items():
        peaks = _column_peaks(points, end, width)
        text = Text(f"{agent}\n", style="underline")
        for row in range(height, 0, -1):
            label = f"{row / height:4.2f} │" if row in (height, height // 2) else "     │"
            cells = []
            for v in peaks:
                filled = v * height - (row - 1)
                cells.append(_EIGHTHS[max(0, min(8, int(round(filled * 8))))])
            text.append(label + "".join(cells) + "\n")
        text.append("     └" + "─" * width + "\n")
        marks = [" "] * width
        for b in shift.breaks:
            for k in range(min(int(b.start / end * width), width - 1),
                           min(int(b.end / end * width), width - 1) + 1):
                marks[k] = "b"
        if shift.breaks:
            text.append("      " + "".join(marks) + "  (b: break)\n")
        right = clock_short(end)
        text.append("      0:00:00" + " " * max(1, width - 7 - len(right)) + right + "\n")
        parts.append(text)
    return Group(*parts)
