"""Benchmark of the cost stage on the shipped examples: reachability, costs, solve, per example.

    .venv/bin/python bench/bench_costs.py [--workers 1] [--root CHECKOUT] [EXAMPLE ...]

Each example is compiled cold (no reachability cache) by `compiler.pipeline`, its stages timed
apart: `reachability` (every IK job: D of eq. 2 and the configurations at each pose), `costs`
(the cost table: the hand of every chain, the posture at every target, the transports' path
points) and `solve` (with accumulated fatigue, every round of solve and recomputed costs).
`--root` imports `compiler` from another checkout (an older version of the code) so that two
versions can be timed in the same session, process against process; the examples are that
checkout's. The figures are wall seconds of this process, one run each: pair two runs of the
whole command against each other for a ratio.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("examples", nargs="*")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--root", type=Path, default=Path(__file__).resolve().parent.parent)
    args = parser.parse_args()
    root = args.root.resolve()
    sys.path.insert(0, str(root))
    from compiler.andor.graph import build_graph
    from compiler.andor.load import load_spec
    from compiler.bodies.agents import load_agent_models
    from compiler.cost.agent_bodies import AgentBodies
    from compiler.cost.builder import build_costs
    from compiler.pipeline import Analysis, solve_analysis
    from compiler.reach.pool import reachability
    from compiler.reach.problem import reach_problems

    names = args.examples or ["aluminium_frame", "motor_mount", "control_box"]
    print(f"compiler from {Path(sys.modules['compiler'].__file__ or '').parent}")
    print(f"{'example':18} {'indices':>7} {'reach s':>8} {'costs s':>8} {'solve s':>8}")
    for name in names:
        path = root / "examples" / f"{name}.asm"
        spec = load_spec(path)
        graph = build_graph(spec)
        agents = load_agent_models(spec)
        problems = reach_problems(spec, agents)
        began = time.perf_counter()
        reach = reachability(problems, workers=args.workers, cache=None)
        reached = time.perf_counter()
        costs, builder = build_costs(spec, graph, AgentBodies(spec, agents, reach))
        costed = time.perf_counter()
        solve_analysis(Analysis(spec, graph, agents, reach, costs, builder))
        solved = time.perf_counter()
        print(f"{name:18} {len(problems):7d} {reached - began:8.2f} {costed - reached:8.2f} "
              f"{solved - costed:8.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
