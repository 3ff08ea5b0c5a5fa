"""SHIFT.html draws every name as text (issue 25, the report's hole in the shift's page): agent
names went into plotly's legend and hover template raw, so `<a href>` from a name was a live
link there as in the report before it."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from pictures_helpers import figures_of

from compiler.cost.analysis import analyse
from compiler.pictures.shift_html import shift_html
from compiler.shift.model import Shift
from compiler.shift.simulate import ShiftRequest, run_shift

ROOT = Path(__file__).resolve().parents[1]
LINK = '<a href="https://evil.example/">op</a>'


def _strings(value: Any) -> Iterator[str]:
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict):
        for key, inner in value.items():
            if key != "meta":  # never drawn: the names as they are, for tools
                yield from _strings(inner)
    elif isinstance(value, list):
        for inner in value:
            yield from _strings(inner)


def test_no_string_the_shift_page_draws_holds_a_names_markup(tmp_path: Path,
                                                            monkeypatch: Any) -> None:
    monkeypatch.setenv("ROLECAST_CACHE_DIR", str(tmp_path / "cache"))
    shift = run_shift(analyse(ROOT / "examples" / "aluminium_frame.asm"),
                      ShiftRequest(cycles=3, adapt="cycle"))
    text = shift.to_json().replace(json.dumps("operator"), json.dumps(LINK))
    hostile = Shift.model_validate_json(text)
    assert LINK in [a.name for a in hostile.agents]
    page = shift_html(hostile)
    figures = figures_of(page)
    assert figures
    for div, figure in figures.items():
        for drawn in _strings(figure):
            assert "<a " not in drawn, (div, drawn)
    assert LINK not in page.replace(json.dumps(LINK)[1:-1], "")  # only inside the raw meta
