"""User-facing errors: one small class per kind of mistake, collected and reported together.

A user mistake is a `Diagnostic` (file, line, column, message, hints); a stage that finds several
raises one `SpecError` holding all of them. Anything else that escapes a stage is a bug in rolecast,
and the CLI says so instead of pretending the spec was wrong.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from compiler.spec import Span, Spec


@dataclass(frozen=True)
class Diagnostic:
    """One error in a spec, at a place in its source."""

    span: Span
    message: str
    hints: tuple[str, ...] = ()
    notes: tuple[tuple[Span, str], ...] = ()
    """Other places that take part in the error (the first definition of a duplicate name...)."""

    def sort_key(self) -> tuple[str, int, int, str]:
        return (self.span.file, self.span.line, self.span.column, self.message)


class SpecError(Exception):
    """Every error found in a spec, sorted by position."""

    def __init__(self, diagnostics: Iterable[Diagnostic]) -> None:
        unique = {(d.sort_key(), d.hints): d for d in diagnostics}
        self.diagnostics: list[Diagnostic] = sorted(unique.values(), key=Diagnostic.sort_key)
        super().__init__("\n".join(f"{d.span}: error: {d.message}" for d in self.diagnostics))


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

    def raise_if_any(self) -> None:
        if self.diagnostics:
            raise SpecError(self.diagnostics)


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """A hint naming the closest known name, or an empty string when nothing is close."""
    close = difflib.get_close_matches(name, sorted(set(candidates)), n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else ""


def _source_line(span: Span, sources: dict[str, str]) -> str | None:
    text = sources.get(span.file)
    if text is None:
        try:
            text = Path(span.file).read_text(encoding="utf-8", errors="replace")
        except OSError:
            return None
        sources[span.file] = text
    lines = text.split("\n")  # as the parser counts lines: \r, \f or U+2028 end no line
    if 1 <= span.line <= len(lines):
        return lines[span.line - 1].rstrip("\r")
    return None


def _excerpt(span: Span, sources: dict[str, str]) -> list[str]:
    line = _source_line(span, sources)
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
    gutter = f"{span.line:>5} | "
    return [gutter + line, " " * (len(gutter) - 2) + "| " + " " * start + "^" * width]


def render(diagnostic: Diagnostic, sources: dict[str, str] | None = None) -> str:
    """`FILE:LINE:COL: error: message`, the source line, a caret underline, then hints."""
    sources = {} if sources is None else sources
    out = [f"{diagnostic.span}: error: {diagnostic.message}"]
    out.extend(_excerpt(diagnostic.span, sources))
    for hint in diagnostic.hints:
        out.append(f"      = hint: {hint}")
    for span, note in diagnostic.notes:
        out.append(f"{span}: note: {note}")
        out.extend(_excerpt(span, sources))
    return "\n".join(out)


def render_all(error: SpecError, sources: dict[str, str] | None = None) -> str:
    sources = {} if sources is None else sources
    text = "\n".join(render(d, sources) for d in error.diagnostics)
    count = len(error.diagnostics)
    return f"{text}\n{count} error{'s' if count != 1 else ''}"


class NotAnAssembly(Exception):
    """A spec with no assembly of its own (a module, or an empty file): nothing to compile, draw
    or run. Not a SpecError: no line is wrong, the file is simply a library of types."""

    def __init__(self, path: str) -> None:
        super().__init__(f"{path}: error: no assembly to compile (a module)")


def require_assembly(spec: Spec, path: str) -> None:
    """Raise NotAnAssembly for a module; `path` is how the user named the file."""
    if not spec.assembly.name:
        raise NotAnAssembly(path)
