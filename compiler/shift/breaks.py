"""The breaks of a shift and the takt, as a person writes them on the command line.

    --breaks "every 2 h for 15 min"
    --breaks "every 2 h for 15 min, at 4 h for 30 min"
    --takt "3 min"            (or 180, or 180 s: a bare number is seconds, as in a spec)

A clause is `every INTERVAL for LENGTH` (a break each time the shift clock passes a multiple of
the interval) or `at TIME for LENGTH` (one break); clauses are separated by `,`, `;` or `and`.
A time is a number with an optional unit: s, min or h (and their long names). A text that is not
one is a user's mistake, reported as a spec's are, at its column in the argument:

    --breaks:1:9: error: unknown unit of time 'hours'
        1 | every 2 hours for 15 min
          |         ^^^^^
          = hint: did you mean 'hour'?
"""

from __future__ import annotations

import math
import re
import unicodedata
from dataclasses import dataclass
from typing import Literal

from compiler.base.diagnostics import Diagnostic, Span, SpecError, did_you_mean

BREAKS_ARGUMENT = "--breaks"
TAKT_ARGUMENT = "--takt"

UNITS = {"s": 1.0, "sec": 1.0, "second": 1.0, "seconds": 1.0, "min": 60.0, "minute": 60.0,
         "minutes": 60.0, "mins": 60.0, "secs": 1.0, "h": 3600.0, "hr": 3600.0, "hrs": 3600.0,
         "hour": 3600.0, "hours": 3600.0}
"""Units of time a break or a takt may be written in, to seconds."""
SEPARATORS = {",", ";", "and"}

_TOKEN = re.compile(r"\s*(?:(?P<number>[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
                    r"|(?P<word>[A-Za-z]+)|(?P<punct>[,;])|(?P<other>\S))", re.ASCII)
"""ASCII only, as the language: Unicode's digit class would read '٣' (an Arabic-Indic digit)
as 3."""

SHORTEST_BREAK_TIME = 1.0
"""s: the least interval, time or length a break clause may give. A shorter one means nothing
on a shop floor, and at 1e-300 s the clock's arithmetic no longer tells one multiple of the
interval from the next."""


@dataclass(frozen=True)
class BreakRule:
    """One clause: a break every `time` seconds, or once at `time`, for `duration` seconds."""

    kind: Literal["every", "at"]
    time: float
    """s: the interval (`every`) or the shift time the break is due at (`at`)."""
    duration: float
    """s"""

    def __str__(self) -> str:
        return f"{self.kind} {clock(self.time)} for {clock(self.duration)}"


@dataclass(frozen=True)
class Token:
    kind: str
    text: str
    column: int
    """1-based"""


def clock(seconds: float) -> str:
    """A duration as a person reads it: 45 s, 15 min, 2 h, 1 h 30 min."""
    if seconds < 60 or seconds % 60:
        return f"{seconds:g} s"
    minutes = int(seconds // 60)
    hours, rest = divmod(minutes, 60)
    if not hours:
        return f"{minutes} min"
    return f"{hours} h" + (f" {rest} min" if rest else "")


def _tokens(text: str, argument: str) -> list[Token]:
    out: list[Token] = []
    position = 0
    while position < len(text):
        found = _TOKEN.match(text, position)
        if found is None:  # only trailing blanks are left
            break
        kind = found.lastgroup or "other"
        start = found.start(kind)
        if kind == "other":
            char = found.group(kind)
            hint = (f"numbers are written with the digits 0-9; {char!r} is "
                    f"{unicodedata.name(char, 'not one')}"
                    if unicodedata.category(char) == "Nd" else "")
            raise _error(argument, text, start + 1, start + 2,
                         f"unexpected character {char!r}", hint)
        out.append(Token(kind, found.group(kind), start + 1))
        position = found.end()
    return out


def _error(argument: str, text: str, column: int, end: int, message: str,
           *hints: str) -> SpecError:
    span = Span(file=argument, line=1, column=column, end_line=1, end_column=max(end, column + 1))
    error = SpecError([Diagnostic(span, message, tuple(h for h in hints if h))])
    error.sources = {argument: text}
    return error


class _Reader:
    """The tokens of one argument, read left to right; every mistake at its column."""

    def __init__(self, text: str, argument: str) -> None:
        self.text = text
        self.argument = argument
        self.tokens = _tokens(text, argument)
        self.at = 0

    def peek(self) -> Token | None:
        return self.tokens[self.at] if self.at < len(self.tokens) else None

    def fail(self, message: str, *hints: str, token: Token | None = None) -> SpecError:
        token = token or self.peek()
        if token is None:
            end = len(self.text.rstrip()) + 1
            return _error(self.argument, self.text, end, end + 1, message, *hints)
        return _error(self.argument, self.text, token.column, token.column + len(token.text),
                      message, *hints)

    def found(self) -> str:
        token = self.peek()
        return "the end of the text" if token is None else repr(token.text)

    def word(self, *expected: str) -> Token:
        token = self.peek()
        if token is None or token.kind != "word" or token.text.lower() not in expected:
            words = " or ".join(repr(w) for w in expected)
            hint = did_you_mean(token.text.lower(), expected) if token and token.kind == "word" \
                else ""
            raise self.fail(f"expected {words}, found {self.found()}", hint)
        self.at += 1
        return token

    def time(self, what: str, least: float = 0.0) -> float:
        """A number and an optional unit of time, in seconds, more than zero (and at least
        `least` when that is given)."""
        token = self.peek()
        if token is None or token.kind != "number":
            raise self.fail(f"expected {what} (a number of s, min or h), found {self.found()}")
        self.at += 1
        value = float(token.text)
        scale, end = 1.0, token.column + len(token.text)
        unit = self.peek()
        if unit is not None and unit.kind == "word" and unit.text.lower() not in (
                "for", "and", "every", "at"):
            if unit.text.lower() not in UNITS:
                raise self.fail(f"unknown unit of time {unit.text!r}",
                                did_you_mean(unit.text.lower(), [*UNITS, "for"]) or
                                "a time is in s, min or h", token=unit)
            self.at += 1
            scale, end = UNITS[unit.text.lower()], unit.column + len(unit.text)
        seconds = value * scale
        if not math.isfinite(seconds) or seconds > 1e9:
            raise _error(self.argument, self.text, token.column, end,
                         f"{what} of {token.text} is more than 30 years")
        if seconds <= 0:
            raise _error(self.argument, self.text, token.column, end,
                         f"{what} must be more than zero, found {token.text}")
        if seconds < least:
            raise _error(self.argument, self.text, token.column, end,
                         f"{what} of {self.text[token.column - 1:end - 1]} is under "
                         f"{clock(least)}", f"a break's times are {clock(least)} or more")
        return seconds


def parse_breaks(text: str, argument: str = BREAKS_ARGUMENT) -> tuple[BreakRule, ...]:
    """The rules of a `--breaks` text; SpecError (with the column) for anything else."""
    reader = _Reader(text, argument)
    if reader.peek() is None:
        raise reader.fail("no break given: write, for example, 'every 2 h for 15 min'")
    rules: list[BreakRule] = []
    while True:
        head = reader.word("every", "at")
        kind: Literal["every", "at"] = "every" if head.text.lower() == "every" else "at"
        when = reader.time("the interval" if kind == "every" else "the time of the break",
                           SHORTEST_BREAK_TIME)
        reader.word("for")
        length = reader.time("the length of the break", SHORTEST_BREAK_TIME)
        if kind == "every" and length >= when:
            raise _error(argument, text, head.column, reader.tokens[reader.at - 1].column + len(
                reader.tokens[reader.at - 1].text),
                f"a break of {clock(length)} every {clock(when)} leaves no time to work",
                "the interval must be longer than the break")
        rules.append(BreakRule(kind, when, length))
        token = reader.peek()
        if token is None:
            break
        if token.text.lower() not in SEPARATORS:
            raise reader.fail(f"expected ',', ';' or 'and' before another break, found "
                              f"{reader.found()}")
        reader.at += 1
    share = sum(r.duration / r.time for r in rules if r.kind == "every")
    if share >= 1.0:
        raise _error(argument, text, 1, len(text.rstrip()) + 1,
                     f"these breaks take {100 * share:.0f}% of the time: none is left to work")
    return tuple(rules)


def parse_duration(text: str, argument: str = TAKT_ARGUMENT, what: str = "the takt") -> float:
    """A time such as `180`, `180 s` or `3 min`, in seconds; SpecError for anything else."""
    reader = _Reader(text, argument)
    seconds = reader.time(what)
    if reader.peek() is not None:
        raise reader.fail(f"unexpected {reader.found()} after {what}")
    return seconds
