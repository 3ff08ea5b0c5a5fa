"""The reproducible pass on Brandimarte's MK08 job shop (bench/brandimarte.py), whole `solve()`.

    .venv/bin/python -m bench.bench_reproducible               # the solver as it is
    .venv/bin/python -m bench.bench_reproducible --legacy      # the passes before the change

Prints one line: the instance, the status, the makespan, whether the plan is reproducible, the
method, the first 12 hex digits of the plan's sha256 (the same on every run when reproducible)
and the wall time of `solve()` (problem reading, DP, first pass, reproducible pass).
`--legacy` puts back the searches the reproducible pass used before (every one hinted with the
greedy plan, the interleaved search last with no work budget) and no share of the time limit, to
time the difference as a whole process beside this one (the first pass is the same in both).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time

from bench.brandimarte import fjsp_instance
from compiler.solve import cpsat
from compiler.solve.api import solve

_SET_TIMES, _RESTARTS = cpsat._SET_TIMES, cpsat._RESTARTS
LEGACY_PASSES: tuple[tuple[bool, bool, dict[str, object]], ...] = (
    (True, True, {"search_branching": _SET_TIMES, "max_deterministic_time": 0.05}),
    (True, False, {"max_deterministic_time": 0.25}),
    (True, True, {"search_branching": _RESTARTS, "max_deterministic_time": 0.25}),
    (True, False, {"max_deterministic_time": 1.0}),
    (True, True, {"search_branching": _RESTARTS, "max_deterministic_time": 1.0}),
    (True, False, {"interleave_search": True, "interleave_batch_size": 24}),
)
"""The passes of the previous commit, in this module's format (all hinted)."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--legacy", action="store_true", help="the passes before the change")
    parser.add_argument("--jobs", type=int, default=None, help="the first N jobs only")
    parser.add_argument("--time-limit", type=float, default=30.0)
    args = parser.parse_args()
    if args.legacy:
        cpsat.REPRODUCE_PASSES = LEGACY_PASSES
        cpsat.REPRODUCE_SHARE, cpsat.REPRODUCE_FLOOR = 1.0, 0.0
    instance = fjsp_instance(jobs=args.jobs)
    started = time.perf_counter()
    solution = solve(instance.graph, instance.costs, time_limit=args.time_limit)
    wall = time.perf_counter() - started
    plan = json.dumps(solution.model_dump(mode="json", include={"assignment", "chosen"}),
                      sort_keys=True)
    digest = hashlib.sha256(plan.encode()).hexdigest()[:12]
    print(f"MK08{'' if args.jobs is None else f' (first {args.jobs} jobs)'}: "
          f"{instance.describe()}; {solution.status}, makespan {solution.makespan:.0f} s, "
          f"reproducible {solution.reproducible}, {solution.method}, plan {digest}, "
          f"{wall:.2f} s"
          f"{' (legacy passes)' if args.legacy else ''}")


if __name__ == "__main__":
    main()
