"""The layout heat map reads true (issue 22): small relative differences look small, the least
cost and the spec's own placement are marked, and the legend says what the crosses and the
colours mean. Before, the colours ran from the least to the largest cost, so two placements 2.5 %
apart read dark green and dark red, nothing was marked and the crosses had no legend entry.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from rich.table import Table

    from compiler.layout.search import Outcome
    from compiler.layout.vary import Vary

ROOT = Path(__file__).resolve().parent.parent
FRAME = ROOT / "examples" / "aluminium_frame.asm"


def _vary(*ranges: str) -> Vary:
    from compiler.andor.load import load_spec
    from compiler.layout.vary import parse_vary

    return parse_vary(["operator.base", *ranges], load_spec(FRAME))


def _outcomes(vary: Vary, costs: dict[float, float | None]) -> list[Outcome]:
    from compiler.layout.search import Outcome

    return [Outcome(w, costs[w["x"]], None if costs[w["x"]] is None else 180.0)
            for w in vary.candidates()]


def _cells(table: Table) -> list[tuple[str, str]]:
    """(text, style) of every cost cell, row by row."""
    rows = len(table.columns[0]._cells)
    return [(str(column._cells[j]), str(column._cells[j].style))
            for j in range(rows) for column in table.columns[1:]]


def _rgb(style: str) -> tuple[int, int, int]:
    colour = style.rsplit("#", 1)[1]
    return int(colour[0:2], 16), int(colour[2:4], 16), int(colour[4:6], 16)


def test_placements_2_5_percent_apart_do_not_read_green_and_red() -> None:
    from compiler.layout.heatmap import heat_table

    vary = _vary("x=1.1:1.3:0.2")
    table = heat_table(vary, _outcomes(vary, {1.1: 2.434, 1.3: 2.434 * 1.025}))
    (_, least), (_, other) = _cells(table)
    assert _rgb(least)[:2] == (0x00, 0xFF)  # green
    red, green, _ = _rgb(other)
    assert green == 0xFF and red <= 0x80, other  # a quarter of the way to red: green-yellow
    assert "0 % green to +10 % red" in str(table.caption)


def test_a_scale_widens_to_the_largest_excess_and_says_so() -> None:
    from compiler.layout.heatmap import heat_table

    vary = _vary("x=1.1:1.5:0.2")
    table = heat_table(vary, _outcomes(vary, {1.1: 2.0, 1.3: 2.5, 1.5: 3.0}))
    styles = [style for _, style in _cells(table)]
    assert _rgb(styles[-1])[:2] == (0xFF, 0x00)  # +50 %: the top of the scale, red
    assert "0 % green to +50 % red" in str(table.caption)


def test_the_least_cost_and_the_spec_s_placement_are_marked() -> None:
    from compiler.layout.heatmap import heat_table

    vary = _vary("x=0.9:1.5:0.2")  # the spec's operator stands at x = 1.1
    table = heat_table(vary, _outcomes(vary, {0.9: 2.38, 1.1: 2.434, 1.3: 2.46, 1.5: None}))
    texts = [text for text, _ in _cells(table)]
    assert texts == ["2.380 ★", "2.434 ◆", "2.460", "✗"]
    caption = str(table.caption)
    assert "★ least cost" in caption and "◆ the spec's placement (x=1.1)" in caption
    assert "✗ no feasible plan" in caption


def test_the_png_legend_names_the_marks_and_the_crosses() -> None:
    import matplotlib.pyplot as plt

    from compiler.layout.heatmap import figure_of

    vary = _vary("x=0.9:1.5:0.2", "y=0:0.2:0.2")
    outcomes = _outcomes(vary, {0.9: 2.38, 1.1: 2.434, 1.3: 2.46, 1.5: None})
    figure = figure_of(vary, outcomes)
    try:
        axes = figure.axes[0]
        labels = [t.get_text() for t in axes.get_legend().get_texts()]
        assert labels == ["least cost", "the spec's placement (x=1.1 y=0)", "no feasible plan"]
        colourbar = figure.axes[1]
        assert colourbar.get_ylabel() == "cost above the least (2.380), %"
        assert colourbar.get_ylim() == pytest.approx((0.0, 10.0))
    finally:
        plt.close(figure)


def test_a_spec_placement_off_the_candidates_is_said_not_marked() -> None:
    from compiler.layout.heatmap import heat_table

    vary = _vary("x=1.2:1.4:0.2")
    table = heat_table(vary, _outcomes(vary, {1.2: 2.4, 1.4: 2.5}))
    assert all("◆" not in text for text, _ in _cells(table))
    assert "the spec's placement (x=1.1) is not among the candidates" in str(table.caption)
