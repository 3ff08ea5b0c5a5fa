"""The heat map of a layout search: the plan's cost over the varied coordinates.

Drawn over the first two varied coordinates (columns: the first, rows: the second); with one
coordinate it is one row; with more, each cell holds the best placement over the others, and the
title says so. An infeasible placement is a cross, never a colour: it has no cost.

The colour is the cost above the least of the map, relative to it, on a scale that runs from 0 %
to at least SCALE: placements 2.5 % apart read green and yellow-green, not dark green and dark
red as a scale from the least to the largest made them (issue 22). The cell of the least cost
and the spec's own placement are marked, and the legend says what each mark and the cross mean
and what the colours span.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from rich.table import Table
from rich.text import Text

from compiler.base.atomic import write_bytes_atomic
from compiler.layout.search import Outcome
from compiler.layout.vary import Vary
from compiler.solve.objectives import objective

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.figure import Figure

INFEASIBLE = "✗"
LEAST = "★"
OWN = "◆"
SCALE = 0.10
"""The colours span at least this much above the least cost (relative): a search whose costs
all lie within 10 % of each other is drawn green to orange, never green to red."""
_UNITS = {"x": "m", "y": "m", "z": "m", "yaw": "deg"}

Cell = tuple[int, int]
"""(row, column) of the drawn grid"""


@dataclass(frozen=True)
class Grid2:
    """The values drawn: cost[row][column], None where no placement is feasible."""

    columns: tuple[str, tuple[float, ...]]
    rows: tuple[str, tuple[float, ...]] | None
    cost: list[list[float | None]]
    title: str
    least: Cell | None = None
    """The cell of the least value (the first in row-major order on a tie)."""
    own: Cell | None = None
    """The cell of the spec's own placement, when its coordinates are among the candidates'."""
    own_text: str = ""
    """The spec's own placement in words (`x=1.1 y=0`)."""


def _index(values: tuple[float, ...], value: float | None) -> int | None:
    if value is None:
        return None
    for k, v in enumerate(values):
        if abs(v - value) <= 1e-9 * max(1.0, abs(v)):
            return k
    return None


def grid_of(vary: Vary, outcomes: Sequence[Outcome], measure: str = "cost") -> Grid2:
    first = vary.axes[0]
    second = vary.axes[1] if len(vary.axes) > 1 else None
    rows = second.values if second is not None else (0.0,)
    cost: list[list[float | None]] = [[None] * len(first.values) for _ in rows]
    for outcome in outcomes:
        value = getattr(outcome, objective(measure).name)  # an objective's value by its name
        if value is None:
            continue
        i = first.values.index(outcome.where[first.name])
        j = rows.index(outcome.where[second.name]) if second is not None else 0
        held = cost[j][i]
        cost[j][i] = value if held is None else min(held, value)
    others = [a.name for a in vary.axes[2:]]
    title = f"{measure} of the plan over {vary.agent}.base " + " and ".join(
        f"{a.name} ({_UNITS[a.name]})" for a in vary.axes[:2])
    if others:
        title += f", the best over {', '.join(others)}"
    filled = [(v, (j, i)) for j, row in enumerate(cost) for i, v in enumerate(row)
              if v is not None]
    least = min(filled, key=lambda f: f[0])[1] if filled else None
    own_values = dict(vary.own)
    column = _index(first.values, own_values.get(first.name))
    row = 0 if second is None else _index(second.values, own_values.get(second.name))
    own = (row, column) if column is not None and row is not None else None
    own_text = " ".join(f"{k}={v:g}" for k, v in vary.own)
    return Grid2((first.name, first.values), (second.name, second.values) if second else None,
                 cost, title, least, own, own_text)


@dataclass(frozen=True)
class Scale:
    """What a colour means: the share of the scale a value reaches, 0 (green) to 1 (red)."""

    least: float
    span: float
    """relative above the least when `relative`, else absolute"""
    relative: bool

    @classmethod
    def of(cls, values: Sequence[float]) -> Scale:
        least = min(values) if values else 0.0
        most = max(values) if values else 0.0
        if least > 0:
            return cls(least, max(SCALE, most / least - 1.0), True)
        # A least cost of 0 has no relative scale: from it to the largest, at least 1.
        return cls(least, max(most - least, 1.0), False)

    def excess(self, value: float) -> float:
        return value / self.least - 1.0 if self.relative else value - self.least

    def share(self, value: float) -> float:
        return min(1.0, max(0.0, self.excess(value) / self.span))

    def describe(self, measure: str) -> str:
        if self.relative:
            return (f"colour: {measure} above the least ({self.least:.3f}), 0 % green to "
                    f"+{self.span * 100:.3g} % red")
        return (f"colour: {measure} above the least ({self.least:.3f}), 0 green to "
                f"+{self.span:.3g} red")


def _colour(share: float) -> str:
    """Green (the least) through yellow to red (the top of the scale)."""
    red = int(255 * min(1.0, 2 * share))
    green = int(255 * min(1.0, 2 * (1 - share)))
    return f"#{red:02x}{green:02x}40"


def legend(grid: Grid2, scale: Scale, measure: str) -> list[str]:
    """What the marks, the cross and the colours mean, one entry each."""
    entries = [f"{LEAST} least {measure}"]
    if grid.own is not None:
        entries.append(f"{OWN} the spec's placement ({grid.own_text})")
    elif grid.own_text:
        entries.append(f"the spec's placement ({grid.own_text}) is not among the candidates")
    if any(v is None for row in grid.cost for v in row):
        entries.append(f"{INFEASIBLE} no feasible plan (why: below)")
    entries.append(scale.describe(measure))
    return entries


def heat_table(vary: Vary, outcomes: Sequence[Outcome], measure: str = "cost") -> Table:
    """The heat map as a rich table: each cell the value, on its colour, with the marks."""
    grid = grid_of(vary, outcomes, measure)
    scale = Scale.of([v for row in grid.cost for v in row if v is not None])
    table = Table(title=grid.title, show_lines=False, pad_edge=False)
    corner = f"{grid.rows[0]} \\ {grid.columns[0]}" if grid.rows else grid.columns[0]
    table.add_column(corner, justify="right", style="bold")
    for column in grid.columns[1]:
        table.add_column(f"{column:g}", justify="center")
    row_values: tuple[float | None, ...] = grid.rows[1] if grid.rows else (None,)
    for j, (label, row) in enumerate(zip(row_values, grid.cost, strict=True)):
        cells: list[Text | str] = [f"{label:g}" if label is not None else measure]
        for i, cell in enumerate(row):
            marks = (LEAST if grid.least == (j, i) else "") + (OWN if grid.own == (j, i) else "")
            if cell is None:
                cells.append(Text(INFEASIBLE + (f" {marks}" if marks else ""), style="bold red"))
            else:
                text = f"{cell:.3f}" + (f" {marks}" if marks else "")
                cells.append(Text(text, style=f"black on {_colour(scale.share(cell))}"))
        table.add_row(*cells)
    table.caption = " · ".join(legend(grid, scale, measure))
    return table


def figure_of(vary: Vary, outcomes: Sequence[Outcome], measure: str = "cost") -> Figure:
    """The heat map as a matplotlib figure: the colour the relative excess over the least, the
    least and the spec's placement outlined, a legend for them and for the crosses."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Rectangle

    grid = grid_of(vary, outcomes, measure)
    scale = Scale.of([v for row in grid.cost for v in row if v is not None])
    factor = 100.0 if scale.relative else 1.0
    data = np.array([[math.nan if v is None else scale.excess(v) * factor for v in row]
                     for row in grid.cost])
    columns = grid.columns[1]
    rows = grid.rows[1] if grid.rows else (0.0,)
    figure, axes = plt.subplots(figsize=(max(5.5, 0.6 * len(columns) + 2.5),
                                         max(3.0, 0.5 * len(rows) + 2.0)))
    shown = axes.imshow(np.ma.masked_invalid(data), origin="lower", aspect="auto",
                        cmap="RdYlGn_r", vmin=0.0, vmax=scale.span * factor)
    axes.set_xticks(range(len(columns)), [f"{v:g}" for v in columns])
    axes.set_xlabel(f"{grid.columns[0]} ({_UNITS[grid.columns[0]]})")
    if grid.rows:
        axes.set_yticks(range(len(rows)), [f"{v:g}" for v in rows])
        axes.set_ylabel(f"{grid.rows[0]} ({_UNITS[grid.rows[0]]})")
    else:
        axes.set_yticks([])
    for j, row in enumerate(grid.cost):
        for i, value in enumerate(row):
            axes.text(i, j, "×" if value is None else f"{value:.2f}", ha="center",
                      va="center", fontsize=8)
    handles: list[Artist] = []
    if grid.least is not None:
        j, i = grid.least
        axes.add_patch(Rectangle((i - 0.5, j - 0.5), 1, 1, fill=False, edgecolor="black",
                                 linewidth=2.5))
        handles.append(Patch(fill=False, edgecolor="black", linewidth=2.5,
                             label=f"least {measure}"))
    if grid.own is not None:
        j, i = grid.own
        axes.add_patch(Rectangle((i - 0.42, j - 0.42), 0.84, 0.84, fill=False,
                                 edgecolor="tab:blue", linewidth=2, linestyle="--"))
        handles.append(Patch(fill=False, edgecolor="tab:blue", linewidth=2, linestyle="--",
                             label=f"the spec's placement ({grid.own_text})"))
    if any(v is None for row in grid.cost for v in row):
        handles.append(Line2D([], [], linestyle="", marker="x", color="black",
                              label="no feasible plan"))
    axes.set_facecolor("#e8e8e8")  # where no plan is: the crosses' cells
    axes.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=8,
                frameon=False, ncol=min(3, len(handles)))
    figure.colorbar(shown, ax=axes, label=f"{measure} above the least ({scale.least:.3f})"
                    + (", %" if scale.relative else ""))
    axes.set_title(grid.title, fontsize=9)
    figure.tight_layout()
    return figure


def write_png(vary: Vary, outcomes: Sequence[Outcome], path: str | Path,
              measure: str = "cost") -> None:
    """The heat map as a PNG (matplotlib), written atomically."""
    import matplotlib.pyplot as plt

    figure = figure_of(vary, outcomes, measure)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=120, bbox_inches="tight")
    plt.close(figure)
    write_bytes_atomic(path, buffer.getvalue())
