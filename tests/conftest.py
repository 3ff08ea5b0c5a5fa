"""What several test files share: where the project is, and the line between a user's mistake
and a bug in rolecast.

A spec, however broken, may only ever make the compiler raise `SpecError` (a user error, with
positions and messages); any other exception escaping it is a compiler bug. The two fixtures
below are the tests' way of saying which of the two a call may do.
"""

from __future__ import annotations

import re
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from compiler.base.diagnostics import SpecError

ROOT = Path(__file__).resolve().parents[1]

LARK_WORDS = re.compile(
    r"__ANON|\$END|\b(LBRACE|RBRACE|LPAR|RPAR|LSQB|RSQB|COMMA|COLON|EQUAL|NAME|NUMBER|STRING)\b"
)
"""Lark's names for tokens: a user should never read them in a diagnostic."""


def _check_diagnostics(error: SpecError) -> None:
    assert error.diagnostics, "a SpecError must carry at least one diagnostic"
    keys = [d.sort_key() for d in error.diagnostics]
    assert keys == sorted(keys), "diagnostics are reported sorted by position"
    for diagnostic in error.diagnostics:
        span = diagnostic.span
        assert span.line >= 1 and span.column >= 1, diagnostic
        assert diagnostic.message.strip(), diagnostic
        # Hints may quote the language in backticks (`agent NAME : TYPE`); the rest is words.
        words = [diagnostic.message] + [re.sub(r"`[^`]*`", "", h) for h in diagnostic.hints]
        for text in words:
            assert not LARK_WORDS.search(text), f"lark token name in {text!r}"


def _user_error(call: Callable[[], Any]) -> SpecError:
    """Run `call`, which must fail with a SpecError; return it."""
    try:
        call()
    except SpecError as error:
        _check_diagnostics(error)
        return error
    except Exception as exc:  # noqa: BLE001 - anything else is what this helper exists to catch
        pytest.fail(f"compiler bug: {type(exc).__name__} escaped\n{traceback.format_exc()}")
    pytest.fail("expected the spec to be rejected with diagnostics, but it was accepted")


def _no_compiler_bug(call: Callable[[], Any]) -> SpecError | None:
    """Run `call`: a clean result or a SpecError are both fine; return the SpecError, if any."""
    try:
        call()
    except SpecError as error:
        _check_diagnostics(error)
        return error
    except Exception as exc:  # noqa: BLE001
        pytest.fail(f"compiler bug: {type(exc).__name__} escaped\n{traceback.format_exc()}")
    return None


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The project's checkout: specs/, examples/ and robots/ are under it."""
    return ROOT


@pytest.fixture(scope="session")
def assert_user_error() -> Callable[[Callable[[], Any]], SpecError]:
    """`assert_user_error(lambda: load_spec(path))`: must raise SpecError, never anything else."""
    return _user_error


@pytest.fixture(scope="session")
def assert_no_compiler_bug() -> Callable[[Callable[[], Any]], SpecError | None]:
    """`assert_no_compiler_bug(lambda: ...)`: may succeed or raise SpecError, nothing else."""
    return _no_compiler_bug
