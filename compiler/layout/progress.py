"""A layout search's progress as lines, for when there is no terminal to draw a bar on.

The command's bar (compiler.report.progress) draws nothing when standard output is a pipe or a
file, where a bar would be noise: so 10,000 placements, about 70 minutes, ran without a word
from a script, a CI job or `nohup` (issue 25). Off a terminal the search prints a line to
standard error every EVERY_SHARE of the placements or every EVERY_S seconds, whichever comes
first, and at the end: how many are done, how long it has run and about how long is left.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

EVERY_SHARE = 0.1
"""A line each time another tenth of the placements is done..."""
EVERY_S = 30.0
"""...or when this long has passed since the last line, with something new to say."""


def _duration(seconds: float) -> str:
    seconds = max(0.0, seconds)
    if seconds < 90:
        return f"{seconds:.0f} s"
    minutes = round(seconds / 60)
    if minutes < 90:
        return f"{minutes} min"
    return f"{minutes // 60} h {minutes % 60} min"


class PlacementLines:
    """A `LayoutProgress` callback (done, total) writing lines to `stream`."""

    def __init__(self, stream: TextIO | None = None, *,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._stream = stream
        self._clock = clock
        self._start = clock()
        self._last_time = self._start
        self._last_done = 0

    def __call__(self, done: int, total: int) -> None:
        now = self._clock()
        if done <= 0 or done == self._last_done:
            return
        step = max(1, int(total * EVERY_SHARE))
        crossed = done // step > self._last_done // step
        if not (done >= total or crossed or now - self._last_time >= EVERY_S):
            return
        elapsed = now - self._start
        line = (f"layout: {done:,} of {total:,} placements ({100 * done / total:.0f} %), "
                f"{_duration(elapsed)}")
        if done < total:
            line += f", about {_duration(elapsed / done * (total - done))} left"
        stream = self._stream if self._stream is not None else sys.stderr
        print(line, file=stream, flush=True)
        self._last_time, self._last_done = now, done


def lines_wanted() -> bool:
    """Whether to print lines: when standard output is no terminal, the bar is not drawn."""
    try:
        return not sys.stdout.isatty()
    except (AttributeError, ValueError):  # closed or replaced stdout
        return True
