"""Property-based: no input, however broken, makes the front end fail with anything but diagnostics.

Thousands of mutations of the shipped specs (tokens deleted, duplicated, swapped or replaced,
random bytes, truncation, deep nesting, huge numbers, bytes that are not UTF-8) either load
cleanly or raise `SpecError`; anything else escaping `load_spec` or `format_text` is a compiler
bug. Where a mutant still parses, formatting it is idempotent, and where it loads cleanly, its
formatted text loads to the same Spec. A few mutants also go through the real command line,
which must exit 0 or 1 without a traceback.

Hypothesis runs derandomized (the same examples on every run) and bounded, so the file takes
well under a minute.
"""

from __future__ import annotations

import random
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from compiler.andor.load import load_spec
from compiler.base.diagnostics import SpecError
from compiler.language.fmt import format_text
from compiler.language.parse import decode
from compiler.language.spec import Spec

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted([*ROOT.glob("specs/*.asm"), *ROOT.glob("examples/*.asm")])
SOURCES = [p.read_bytes() for p in SHIPPED]

_TOKEN = re.compile(rb'"(?:\\.|[^"\\\n])*"|[A-Za-z_][A-Za-z0-9_]*|[0-9.eE+-]+|->|#[^\n]*|\S')

FUZZ = settings(
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

NASTY = [
    b"{",
    b"}",
    b"(",
    b")",
    b",",
    b":",
    b"->",
    b'"',
    b"#",
    b"\\",
    b"1e999",
    b"-1e999",
    b"9" * 400,
    b"-0",
    b"1e-400",
    b"nan",
    b"inf",
    b"0.",
    b".5e",
    b"\xff\xfe",
    b"\xc3",
    b"\x00",
    b"\r",
    b"\t",
    b"\xe2\x80\xa8",
    b"together { " * 50,
    b"{" * 300,
    b"(" * 300,
    b"task t: " * 30,
    b"join A -> B { }",
    b"import \"panda\"",
    b"settings { }",
    b"objective",
]


def _strip(value: Any) -> Any:
    """A model dump without what formatting may change: spans, paths, hashes, and the names of
    unnamed tasks (`task_LINE`, which follow the line the task is written on)."""
    if isinstance(value, dict):
        if value.get("named") is False and str(value.get("name", "")).startswith("task_"):
            value = {k: v for k, v in value.items() if k != "name"}
        skip = {"span", "spans", "path", "sha256", "files", "part_span", "child_spans"}
        return {k: _strip(v) for k, v in value.items() if k not in skip | {"makes_span"}}
    if isinstance(value, list | tuple):
        return [_strip(v) for v in value]
    return value


def same_spec(a: Spec, b: Spec) -> bool:
    return bool(_strip(a.model_dump()) == _strip(b.model_dump()))


@st.composite
def mutants(draw: st.DrawFn) -> bytes:
    """A shipped spec with one to four random edits."""
    data = draw(st.sampled_from(SOURCES))
    for _ in range(draw(st.integers(1, 4))):
        tokens = [m.span() for m in _TOKEN.finditer(data)] or [(0, 0)]
        start, end = tokens[draw(st.integers(0, len(tokens) - 1))]
        edit = draw(st.sampled_from(["delete", "duplicate", "swap", "nasty", "bytes", "cut"]))
        if edit == "delete":
            data = data[:start] + data[end:]
        elif edit == "duplicate":
            data = data[:end] + b" " + data[start:end] + data[end:]
        elif edit == "swap":
            other_start, other_end = tokens[draw(st.integers(0, len(tokens) - 1))]
            data = data[:start] + data[other_start:other_end] + data[end:]
        elif edit == "nasty":
            data = data[:start] + draw(st.sampled_from(NASTY)) + data[end:]
        elif edit == "bytes":
            data = data[:start] + draw(st.binary(min_size=1, max_size=6)) + data[start:]
        else:
            data = data[: draw(st.integers(0, len(data)))]
    return data


@pytest.fixture(scope="module")
def fuzz_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Where each mutant is written; in a folder of its own, so relative imports find nothing."""
    return tmp_path_factory.mktemp("fuzz") / "mutant.asm"


def _check(
    data: bytes, path: Path, no_bug: Callable[[Callable[[], Any]], SpecError | None]
) -> None:
    path.write_bytes(data)
    loaded: list[Spec] = []
    no_bug(lambda: loaded.append(load_spec(path)))
    try:
        text = decode(data, str(path))
    except SpecError:
        return
    formatted: list[str] = []
    if no_bug(lambda: formatted.append(format_text(text, str(path)))) is not None:
        return
    assert format_text(formatted[0], str(path)) == formatted[0], "fmt is not idempotent"
    if loaded:
        path.write_text(formatted[0], encoding="utf-8")
        again: list[Spec] = []
        assert no_bug(lambda: again.append(load_spec(path))) is None, "fmt broke a valid spec"
        assert same_spec(loaded[0], again[0]), "fmt changed the meaning of a valid spec"


@settings(FUZZ, max_examples=1500)
@given(data=mutants())
def test_mutated_specs_give_diagnostics_not_crashes(
    data: bytes,
    fuzz_file: Path,
    assert_no_compiler_bug: Callable[[Callable[[], Any]], SpecError | None],
) -> None:
    _check(data, fuzz_file, assert_no_compiler_bug)


_ALPHABET = st.sampled_from(
    [
        "import ",
        "pose ",
        "part ",
        "robot ",
        "human ",
        "agent ",
        "assembly ",
        "settings ",
        "feed ",
        "join ",
        "task ",
        "together ",
        "parallel ",
        "mass ",
        "base ",
        "skills ",
        "capacity ",
        "hold ",
        "pickup ",
        "at ",
        "for ",
        "with ",
        "load ",
        "force ",
        "rpy ",
        "yaw ",
        "objective ",
        "A ",
        "B ",
        "x ",
        "1 ",
        "2.5 kg ",
        "30 s ",
        "90 deg ",
        '"label" ',
        "{ ",
        "} ",
        "( ",
        ") ",
        "[ ",
        "] ",
        ", ",
        ": ",
        "-> ",
        "= ",
        "# c\n",
        "\n",
    ]
)


@settings(FUZZ, max_examples=1000)
@given(words=st.lists(_ALPHABET, max_size=60))
def test_random_token_soup_gives_diagnostics_not_crashes(
    words: list[str],
    fuzz_file: Path,
    assert_no_compiler_bug: Callable[[Callable[[], Any]], SpecError | None],
) -> None:
    _check(("\n" + "".join(words)).encode(), fuzz_file, assert_no_compiler_bug)


@settings(FUZZ, max_examples=300)
@given(data=st.binary(max_size=300))
def test_random_bytes_give_diagnostics_not_crashes(
    data: bytes,
    fuzz_file: Path,
    assert_no_compiler_bug: Callable[[Callable[[], Any]], SpecError | None],
) -> None:
    _check(data, fuzz_file, assert_no_compiler_bug)


def test_deep_nesting_and_long_inputs(
    fuzz_file: Path, assert_user_error: Callable[[Callable[[], Any]], SpecError]
) -> None:
    """The parser is not recursive: nesting or length cannot exhaust Python's stack."""
    for data in (
        b"\nassembly x { join a -> x { " + b"together { " * 5000,
        b"\npose p = " + b"(" * 20000,
        b"\n" + b"{" * 20000,
        b"\npart A { mass " + b"9" * 5000 + b" kg }",
        b"\n" + b"pose p = (0, 0, 0)\n" * 3000,
    ):
        fuzz_file.write_bytes(data)
        assert_user_error(lambda: load_spec(fuzz_file))


def _cli_mutants(count: int) -> list[bytes]:
    rng = random.Random(20240611)
    found = []
    for index in range(count):
        data = SOURCES[index % len(SOURCES)]
        tokens = [m.span() for m in _TOKEN.finditer(data)]
        start, end = tokens[rng.randrange(len(tokens))]
        data = data[:start] + rng.choice(NASTY) + data[end:]
        found.append(data)
    return found


@pytest.mark.parametrize("index", range(2))
def test_the_command_line_never_shows_a_traceback(index: int, tmp_path: Path) -> None:
    path = tmp_path / "broken.asm"
    path.write_bytes(_cli_mutants(2)[index])
    for command in (["check"], ["graph", "--format", "dot"], ["fmt"]):
        result = subprocess.run(
            [sys.executable, "-m", "compiler.cli", *command, str(path)],
            capture_output=True,
            text=True,
            errors="replace",
            timeout=60,
        )
        assert result.returncode in (0, 1), result.stderr
        assert "Traceback" not in result.stderr
        assert "internal error" not in result.stderr
