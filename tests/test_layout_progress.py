"""A layout search off a terminal says how far it is (issue 25: 10,000 placements, about 70
minutes, ran without a word when standard output was no terminal). The command's own output off
a terminal is checked in tests/test_layout.py; here the rule of when a line is printed, on a
clock the test moves."""

from __future__ import annotations

import io


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def test_a_line_every_tenth_or_every_half_minute_and_at_the_end() -> None:
    from compiler.layout.progress import PlacementLines

    clock, out = Clock(), io.StringIO()
    lines = PlacementLines(out, clock=clock)
    total = 10_000
    lines(0, total)  # the search starting: nothing done, nothing to say
    for done in range(1, total + 1):
        clock.now += 0.42  # 70 minutes for the lot
        lines(done, total)
    said = out.getvalue().splitlines()
    # 4,200 s in all: a line at least every 30 s (72 placements), and at every tenth.
    assert 130 <= len(said) <= 150, len(said)
    assert said[0] == "layout: 72 of 10,000 placements (1 %), 30 s, about 69 min left"
    assert "layout: 1,000 of 10,000 placements (10 %), 7 min, about 63 min left" in said
    assert said[-1] == "layout: 10,000 of 10,000 placements (100 %), 70 min"


def test_a_fast_search_says_each_tenth_and_nothing_twice() -> None:
    from compiler.layout.progress import PlacementLines

    clock, out = Clock(), io.StringIO()
    lines = PlacementLines(out, clock=clock)
    for done in (1, 2, 2, 3):
        clock.now += 0.5
        lines(done, 3)
    assert out.getvalue().splitlines() == [
        "layout: 1 of 3 placements (33 %), 0 s, about 1 s left",
        "layout: 2 of 3 placements (67 %), 1 s, about 0 s left",
        "layout: 3 of 3 placements (100 %), 2 s",
    ]
