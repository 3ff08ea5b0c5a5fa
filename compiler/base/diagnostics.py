"""User-facing errors: one small class per kind of mistake, collected and reported together.

A user mistake is a `Diagnostic` (file, line, column, message, hints); a stage that finds several
raises one `SpecError` holding all of them. Anything else that escapes a stage is a bug in rolecast,
and the CLI says so instead of pretending the spec was wrong.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Literal

from compiler.base.models import Model
from compiler.base.text import shown as escaped

Severity = Literal["error", "warning"]


class Span(Model):
    """Where something was written: 1-based line and column, end exclusive.

    Every spec object keeps the span it came from, so that a later stage (an unreachable pose, a
    task no agent can do) can point the user at the line that caused it."""

    file: str
    line: int
    column: int
    end_line: int
    end_column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"

    @staticmethod
    def start_of(file: str) -> Span:
        """The first character of a file: where an error about the whole file points."""
        return Span(file=file, line=1, column=1, end_line=1, end_column=2)


@dataclass(frozen=True)
class Diagnostic:
    """One error (or warning) in a spec, at a place in its source."""

    span: Span
    message: str
    hints: tuple[str, ...] = ()
    notes: tuple[tuple[Span, str], ...] = ()
    """Other places that take part in the error (the first definition of a duplicate name...)."""
    severity: Severity = "error"
    """A warning never stops a spec from loading; it is reported beside the errors, if any."""

    def sort_key(self) -> tuple[str, int, int, str]:
        return (self.span.file, self.span.line, self.span.column, self.message)


class SpecError(Exception):
    """Every error found in a spec, sorted by position (with its warnings, if it has any)."""

    def __init__(self, diagnostics: Iterable[Diagnostic]) -> None:
        unique = {(d.sort_key(), d.hints): d for d in diagnostics}
        self.diagnostics: list[Diagnostic] = sorted(unique.values(), key=Diagnostic.sort_key)
        self.sources: dict[str, str] = {}
        """The text of every file read, by the name spans use: what excerpts are cut from, so
        the renderer never reads a file again (it may have changed, or be anything by now)."""
        shown = self.diagnostics[:MAX_SHOWN]
        text = "\n".join(f"{d.span}: {d.severity}: {d.message}" for d in shown)
        text = escaped(text)
        hidden = len(self.diagnostics) - len(shown)
        super().__init__(text + (f"\n... and {hidden:,} more" if hidden else ""))

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "error"]


MAX_SHOWN = 50
"""Diagnostics rendered in full; the rest are counted (`... and 7,950 more errors`)."""

EXCERPT_WIDTH = 100
"""Characters of a source line shown around the caret; a longer line is clipped with `...`."""


@dataclass
class Collector:
    """Gathers diagnostics while a stage carries on, so the user sees every error at once."""

    diagnostics: list[Diagnostic] = field(default_factory=list)

    def error(
        self,
        span: Span,
        message: str,
        *hints: str,
        notes: Sequence[tuple[Span, str]] = (),
    ) -> None:
        kept = tuple(h for h in hints if h)
        self.diagnostics.append(Diagnostic(span, message, kept, tuple(notes)))

    def warning(self, span: Span, message: str, *hints: str) -> None:
        self.diagnostics.append(
            Diagnostic(span, message, tuple(h for h in hints if h), severity="warning")
        )

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "warning"]

    def raise_if_any(self) -> None:
        """Raise when there is an error (warnings alone do not stop a spec)."""
        if any(d.severity == "error" for d in self.diagnostics):
            raise SpecError(self.diagnostics)


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """A hint naming the closest known name, or an empty string when nothing is close."""
    close = difflib.get_close_matches(name, sorted(set(candidates)), n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else ""


class _Lines:
    """Source lines by file, each file split once however many diagnostics point into it."""

    def __init__(self, sources: dict[str, str]) -> None:
        self.sources = sources
        self._split: dict[str, list[str] | None] = {}

    def line(self, file: str, number: int) -> str | None:
        if file not in self._split:
            text = self.sources.get(file)
            if text is None:
                text = _read_source(file)
                if text is not None:
                    self.sources[file] = text
            # As the parser counts lines: \r, \f or U+2028 end no line.
            self._split[file] = None if text is None else text.split("\n")
        lines = self._split[file]
        if lines is not None and 1 <= number <= len(lines):
            return lines[number - 1].rstrip("\r")
        return None


def _read_source(file: str) -> str | None:
    """A file no stage kept the text of: read as any spec is, bounded, regular files only."""
    from compiler.base.safe_read import SPEC_LIMIT, ReadError, read_bytes

    try:
        return read_bytes(file, limit=SPEC_LIMIT, what="a spec").decode("utf-8", "replace")
    except ReadError:
        return None


def _excerpt(span: Span, lines: _Lines) -> list[str]:
    line = lines.line(span.file, span.line)
    if line is None:
        return []
    shown = (c if c.isprintable() else "\N{REPLACEMENT CHARACTER}" for c in line.expandtabs(1))
    line = "".join(shown)
    start = max(span.column - 1, 0)
    if span.end_line == span.line and span.end_column > span.column:
        width = span.end_column - span.column
    else:
        width = max(len(line.rstrip()) - start, 1)
    width = max(1, min(width, max(len(line) - start, 1)))
    if len(line) > EXCERPT_WIDTH:
        # A long line is shown around the caret only: a spec written on one line of 64 KB
        # would otherwise print 64 KB for each of its errors.
        width = min(width, EXCERPT_WIDTH // 2)
        left = max(0, min(start - EXCERPT_WIDTH // 3, len(line) - EXCERPT_WIDTH))
        right = left + EXCERPT_WIDTH
        head = "..." if left > 0 else ""
        tail = "..." if right < len(line) else ""
        line = head + line[left:right] + tail
        start = start - left + len(head)
    gutter = f"{span.line:>5} | "
    return [gutter + line, " " * (len(gutter) - 2) + "| " + " " * start + "^" * width]


def _render(diagnostic: Diagnostic, lines: _Lines) -> str:
    out = [f"{diagnostic.span}: {diagnostic.severity}: {diagnostic.message}"]
    out.extend(_excerpt(diagnostic.span, lines))
    for hint in diagnostic.hints:
        out.append(f"      = hint: {hint}")
    for span, note in diagnostic.notes:
        out.append(f"{span}: note: {note}")
        out.extend(_excerpt(span, lines))
    return escaped("\n".join(out))  # a file name or a quoted token may hold an escape sequence


def render(diagnostic: Diagnostic, sources: dict[str, str] | None = None) -> str:
    """`FILE:LINE:COL: error: message`, the source line, a caret underline, then hints."""
    return _render(diagnostic, _Lines({} if sources is None else sources))


def _count(number: int, word: str) -> str:
    return f"{number:,} {word}{'s' if number != 1 else ''}"


def render_all(error: SpecError, sources: dict[str, str] | None = None) -> str:
    """The first MAX_SHOWN diagnostics in full, how many more there are, and the count."""
    lines = _Lines(dict(error.sources) if sources is None else sources)
    shown = error.diagnostics[:MAX_SHOWN]
    parts = [_render(d, lines) for d in shown]
    hidden = error.diagnostics[MAX_SHOWN:]
    if hidden:
        errors = sum(d.severity == "error" for d in hidden)
        words = [_count(errors, "more error")] if errors else []
        if len(hidden) > errors:
            words.append(_count(len(hidden) - errors, "more warning"))
        parts.append("... and " + " and ".join(words))
    errors = sum(d.severity == "error" for d in error.diagnostics)
    warnings = len(error.diagnostics) - errors
    total = _count(errors, "error") + (f", {_count(warnings, 'warning')}" if warnings else "")
    return "\n".join(parts) + "\n" + total


def render_warnings(warnings: Sequence[Diagnostic], sources: dict[str, str]) -> str:
    """The warnings of a spec that loaded: the same layout, the first MAX_SHOWN in full."""
    lines = _Lines(dict(sources))
    parts = [_render(d, lines) for d in warnings[:MAX_SHOWN]]
    if len(warnings) > MAX_SHOWN:
        parts.append(f"... and {_count(len(warnings) - MAX_SHOWN, 'more warning')}")
    return "\n".join(parts)


class NotAnAssembly(Exception):
    """A spec with no assembly of its own (a module, or an empty file): nothing to compile, draw
    or run. Not a SpecError: no line is wrong, the file is simply a library of types."""

    def __init__(self, path: str) -> None:
        super().__init__(f"{path}: error: no assembly to compile (a module)")

