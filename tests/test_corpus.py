"""The corpus of invalid specs: each file says, in its header, every diagnostic it must produce.

Header lines (comments, so they do not change the spec):

    # expect: [FILE:]LINE:COL: message      one diagnostic, in the order they are reported
                                           (`warning: message` for a warning)
    # hint: text                             a hint of the diagnostic above, in order
    # note: [FILE:]LINE:COL: text            a note of the diagnostic above, in order

FILE, when given, is relative to tests/corpus/ (an error in an imported module). Messages, hints
and notes are compared whole. Every file starts with a blank line, so no diagnostic can pass by
sitting at 1:1. Paths in messages are as the CLI prints them from the project's root, so the
tests run from there.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from compiler.andor.load import load_spec
from compiler.base.diagnostics import SpecError, render_all

CORPUS = Path(__file__).resolve().parent / "corpus"
ROOT = CORPUS.parents[1]
CASES = sorted(CORPUS.glob("*.asm"))

_PLACE = re.compile(r"^(?:(?P<file>[^:\s]+\.asm):)?(?P<line>\d+):(?P<column>\d+): (?P<text>.+)$")


@dataclass
class Expected:
    file: str
    line: int
    column: int
    message: str
    hints: list[str] = field(default_factory=list)
    notes: list[tuple[str, int, int, str]] = field(default_factory=list)


def _place(text: str, default_file: str) -> tuple[str, int, int, str]:
    match = _PLACE.match(text)
    assert match, f"bad place in corpus header: {text!r}"
    file = match["file"]
    where = str((CORPUS / file).relative_to(ROOT)) if file else default_file
    return where, int(match["line"]), int(match["column"]), match["text"]


def expectations(path: Path) -> list[Expected]:
    """The diagnostics a corpus file's header promises."""
    own = str(path.relative_to(ROOT))
    found: list[Expected] = []
    for raw in path.read_bytes().decode("utf-8", errors="replace").split("\n"):
        line = raw.strip()
        if line.startswith("# expect: "):
            file, number, column, message = _place(line[len("# expect: ") :], own)
            found.append(Expected(file, number, column, message))
        elif line.startswith("# hint: "):
            found[-1].hints.append(line[len("# hint: ") :])
        elif line.startswith("# note: "):
            found[-1].notes.append(_place(line[len("# note: ") :], own))
    return found


def test_the_corpus_is_large_and_well_formed() -> None:
    assert len(CASES) >= 40
    for path in CASES:
        data = path.read_bytes()
        assert data.startswith(b"\n"), f"{path.name} must start with a blank line"
        assert expectations(path), f"{path.name} expects nothing"


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_corpus_file(
    path: Path,
    monkeypatch: pytest.MonkeyPatch,
    assert_user_error: Callable[[Callable[[], Any]], SpecError],
) -> None:
    monkeypatch.chdir(ROOT)
    relative = str(path.relative_to(ROOT))
    error = assert_user_error(lambda: load_spec(relative))
    expected = expectations(path)
    got = [
        Expected(
            d.span.file,
            d.span.line,
            d.span.column,
            f"warning: {d.message}" if getattr(d, "severity", "error") == "warning" else d.message,
            list(d.hints),
            [(s.file, s.line, s.column, text) for s, text in d.notes],
        )
        for d in error.diagnostics
    ]
    where = [(e.file, e.line, e.column) for e in expected]
    assert [(g.file, g.line, g.column) for g in got] == where
    for g, e in zip(got, expected, strict=True):
        assert g.message == e.message
        assert g.hints == e.hints
        assert g.notes == e.notes
    assert all((d.span.line, d.span.column) != (1, 1) for d in error.diagnostics)


@pytest.mark.parametrize(
    "name", ["unknown_pose", "syntax_missing_brace", "andor_alternatives_differ"]
)
def test_rendered_like_a_compiler(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """`FILE:LINE:COL: error: message`, the source line, a caret under the text, hints, notes."""
    monkeypatch.chdir(ROOT)
    path = f"tests/corpus/{name}.asm"
    with pytest.raises(SpecError) as info:
        load_spec(path)
    text = render_all(info.value)
    first = info.value.diagnostics[0]
    lines = text.splitlines()
    assert lines[0] == f"{path}:{first.span.line}:{first.span.column}: error: {first.message}"
    source = (ROOT / path).read_text(encoding="utf-8").split("\n")[first.span.line - 1]
    assert lines[1].endswith(" | " + source)
    caret = lines[2]
    bar = caret.index("|") + 2
    assert caret[bar : bar + first.span.column - 1].strip() == ""
    assert caret[bar + first.span.column - 1] == "^"
    for hint in first.hints:
        assert f"= hint: {hint}" in text
    for span, note in first.notes:
        assert f"{span.file}:{span.line}:{span.column}: note: {note}" in text
    count = len(info.value.diagnostics)
    assert lines[-1] == f"{count} error" + ("s" if count != 1 else "")


def test_every_error_of_a_file_is_reported_sorted(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    with pytest.raises(SpecError) as info:
        load_spec("tests/corpus/several_errors_sorted.asm")
    places = [(d.span.line, d.span.column) for d in info.value.diagnostics]
    assert len(places) == 5
    assert places == sorted(places)
