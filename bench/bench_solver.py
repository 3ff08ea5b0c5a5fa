"""Solver benchmarks: the targets of the allocation issue, on seeded instances from instances.py.

    .venv/bin/python -m bench.bench_solver            # every case, a markdown table on stdout
    .venv/bin/python -m bench.bench_solver --quick    # one seed per case

Targets: 50 tasks x 20 agents proven optimal in <= 1 s; 200 hyperarcs x 8 agents proven optimal
in <= 5 s; 1,000 hyperarcs x 8 agents with the optimal cost proven and the makespan within 5% of
CP-SAT's bound in <= 30 s; CP-SAT at least 10x faster than A* at 40 tasks, with the same cost.
Times are wall-clock seconds of `solve()` (problem reading, DP, CP-SAT and the reproducible pass);
the instance generation is not timed. Two agent teams: "distinct" (every agent its own costs, as
eq. (7) gives agents standing in different places) and "pairs" (agents come in identical pairs,
the symmetric worst case).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

from bench.instances import Instance, sized, with_tasks
from compiler.solve.api import solve
from compiler.solve.solution import Solution


@dataclass
class Row:
    case: str
    team: str
    seed: int
    size: str
    wall_s: float
    status: str
    makespan_gap: float | None
    reproducible: bool
    note: str = ""


def _run(case: str, team: str, seed: int, instance: Instance, time_limit: float) -> Row:
    started = time.perf_counter()
    solution = solve(instance.graph, instance.costs, time_limit=time_limit)
    wall = time.perf_counter() - started
    return Row(case, team, seed, instance.describe(), wall, solution.status,
               _gap(solution), solution.reproducible, solution.method)


def _gap(solution: Solution) -> float | None:
    level = next((lv for lv in solution.levels if lv.name == "makespan"), None)
    return None if level is None else level.gap


def _teams(agents: int) -> dict[str, int]:
    return {"distinct": agents, "pairs": max(1, agents // 2)}


def _scaled(label: str, size: int, agents: int, make: Callable[..., Instance],
            seeds: list[int]) -> list[Row]:
    """One scaling case: each team shape (distinct agent types, or pairs) on every seed."""
    rows = []
    for team, types in _teams(agents).items():
        for seed in seeds:
            instance = make(size, agents, seed=seed, agent_types=types)
            rows.append(_run(label, team, seed, instance, 30.0))
    return rows


def case_50x20(seeds: list[int]) -> list[Row]:
    return _scaled("50 tasks x 20 agents", 50, 20, with_tasks, seeds)


def case_200x8(seeds: list[int]) -> list[Row]:
    return _scaled("200 hyperarcs x 8 agents", 200, 8, sized, seeds)


def case_1000x8(seeds: list[int]) -> list[Row]:
    return _scaled("1,000 hyperarcs x 8 agents", 1000, 8, sized, seeds)


def case_astar(seeds: list[int]) -> list[Row]:
    """40 tasks in two shapes: joins of 2-3 tasks (few bench states), and one task per hyperarc
    with every part fed (many parts, so many bench states for A*)."""
    shapes: dict[str, dict[str, object]] = {
        "deep joins": {},
        "flat": {"max_stages": 1, "together": 0.0, "parallel": 0.0, "in_place": 0.0},
    }
    rows = []
    for shape, overrides in shapes.items():
        for seed in seeds:
            instance = with_tasks(40, 4, seed=seed, **overrides)
            started = time.perf_counter()
            reference = solve(instance.graph, instance.costs, solver="astar", time_limit=600.0)
            astar = time.perf_counter() - started
            started = time.perf_counter()
            cpsat = solve(instance.graph, instance.costs, time_limit=30.0)
            wall = time.perf_counter() - started
            same = abs(reference.cost - cpsat.cost) <= 1e-6
            rows.append(Row("A* vs CP-SAT, 40 tasks", shape, seed, instance.describe(), wall,
                            cpsat.status, _gap(cpsat), cpsat.reproducible,
                            f"A* {astar:.3f} s ({reference.method}); A*/CP-SAT time "
                            f"{astar / wall:.1f}; same cost: {same}"))
    return rows


CASES: dict[str, Callable[[list[int]], list[Row]]] = {
    "50x20": case_50x20, "200x8": case_200x8, "1000x8": case_1000x8, "astar": case_astar,
}


def _table(rows: list[Row]) -> str:
    lines = ["| case | team | seed | instance | wall (s) | status | makespan gap | reproducible "
             "| note |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        gap = "-" if r.makespan_gap is None else f"{100 * r.makespan_gap:.2f}%"
        lines.append(f"| {r.case} | {r.team} | {r.seed} | {r.size} | {r.wall_s:.2f} | "
                     f"{r.status} | {gap} | {'yes' if r.reproducible else 'no'} | {r.note} |")
    return "\n".join(lines)


def _summary(rows: list[Row]) -> str:
    out = []
    for case in dict.fromkeys(r.case for r in rows):
        for team in dict.fromkeys(r.team for r in rows if r.case == case):
            group = [r for r in rows if r.case == case and r.team == team]
            walls = [r.wall_s for r in group]
            proven = sum(r.status == "OPTIMAL" for r in group)
            gaps = [r.makespan_gap for r in group if r.makespan_gap is not None]
            out.append(f"- {case}, {team}: median {statistics.median(walls):.2f} s, worst "
                       f"{max(walls):.2f} s, proven optimal {proven}/{len(group)}, worst makespan"
                       f" gap {100 * max(gaps, default=0.0):.2f}%")
    return "\n".join(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one seed per case")
    parser.add_argument("--only", choices=sorted(CASES), action="append")
    args = parser.parse_args()
    seeds = {"50x20": [1, 2, 3, 4, 5], "200x8": [1, 2, 3, 4, 5, 6, 7, 8, 9],
             "1000x8": [1, 2, 3], "astar": [1, 2, 3]}
    rows: list[Row] = []
    for name in args.only or list(CASES):
        rows.extend(CASES[name](seeds[name][:1] if args.quick else seeds[name]))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(_table(rows))
    print()
    print(_summary(rows))
    print(f"\n(load average at the end: {load:.2f} on {os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
