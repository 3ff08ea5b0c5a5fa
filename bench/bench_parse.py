"""What the shipped parse tables buy: `rolecast check` with them, and with the tables built here.

    .venv/bin/python bench/bench_parse.py shipped|built [SPEC]

Runs `rolecast check SPEC` (default: the paper's example) in this process. `built` hides the
shipped tables (compiler/_parse_tables.py), so the parser builds its LALR tables in
memory as it would without them, which is what every command paid before lark's pickle
cache. Time the two as whole processes, paired, with an external timer (`/usr/bin/time -v`,
or hyperfine).
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main() -> int:
    mode = sys.argv[1] if len(sys.argv) > 1 else "shipped"
    spec = sys.argv[2] if len(sys.argv) > 2 else str(ROOT / "examples" / "aluminium_frame.asm")
    if mode == "built":
        sys.modules["compiler._parse_tables"] = None  # type: ignore[assignment]  # import fails
    elif mode != "shipped":
        print("usage: bench_parse.py shipped|built [SPEC]", file=sys.stderr)
        return 2
    from compiler.cli import main as rolecast

    return rolecast(["check", spec])


if __name__ == "__main__":
    sys.exit(main())
