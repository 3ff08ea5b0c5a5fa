"""A shift for people, in the terminal: the per-cycle table, the moves and why, the summary, and V
of every agent over the shift as a text chart (what `rolecast shift` prints).

Everything is read from the shift file's model (compiler.shift.model), never recomputed, so the
same pictures can be drawn from a SHIFT.json written earlier; the words are compiler.shift.story's,
the ones the page (SHIFT.html) shows. Every meaning is carried by a bar, a number or a word,
never by colour alone.
"""

from __future__ import annotations

from collections.abc import Sequence

from rich.console import Group
from rich.table import Table
from rich.text import Text

from compiler.shift.model import Shift, ShiftCycle
from compiler.shift.story import clock_short, moved, plan_words, summary_lines

__all__ = ["cycle_table", "fatigue_chart", "moves_text", "summary_lines"]

CHART_HEIGHT = 8
"""Rows of one agent's V chart (V from 0 to 1)."""
CHART_WIDTH = 60
"""Columns of the chart: each one a stretch of the shift, its bar the highest V in it."""
_EIGHTHS = " ▁▂▃▄▅▆▇█"


def _cost(value: float | None) -> str:
    return "∞" if value is None else f"{value:.3f}"


def _moved(cycle: ShiftCycle) -> str:
    return ", ".join(moved(cycle)) or "-"


def cycle_table(shift: Shift) -> Table:
    """One row per cycle: when, how long, the allocation's cost (eq. 7 summed), V at its end per
    agent, what moved (a task to another agent, a node made another way) and whether it was
    solved again."""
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
        table.add_row(
            str(cycle.index), clock_short(cycle.start), f"{cycle.makespan:.1f} s",
            _cost(cycle.cost), *(f"{cycle.V[a]:.3f}" for a in agents),
            plan_words(cycle, shift.settings.min_saving), _moved(cycle))
    return table


def moves_text(shift: Shift) -> Text:
    """Every task that changed agent and every node made by another alternative, with the cost
    comparison that moved it."""
    text = Text()
    for cycle in shift.cycles:
        for move in cycle.moves:
            text.append(f"cycle {cycle.index}: {move.task} {move.from_} → {move.to}: {move.why}\n")
        for route in cycle.routes:
            text.append(f"cycle {cycle.index}: route changed: {route.why}\n")
    if not text.plain:
        text.append("no task changed agent and no route changed during the shift\n")
    return text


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
