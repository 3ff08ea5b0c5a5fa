"""Benchmark of the reachability index D = R/N (eq. 2): one index at a time, on one core.

    .venv/bin/python bench/bench_dexterity.py [--repeats 15] [--reference] [--brute] [--root DIR]

Each figure is the median wall time (and CPU time) of `reachability([problem], workers=1,
cache=None)` over the repeats, after one warm-up run that loads the model (model loading is
timed on its own). N = 100,
r = 25 mm, 60 deg turns: the paper's settings. A human index is both hands (two IK jobs).
`--reference` also times the straightforward loop the pre-check replaces: placo alone from the
rest pose at every (point, turn), with the same convergence test, and reports its D beside ours.
`--brute` reports, for the Panda rows, D by the brute-force search of tests/test_dexterity.py
(pinocchio only: the ready pose and 30 random restarts per point and turn) on the same points:
the D that our index should find (10-35 s a pose).
The paper's example is then compiled cold (empty cache, 2 workers) and warm.
`--root DIR` imports `compiler` from another checkout (an older version of the code), to time
two versions in one session on the same cases.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if "--root" in sys.argv[:-1]:
    ROOT = Path(sys.argv[sys.argv.index("--root") + 1]).resolve()
sys.path.insert(0, str(ROOT))

from compiler.base.diagnostics import Span  # noqa: E402
from compiler.bodies.human_urdf import human_urdf  # noqa: E402
from compiler.bodies.ik_settings import Tolerances  # noqa: E402
from compiler.bodies.kinematics import AgentModel  # noqa: E402
from compiler.bodies.urdf import read_urdf  # noqa: E402
from compiler.language.spec import Placement  # noqa: E402
from compiler.reach.pool import jobs_of, reachability  # noqa: E402
from compiler.reach.problem import ReachProblem  # noqa: E402
from compiler.reach.sampling import about_z, sphere_frames, turns  # noqa: E402
from compiler.reach.solvers import chain_solvers  # noqa: E402

SPAN = Span(file="bench", line=1, column=1, end_line=1, end_column=1)
COBOT = Placement(position=(0.0, 0.0, 0.0), span=SPAN)
WORKER = Placement(position=(1.10, 0.0, -0.75), rpy=(0.0, 0.0, math.pi), span=SPAN)
UR5 = Placement(position=(0.0, -0.85, 0.0), span=SPAN)
TARGETS_MS = {"panda": 15.0, "human": 150.0, "ur5": 15.0}
"""Targets of issue 4: a Panda index <= 15 ms median, a human index (both hands) <= 150 ms."""


def cases() -> list[tuple[str, str, ReachProblem]]:
    panda = read_urdf(ROOT / "robots" / "panda.urdf")
    human = human_urdf(1.75, 75.0)

    def robot(where: tuple[float, float, float]) -> ReachProblem:
        return ReachProblem(agent="cobot", pose=str(where), kind="robot", urdf=panda,
                            base=COBOT, position=where)

    def person(where: tuple[float, float, float]) -> ReachProblem:
        return ReachProblem(agent="operator", pose=str(where), kind="human", urdf=human,
                            base=WORKER, position=where)

    def ur5(where: tuple[float, float, float]) -> ReachProblem:
        return ReachProblem(agent="ur", pose=str(where), kind="robot", tcp=("tool0",),
                            urdf=read_urdf(ROOT / "robots" / "ur5.urdf"), base=UR5,
                            position=where)

    turned = (0.1, 0.0, math.pi / 2)

    return [
        ("panda", "reachable, in front (0.50, 0, 0.30)", robot((0.50, 0.0, 0.30))),
        ("panda", "reachable, paper's bench (0.55, 0, 0.10)", robot((0.55, 0.0, 0.10))),
        ("panda", "reachable, paper's storage_sp (-0.20, -0.45, 0.05)",
         robot((-0.20, -0.45, 0.05))),
        ("panda", "unreachable, inside the reach bound (1.00, 0, 0.33)",
         robot((1.00, 0.0, 0.33))),
        ("panda", "unreachable, far (5, 5, 5)", robot((5.0, 5.0, 5.0))),
        ("human", "reachable, paper's bench, both hands", person((0.55, 0.0, 0.10))),
        ("human", "reachable, (0.75, 0.20, 0.30), both hands", person((0.75, 0.20, 0.30))),
        ("human", "unreachable, paper's storage_sp, both hands", person((-0.20, -0.45, 0.05))),
        ("panda", "oriented, (0.50, 0.10, 0.20) rpy (0.1, 0, 90 deg)",
         replace(robot((0.50, 0.10, 0.20)), rpy=turned)),
        ("human", "oriented, (0.50, 0.10, 0.20) rpy (0.1, 0, 90 deg), both hands",
         replace(person((0.50, 0.10, 0.20)), rpy=turned)),
        ("ur5", "reachable, control_box's hinge (0.60, -0.42, 0.17)", ur5((0.60, -0.42, 0.17))),
    ]


def median_ms(problem: ReachProblem, repeats: int) -> tuple[float, float, int]:
    """(median wall ms, median CPU ms of this process, R); CPU time is what other processes
    on a shared machine disturb least."""
    reachability([problem], workers=1)
    wall, cpu, result = [], [], None
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = reachability([problem], workers=1)[problem.key]
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    assert result is not None
    return 1e3 * statistics.median(wall), 1e3 * statistics.median(cpu), result.R


def reference(problem: ReachProblem, repeats: int) -> tuple[float, int]:
    """placo alone: every (point, turn) from the rest pose, no pre-check (both hands: the max)."""
    best_r, total = 0, 0.0
    for job in jobs_of(problem, Tolerances()):
        s = chain_solvers(job.urdf, job.kind, job.source, job.tcp, job.tolerances, job.loop)
        points, frames = sphere_frames(np.asarray(job.centre), job.radius, job.samples, job.seed)
        times = []
        for _ in range(max(1, repeats // 5)):
            start, reached = time.perf_counter(), 0
            for point, frame in zip(points, frames, strict=True):
                for k in range(turns(job.step)):
                    target = np.eye(4)
                    target[:3, :3], target[:3, 3] = frame @ about_z(k * job.step), point
                    if s.placo.solve(target) is not None:
                        reached += 1
                        break
            times.append(time.perf_counter() - start)
        total += statistics.median(times)
        best_r = max(best_r, reached)
    return 1e3 * total, best_r


def brute_force(problem: ReachProblem) -> int:
    """R by the brute-force search of the tests (imported from there: one implementation)."""
    sys.path.insert(0, str(ROOT / "tests"))
    from test_dexterity import brute_force_reach

    return round(brute_force_reach(problem) * problem.samples)


def compile_example(workers: int) -> tuple[float, float]:
    from compiler.pipeline import analyse

    spec = ROOT / "examples" / "aluminium_frame.asm"
    with tempfile.TemporaryDirectory() as cache:
        os.environ["ROLECAST_CACHE_DIR"] = cache
        start = time.perf_counter()
        analyse(spec, workers=workers, use_cache=True)
        cold = time.perf_counter() - start
        start = time.perf_counter()
        analyse(spec, workers=workers, use_cache=True)
        warm = time.perf_counter() - start
    return cold, warm


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--reference", action="store_true",
                        help="also time placo alone at every (point, turn)")
    parser.add_argument("--brute", action="store_true",
                        help="also report the brute-force D of the Panda rows")
    parser.add_argument("--no-compile", action="store_true",
                        help="skip compiling examples/aluminium_frame.asm")
    parser.add_argument("--root", type=Path, help="import compiler from this checkout")
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f} (2 cores)")
    for name, text in (("panda", read_urdf(ROOT / "robots" / "panda.urdf")),
                       ("human", human_urdf(1.75, 75.0))):
        start = time.perf_counter()
        AgentModel(text, "robot" if name == "panda" else "human")
        print(f"model load {name}: {1e3 * (time.perf_counter() - start):.1f} ms")
    header = "| agent | pose | R/N | median wall ms | median CPU ms | target (wall) |"
    if args.reference:
        header += " placo alone: R/N, ms |"
    if args.brute:
        header += " brute force: R/N |"
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    for agent, label, problem in cases():
        ms, cpu, r = median_ms(problem, args.repeats)
        target = TARGETS_MS[agent]
        verdict = "met" if ms <= target else "NOT met"
        row = f"| {agent} | {label} | {r}/100 | {ms:.1f} | {cpu:.1f} | {verdict} (<= {target:g}) |"
        if args.reference:
            ref_ms, ref_r = reference(problem, args.repeats)
            row += f" {ref_r}/100, {ref_ms:.0f} |"
        if args.brute:
            row += f" {brute_force(problem)}/100 |" if agent == "panda" else " |"
        print(row, flush=True)
    if not args.no_compile:
        cold, warm = compile_example(workers=2)
        print(f"compile examples/aluminium_frame.asm, 2 workers: cold {cold:.2f} s "
              f"(target 5 s), warm {warm:.2f} s (target 1 s)")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
