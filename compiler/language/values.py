"""What every construct's lowering shares: the diagnostics, the symbol table, the source texts,
and the values the language writes everywhere (numbers with units, vectors, placements).

A quantity is converted to SI here, once; past lowering no unit exists.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from lark import Token, Tree

from compiler.base.diagnostics import Collector, Span
from compiler.base.units import UNITS, convert, expected_words
from compiler.language.names import Names, article
from compiler.language.parse import span_of
from compiler.language.spec import Placement


def trees_of(children: Iterable[object]) -> list[Tree]:
    return [c for c in children if isinstance(c, Tree)]


def tokens_of(children: Iterable[object]) -> list[Token]:
    return [c for c in children if isinstance(c, Token)]


def unit_of(quantity: Tree) -> str | None:
    units = [c for c in quantity.children if isinstance(c, Tree) and c.data == "unit"]
    return str(units[0].children[0]) if units else None


def first_name(tree: Tree) -> Token | None:
    for child in tree.children:
        if isinstance(child, Token) and child.type == "NAME":
            return child
    return None


def string_of(token: Token) -> str:
    """The text of a STRING token, its quotes and escapes removed."""
    body = str(token)[1:-1]
    return body.replace('\\"', '"').replace("\\\\", "\\")


class Lowering:
    """The state every construct's lowering shares, and the value checks they all make."""

    def __init__(self, errors: Collector, names: Names, texts: dict[str, str]) -> None:
        self.errors = errors
        self.names = names
        self.texts = texts
        """Every file's text by display name (a setting's layout is read off it)."""

    def quantity(self, tree: Tree, file: str, expected: tuple[str, ...], what: str) -> float | None:
        number = tree.children[0]
        assert isinstance(number, Token)
        unit = unit_of(tree)
        span = span_of(tree, file)
        value = float(number)
        if not math.isfinite(value) or abs(value) > 1e12:
            self.errors.error(span, f"the number {number} is too large for {what}")
            return None
        if unit is None and "angle" in expected and abs(value) > 2 * math.pi:
            # A bare angle is radians: `yaw 180` turned the agent by 180 rad (about 93 deg of
            # remainder), silently, where 180 deg was meant.
            self.errors.warning(
                span, f"a bare angle is in radians: {number} ({what}) is {number} rad, more "
                "than a full turn", f"write `{number} deg` if degrees were meant, or `{number} "
                "rad` to keep radians")
        result = convert(value, unit, expected)
        if result is None:
            assert unit is not None
            dimension = UNITS[unit][0]
            self.errors.error(
                span,
                f"{what} expects {expected_words(expected)}, "
                f"found '{unit}' ({article(dimension)} {dimension})",
            )
            return None
        return result

    def positive(self, value: float | None, span: Span, what: str, zero_ok: bool = False) -> None:
        if value is None:
            return
        if value < 0 or (value == 0 and not zero_ok):
            bound = "zero or more" if zero_ok else "more than zero"
            self.errors.error(span, f"{what} must be {bound}")

    def vec(self, tree: Tree, file: str, what: str) -> tuple[float, float, float]:
        values = [self.quantity(q, file, ("length",), what) for q in trees_of(tree.children)]
        x, y, z = (v if v is not None else 0.0 for v in values)
        return (x, y, z)

    def placement(self, vec: Tree, orientations: list[Tree], file: str, what: str) -> Placement:
        position = self.vec(vec, file, what)
        rpy = (0.0, 0.0, 0.0)
        seen: dict[str, Span] = {}
        for orient in orientations:
            span = span_of(orient, file)
            if orient.data in seen or (seen and orient.data != next(iter(seen))):
                self.errors.error(
                    span,
                    f"{what} has its orientation given twice",
                    "give either `rpy (r, p, y)` or `yaw a`, once",
                )
                continue
            seen[orient.data] = span
            if orient.data == "rpy":
                angles = [
                    self.quantity(q, file, ("angle",), "rpy")
                    for q in trees_of(trees_of(orient.children)[0].children)
                ]
                r, p, y = (a if a is not None else 0.0 for a in angles)
                rpy = (r, p, y)
            else:
                yaw = self.quantity(trees_of(orient.children)[0], file, ("angle",), "yaw")
                rpy = (0.0, 0.0, yaw or 0.0)
        return Placement(position=position, rpy=rpy, span=span_of(vec, file))
