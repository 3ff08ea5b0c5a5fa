"""A 40-cycle shift: simulate it and solve every cycle again (the shift issue's measure).

    .venv/bin/python -m bench.bench_shift                 # both examples, 5 repeats, a table
    .venv/bin/python -m bench.bench_shift --repeats 3 --cycles 40

Target: under 10 s with a warm reachability cache, for the paper's example
(examples/aluminium_frame.asm) and examples/motor_mount.asm, `--adapt cycle` (a CP-SAT solve per
cycle, through compiler.pipeline.solve_analysis). The analysis (IK, reachability, costs) runs once
before the clock starts, from the warm cache, as `rolecast shift` does before its first cycle; the
time is `run_shift` alone: 40 solves, the fatigue carried, the shift file's model built. `never`
(one solve, 39 cycles carried along it) is beside it for what the solves cost.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from compiler.base.choices import AdaptMode
from compiler.cost.analysis import analyse
from compiler.shift.simulate import ShiftRequest, run_shift

ROOT = Path(__file__).resolve().parents[1]
SPECS = ("examples/aluminium_frame.asm", "examples/motor_mount.asm")
TARGET_S = 10.0


def _time(spec: str, cycles: int, adapt: AdaptMode, repeats: int) -> tuple[list[float], int]:
    analysis = analyse(ROOT / spec)  # warms the cache too, on its first call
    walls = []
    changes = 0
    for _ in range(repeats):
        began = time.perf_counter()
        shift = run_shift(analysis, ShiftRequest(cycles=cycles, adapt=adapt))
        walls.append(time.perf_counter() - began)
        changes = shift.summary.changes
    return walls, changes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cycles", type=int, default=40)
    args = parser.parse_args()
    print(f"| spec | adapt | cycles | median s | min s | max s | changes | target {TARGET_S:g} s |")
    print("|---|---|---|---|---|---|---|---|")
    for spec in SPECS:
        for adapt in ("cycle", "never"):
            walls, changes = _time(spec, args.cycles, adapt, args.repeats)
            median = statistics.median(walls)
            met = "met" if median < TARGET_S else "NOT met"
            print(f"| {spec} | {adapt} | {args.cycles} | {median:.2f} | {min(walls):.2f} | "
                  f"{max(walls):.2f} | {changes} | {met if adapt == 'cycle' else '-'} |")


if __name__ == "__main__":
    main()
