"""A spec with thousands of errors: `rolecast check` must stay linear and print a bounded report.

    .venv/bin/python bench/bench_diagnostics.py write FILE [--count 8000]
    .venv/bin/rolecast check FILE > /dev/null 2> report.txt

`write` makes the worst case found by the adversarial pass: a 64 KB spec whose one agent lists
the skill `pickup` 8,000 times on one line, so every duplicate is an error on a 64 KB source
line. Time the `check` as a whole process with an external timer (`/usr/bin/time -v` gives the
wall time and the peak memory) and look at the size of the report.
"""

from __future__ import annotations

import argparse
from pathlib import Path

HEADER = """
import "panda"
import "worker"

pose bench = (0.55, 0, 0.10)
part A { mass 1 kg }
part B { mass 1 kg }
assembly AB {
  feed A: pickup A at bench
  feed B: pickup B at bench
  join A, B -> AB { task t: hold A at bench }
}
agent operator : worker { base (1.10, 0, -0.75) }
"""


def spec(count: int) -> str:
    skills = ", ".join(["pickup"] * count)
    return HEADER + f"agent cobot : panda {{ base (0, 0, 0) skills {skills} }}\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=("write",))
    parser.add_argument("file")
    parser.add_argument("--count", type=int, default=8000)
    args = parser.parse_args()
    text = spec(args.count)
    Path(args.file).write_text(text, encoding="utf-8")
    print(f"wrote {args.file}: {len(text.encode()):,} bytes, {args.count - 1:,} duplicate skills")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
