"""Dashboard latency: start-up on a compiled plan, and key-to-screen time per event at 200 tasks.

    .venv/bin/python bench/bench_dashboard.py [--tasks 200] [--events 300] [--runs 5]

Start-up is measured as a user sees it: a fresh interpreter, from its launch until the dashboard
is drawn with the plan loaded (imports, reading the plan, opening the log, the first layout).
Per event, the key `n` (apply the next event) is pressed and timed until Textual has processed it
and repainted; the Session's own share (`step` alone) is timed apart. Textual runs headless here,
so the figures leave out only the terminal's own drawing.

The 200-task plan is the run tests' generated plan (tests/exec_fixtures.py `big_plan`): robots
feed parts, workers join them pairwise with a robot holding, every step with a static torque and
every agent with its fatigue model, so that gestures, hand-overs and fatigue run too; it passes
`verify`, as `run` requires.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
TARGETS = {"startup_s": 1.5, "key_to_screen_ms": 50.0}


def example_plan(where: Path) -> Path:
    from compiler.pipeline import compile_spec
    from compiler.plan import write_plan

    _, _, plan = compile_spec(ROOT / "examples" / "aluminium_frame.asm")
    path = where / "frame.plan.json"
    write_plan(plan, path)
    return path


def big_plan(where: Path, tasks: int) -> Path:
    """The run tests' generated plan of about `tasks` tasks (tests/exec_fixtures.py): robots feed
    parts that workers join pairwise with a robot holding, every step with a static torque and
    every agent with its fatigue model, so that gestures, hand-overs and fatigue all run. (The
    plan this bench once generated from a solver's answer carried no fatigue model and does not
    verify: `run` refuses it.)"""
    sys.path[:0] = [str(ROOT), str(ROOT / "tests")]
    from exec_fixtures import big_plan as generated

    data = generated(tasks)
    path = where / f"big{len(data['tasks'])}.plan.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    return path


async def _until_live(app: Any, pilot: Any, timeout: float = 30.0) -> None:
    deadline = time.perf_counter() + timeout
    while not app._live:
        if time.perf_counter() > deadline:
            raise RuntimeError("the dashboard did not come up")
        await pilot.pause(0.005)


# -- start-up: a fresh interpreter until the dashboard is drawn ---------------------------------


def _child_startup(plan: str, log: str) -> None:
    """Runs in the child: the same calls as `rolecast run PLAN`, headless, then report."""
    from compiler.execution.events import WorkerSim
    from compiler.execution.replanning import SolverReplan
    from compiler.execution.runlog import open_run
    from compiler.execution.start import read_plan_to_run
    from tui.app import make_app

    async def main() -> None:
        data = read_plan_to_run(plan)
        start = open_run(data, plan_path=plan, log_path=log, resume=False, sim=WorkerSim(),
                         seed=0, replan=SolverReplan(data))
        app = make_app(start=start, paused=True)
        async with app.run_test(size=(100, 30)) as pilot:
            await _until_live(app, pilot)
            print("LIVE", flush=True)
            await pilot.press("q")

    asyncio.run(main())


def startup(plan: Path, runs: int) -> list[float]:
    times = []
    for k in range(runs):
        with tempfile.TemporaryDirectory() as tmp:
            log = str(Path(tmp) / f"run{k}.plan.log")
            began = time.perf_counter()
            child = subprocess.Popen(
                [sys.executable, __file__, "--startup-child", str(plan), log],
                stdout=subprocess.PIPE, text=True, cwd=ROOT)
            assert child.stdout is not None
            for line in child.stdout:
                if line.startswith("LIVE"):
                    times.append(time.perf_counter() - began)
                    break
            child.wait(timeout=60)
    return times


# -- per event ------------------------------------------------------------------------------------


async def key_to_screen(plan: Path, events: int) -> tuple[list[float], int, list[str]]:
    """Per event: from the key `n` being sent to the end of the first repaint showing it.

    The repaints are timed by wrapping the screen's compositor refresh (what writes a frame);
    Pilot's own waiting between keys is not counted.
    """
    from compiler.execution.events import WorkerSim
    from compiler.execution.runlog import open_run
    from compiler.execution.start import read_plan_to_run
    from tui.app import make_app

    with tempfile.TemporaryDirectory() as tmp:
        data = read_plan_to_run(plan)
        start = open_run(data, plan_path=str(plan), log_path=Path(tmp) / "k.plan.log",
                         resume=False, sim=WorkerSim(), seed=0, replan=None)
        app = make_app(start=start, paused=True)
        times: list[float] = []
        kinds: list[str] = []
        frames: list[float] = []
        handled: list[float] = []
        async with app.run_test(size=(100, 30)) as pilot:
            await _until_live(app, pilot)
            screen = app.screen
            paint = screen._compositor_refresh

            def timed_paint() -> None:
                paint()
                frames.append(time.perf_counter())

            screen._compositor_refresh = timed_paint  # type: ignore[method-assign]
            step = app.action_step

            def timed_step() -> None:
                step()
                handled.append(time.perf_counter())

            app.action_step = timed_step  # type: ignore[method-assign]
            session = app.session
            assert session is not None
            for _ in range(events):
                if session.peek() is None:
                    break
                sent = time.perf_counter()
                await pilot.press("n")
                while not frames or not handled or frames[-1] < handled[-1]:
                    await pilot.pause(0.001)
                times.append(next(f for f in frames if f >= handled[-1]) - sent)
                kinds.append(str(session.events[-1]["type"]))
        start.log.close()
        worst = sorted(zip(times[1:], kinds[1:], strict=True), reverse=True)[:3]
        return times, len(data.tasks), [f"{k} {t * 1e3:.0f} ms" for t, k in worst]


def session_steps(plan: Path) -> tuple[list[float], int]:
    from compiler.execution.events import WorkerSim
    from compiler.execution.session import Session
    from compiler.execution.start import read_plan_to_run

    session = Session(read_plan_to_run(plan), sim=WorkerSim(), seed=0)
    times = []
    while True:
        began = time.perf_counter()
        event = session.step()
        if event is None:
            break
        times.append(time.perf_counter() - began)
    return times, len(session.events)


def _summary(values: list[float], scale: float) -> dict[str, float]:
    ordered = sorted(values)
    return {"median": statistics.median(ordered) * scale,
            "p95": ordered[int(0.95 * (len(ordered) - 1))] * scale, "max": ordered[-1] * scale}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--tasks", type=int, default=200)
    parser.add_argument("--events", type=int, default=300)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--startup-child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.startup_child:
        _child_startup(*args.startup_child)
        return
    results: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        plans = {"example (8 tasks)": example_plan(Path(tmp)),
                 f"generated ({args.tasks} tasks)": big_plan(Path(tmp), args.tasks)}
        for label, plan in plans.items():
            up = startup(plan, args.runs)
            keys, count, worst = asyncio.run(key_to_screen(plan, args.events))
            steps, total = session_steps(plan)
            results[label] = {
                "tasks": count, "startup_s": _summary(up, 1.0),
                "key_to_screen_ms": _summary(keys[1:], 1e3), "keys": len(keys) - 1,
                "first_key_ms": keys[0] * 1e3, "slowest": worst,
                "session_step_ms": _summary(steps, 1e3), "events": total,
            }
    for label, r in results.items():
        print(f"{label}: {r['tasks']} tasks, {r['events']} events in a whole run")
        print(f"  start-up (fresh process → dashboard drawn), {args.runs} runs: "
              f"median {r['startup_s']['median']:.2f} s, max {r['startup_s']['max']:.2f} s "
              f"(target ≤ {TARGETS['startup_s']} s)")
        k = r["key_to_screen_ms"]
        print(f"  first key after start-up (one-off warm-up): {r['first_key_ms']:.0f} ms")
        print(f"  key n → screen updated, {r['keys']} more events: median {k['median']:.1f} ms, "
              f"p95 {k['p95']:.1f} ms, max {k['max']:.1f} ms "
              f"(target ≤ {TARGETS['key_to_screen_ms']:.0f} ms); slowest: "
              + ", ".join(r["slowest"]))
        s = r["session_step_ms"]
        print(f"  Session.step alone: median {s['median']:.3f} ms, p95 {s['p95']:.3f} ms, "
              f"max {s['max']:.3f} ms")
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
