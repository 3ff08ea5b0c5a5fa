"""The symbol table of a spec: every declared name by kind, with where it was first declared.

It tells "unknown" from "of the wrong kind" (`'bench' is a pose, not a part`), and names the
first declaration when a name is declared twice.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from compiler.base.diagnostics import Collector, Span, did_you_mean

KINDS = ("pose", "part", "agent type", "agent", "subassembly", "task")


@dataclass
class Names:
    """Every declared name by kind, with its first span, to tell 'unknown' from 'wrong kind'."""

    by_kind: dict[str, dict[str, Span]] = field(default_factory=lambda: {k: {} for k in KINDS})

    def declare(self, kind: str, name: str, span: Span, errors: Collector) -> bool:
        table = self.by_kind[kind]
        if name in table:
            errors.error(
                span,
                f"{kind} '{name}' is declared twice",
                f"rename one of them; {kind} names must be unique",
                notes=[(table[name], "first declared here")],
            )
            return False
        table[name] = span
        return True

    def kind_of(self, name: str) -> str | None:
        for kind, table in self.by_kind.items():
            if name in table:
                return kind
        return None

    def check(self, name: str, span: Span, kinds: tuple[str, ...], errors: Collector) -> bool:
        if any(name in self.by_kind[k] for k in kinds):
            return True
        wanted = " or ".join(kinds)
        other = self.kind_of(name)
        if other is not None:
            errors.error(
                span, f"'{name}' is {article(other)} {other}, not {article(wanted)} {wanted}"
            )
        else:
            candidates: list[str] = []
            for kind in kinds:
                candidates.extend(self.by_kind[kind])
            errors.error(span, f"unknown {wanted} '{name}'", did_you_mean(name, candidates))
        return False


def article(word: str) -> str:
    return "an" if word[0] in "aeiou" else "a"
