"""The heat map of a layout search: the plan's cost over the varied coordinates.

Drawn over the first two varied coordinates (columns: the first, rows: the second); with one
coordinate it is one row; with more, each cell holds the best placement over the others, and the
title says so. An infeasible placement is a cross, never a colour: it has no cost.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from rich.table import Table
from rich.text import Text

from compiler.base.atomic import write_bytes_atomic
from compiler.layout.search import Outcome
from compiler.layout.vary import Vary

INFEASIBLE = "✗"
_UNITS = {"x": "m", "y": "m", "z": "m", "yaw": "deg"}


@dataclass(frozen=True)
class Grid2:
    """The values drawn: cost[row][column], None where no placement is feasible."""

    columns: tuple[str, tuple[float, ...]]
    rows: tuple[str, tuple[float, ...]] | None
    cost: list[list[float | None]]
    title: str


def grid_of(vary: Vary, outcomes: Sequence[Outcome], measure: str = "cost") -> Grid2:
    first = vary.axes[0]
    second = vary.axes[1] if len(vary.axes) > 1 else None
    rows = second.values if second is not None else (0.0,)
    cost: list[list[float | None]] = [[None] * len(first.values) for _ in rows]
    for outcome in outcomes:
        value = outcome.cost if measure == "cost" else outcome.makespan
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
    return Grid2((first.name, first.values), (second.name, second.values) if second else None,
                 cost, title)


def _colour(value: float, low: float, high: float) -> str:
    """Green (least) through yellow to red (most)."""
    share = 0.0 if high <= low else (value - low) / (high - low)
    red = int(255 * min(1.0, 2 * share))
    green = int(255 * min(1.0, 2 * (1 - share)))
    return f"#{red:02x}{green:02x}40"


def heat_table(vary: Vary, outcomes: Sequence[Outcome], measure: str = "cost") -> Table:
    """The heat map as a rich table: each cell the value, on its colour."""
    grid = grid_of(vary, outcomes, measure)
    values = [v for row in grid.cost for v in row if v is not None]
    low, high = (min(values), max(values)) if values else (0.0, 0.0)
    table = Table(title=grid.title, show_lines=False, pad_edge=False)
    corner = f"{grid.rows[0]} \\ {grid.columns[0]}" if grid.rows else grid.columns[0]
    table.add_column(corner, justify="right", style="bold")
    for column in grid.columns[1]:
        table.add_column(f"{column:g}", justify="center")
    row_values: tuple[float | None, ...] = grid.rows[1] if grid.rows else (None,)
    for label, row in zip(row_values, grid.cost, strict=True):
        cells: list[Text | str] = [f"{label:g}" if label is not None else measure]
        for cell in row:
            if cell is None:
                cells.append(Text(INFEASIBLE, style="bold red"))
            else:
                cells.append(Text(f"{cell:.3f}", style=f"black on {_colour(cell, low, high)}"))
        table.add_row(*cells)
    if any(v is None for row in grid.cost for v in row):
        table.caption = f"{INFEASIBLE}: no feasible plan (why: below)"
    return table


def write_png(vary: Vary, outcomes: Sequence[Outcome], path: str | Path,
              measure: str = "cost") -> None:
    """The heat map as a PNG (matplotlib), written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    grid = grid_of(vary, outcomes, measure)
    data = np.array([[math.nan if v is None else v for v in row] for row in grid.cost])
    columns = grid.columns[1]
    rows = grid.rows[1] if grid.rows else (0.0,)
    figure, axes = plt.subplots(figsize=(max(4.0, 0.6 * len(columns) + 2),
                                         max(2.5, 0.5 * len(rows) + 1.5)))
    shown = axes.imshow(np.ma.masked_invalid(data), origin="lower", aspect="auto",
                        cmap="RdYlGn_r")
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
    figure.colorbar(shown, ax=axes, label=measure)
    axes.set_title(grid.title, fontsize=9)
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=120)
    plt.close(figure)
    write_bytes_atomic(path, buffer.getvalue())
