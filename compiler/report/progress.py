"""Progress as a rich bar on a terminal, one line per stage; nothing when output is a pipe or a
file (where a bar would only be noise in a log)."""

from __future__ import annotations

import sys

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TaskID, TimeElapsedColumn


class ProgressBar:
    """A `compiler.base.progress.Progress` callback, used as a context manager."""

    def __init__(self) -> None:
        self._bar: Progress | None = None
        self._tasks: dict[str, TaskID] = {}

    def __enter__(self) -> ProgressBar:
        if sys.stdout.isatty():
            bar = Progress(
                "[progress.description]{task.description}",
                BarColumn(),
                MofNCompleteColumn(),
                TimeElapsedColumn(),
                transient=True,
            )
            bar.start()
            self._bar = bar
        return self

    def __call__(self, stage: str, done: int, total: int) -> None:
        bar = self._bar
        if bar is None:
            return
        if stage not in self._tasks:
            self._tasks[stage] = bar.add_task(stage, total=total)
        bar.update(self._tasks[stage], completed=done, total=total)

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.stop()
