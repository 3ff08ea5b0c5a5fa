"""`python -m tui PLAN_OR_SPEC [...]`: `rolecast run` itself, for use without the installed script
(the same arguments, the same checks, the same exit status)."""

from __future__ import annotations

import sys

from compiler.cli import main


def run(argv: list[str] | None = None) -> int:
    return main(["run", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(run())
