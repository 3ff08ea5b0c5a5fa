"""When each cycle of a shift starts: back to back, on a takt, and around the breaks.

The rules, in the order they apply:
- A cycle starts at the later of its takt slot and the end of whatever came before it (the
  previous cycle, a break). Without a takt the slot is the previous cycle's end (back to back);
  with one, the next slot is the cycle's start plus the takt, so a cycle that overran its takt
  (makespan > takt) starts the next one late, and the shift reports it.
- A break is due when the shift clock passes its time (`at`) or a multiple of its interval
  (`every`). It is taken at the first moment the team is free: at once when it comes due between
  cycles, else when the cycle under way ends; a cycle is never cut.
- A rule's next break is due at the first multiple of its interval after its last break ended:
  a break taken late does not make the next one come early, nor pile up behind it.

Every stretch between cycles (an idle takt, a break) is rest for every agent (eq. 4, no load).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from compiler.shift.breaks import BreakRule

MAX_BREAKS_IN_A_ROW = 10_000
"""Breaks taken between two cycles before the shift gives up (the rules are checked to leave
time to work, so reaching this is a bug, and it says so rather than looping)."""


@dataclass(frozen=True)
class TakenBreak:
    start: float
    end: float
    rule: BreakRule


@dataclass
class ShiftClock:
    """The shift's clock between cycles: where the next cycle may start, and the breaks before."""

    takt: float | None
    rules: tuple[BreakRule, ...] = ()
    free_at: float = 0.0
    """When the last cycle or break ended."""
    slot: float = 0.0
    """The next cycle's takt slot (without a takt: when the last cycle ended)."""
    _due: list[float | None] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._due = [rule.time for rule in self.rules]

    def next_start(self) -> tuple[float, list[TakenBreak]]:
        """When the next cycle starts, and the breaks taken before it, in order."""
        start = max(self.slot, self.free_at)
        taken: list[TakenBreak] = []
        while True:
            due = [(when, k) for k, when in enumerate(self._due) if when is not None
                   and when <= start]
            if not due:
                break
            if len(taken) >= MAX_BREAKS_IN_A_ROW:
                raise RuntimeError("the breaks leave no time for a cycle")
            when, k = min(due)
            rule = self.rules[k]
            begin = max(when, self.free_at)
            end = begin + rule.duration
            taken.append(TakenBreak(begin, end, rule))
            self.free_at = end
            start = max(start, end)
            self._due[k] = None if rule.kind == "at" else _next_multiple(end, rule.time)
        return start, taken

    def due(self) -> list[tuple[BreakRule, float]]:
        """Every rule's next break not taken yet, with when it is (or was) due."""
        return [(rule, when) for rule, when in zip(self.rules, self._due, strict=True)
                if when is not None]

    def cycle_ran(self, start: float, end: float) -> None:
        """A cycle ran from `start` to `end`: the next may start at its slot once this ends."""
        self.free_at = end
        self.slot = end if self.takt is None else start + self.takt


def _next_multiple(after: float, interval: float) -> float:
    """The first multiple of `interval` later than `after` (never `after` itself: a rounding
    that lands on it would make the same break due again, without end)."""
    when = (math.floor(after / interval) + 1) * interval
    return when if when > after else max(after + interval, math.nextafter(after, math.inf))
