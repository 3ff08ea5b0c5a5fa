"""`rolecast compile` as a user runs it: golden plans for the shipped examples, explained
infeasibility, model errors at the spec line that caused them, accumulated fatigue."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden"
EXAMPLES = sorted((ROOT / "examples").glob("*.asm"))
VOLATILE = {"wall_s"}
"""Keys whose value is a measurement of this run, not part of the answer."""


def _rolecast(*args: str, cache: Path, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(cache))
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def _stable(value: Any) -> Any:
    """The plan without run-time measurements, floats rounded to what is meaningful (1e-6), and
    no -0.0."""
    if isinstance(value, dict):
        return {k: _stable(v) for k, v in value.items() if k not in VOLATILE}
    if isinstance(value, list):
        return [_stable(v) for v in value]
    if isinstance(value, float):
        return round(value, 6) + 0.0  # + 0.0: the sign of a rounding residue is the BLAS's
    return value


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda p: p.stem)
def test_compile_matches_the_golden_plan(example: Path, tmp_path: Path) -> None:
    """The same spec gives the same plan: regenerate with ROLECAST_REGOLD=1 after a reviewed
    change of the answer."""
    out = tmp_path / f"{example.stem}.plan.json"
    result = _rolecast("compile", str(example.relative_to(ROOT)), "-o", str(out),
                       cache=tmp_path / "cache")
    assert result.returncode == 0, result.stderr
    plan = _stable(json.loads(out.read_text()))
    golden = GOLDEN / f"{example.stem}.golden.json"
    if os.environ.get("ROLECAST_REGOLD"):
        golden.write_text(json.dumps(plan, indent=1, sort_keys=True) + "\n")
    expected = json.loads(golden.read_text())
    assert plan == expected
    verified = _rolecast("verify", str(out), cache=tmp_path / "cache")
    assert verified.returncode == 0, verified.stderr


def _variant(tmp_path: Path, old: str, new: str) -> Path:
    text = (ROOT / "examples" / "aluminium_frame.asm").read_text()
    assert old in text
    spec = tmp_path / "frame.asm"
    spec.write_text(text.replace(old, new))
    return spec


def test_no_feasible_plan_is_explained_at_the_spec_line(tmp_path: Path) -> None:
    spec = _variant(tmp_path, "agent operator : worker { base (1.10, 0, -0.75) yaw 180 deg }",
                    "agent operator : worker { base (1.10, 0, -0.75) yaw 180 deg "
                    "skills pickup, place, hold, tool }")
    result = _rolecast("compile", str(spec), cache=tmp_path / "cache", cwd=tmp_path)
    assert result.returncode == 1
    assert "Traceback" not in result.stderr
    assert "frame.asm:26:" in result.stderr and "align_cj" in result.stderr
    assert "align not in" in result.stderr
    assert not (tmp_path / "frame.plan.json").exists()


def test_a_missing_urdf_points_at_the_line_that_names_it(tmp_path: Path) -> None:
    spec = _variant(tmp_path, "agent cobot    : panda  { base (0, 0, 0) }",
                    'agent cobot    : panda  { base (0, 0, 0) urdf "nowhere/arm.urdf" }')
    result = _rolecast("check", str(spec), cache=tmp_path / "cache", cwd=tmp_path)
    assert result.returncode == 1
    assert "frame.asm:17:" in result.stderr and "URDF file not found" in result.stderr
    assert "Traceback" not in result.stderr


def test_a_tcp_the_model_lacks_lists_the_frames_it_has(tmp_path: Path) -> None:
    spec = _variant(tmp_path, "agent cobot    : panda  { base (0, 0, 0) }",
                    "agent cobot    : panda  { base (0, 0, 0) tcp panda_gripper }")
    result = _rolecast("check", str(spec), cache=tmp_path / "cache", cwd=tmp_path)
    assert result.returncode == 1
    assert "frame.asm:17:" in result.stderr and "no frame 'panda_gripper'" in result.stderr
    assert "panda_hand_tcp" in result.stderr


def test_accumulated_fatigue_carries_over_between_an_agents_tasks(tmp_path: Path) -> None:
    plans = {}
    for mode in ("independent", "accumulated"):
        spec = tmp_path / f"{mode}.asm"
        text = (ROOT / "examples" / "aluminium_frame.asm").read_text()
        spec.write_text(text + f"\nsettings {{ fatigue {mode} }}\n")
        out = tmp_path / f"{mode}.plan.json"
        result = _rolecast("compile", str(spec), "-o", str(out), cache=tmp_path / "cache")
        assert result.returncode == 0, result.stderr
        plans[mode] = {t["name"]: t for t in json.loads(out.read_text())["tasks"]}
    for task in ("feed_CJ", "feed_LP", "hold_lp"):
        agent = plans["accumulated"][task]["agent"]
        carried = plans["accumulated"][task]["costs"][agent]["V"]
        fresh = plans["independent"][task]["costs"][agent]["V"]
        assert carried > fresh, task
    first = plans["accumulated"]["feed_SP"]
    assert first["costs"]["cobot"]["V"] == pytest.approx(
        plans["independent"]["feed_SP"]["costs"]["cobot"]["V"])


# -- writing files: the user's mistakes, one line each -------------------------------------------

SYS = Path("/sys")
"""sysfs refuses new files even to root: a permission denial every test machine can produce."""


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("cache")


def _cannot_write(result: subprocess.CompletedProcess[str], path: Path | str,
                  reason: str) -> None:
    assert result.returncode == 1, result.stderr
    assert result.stderr.strip().splitlines()[-1] == f"rolecast: error: cannot write {path}: " \
        f"{reason}", result.stderr
    assert "internal error" not in result.stderr and "Traceback" not in result.stderr


def test_compile_to_a_path_that_cannot_be_written(tmp_path: Path, cache: Path) -> None:
    """Regression: each of these was `rolecast: internal error: OSError ...` (exit 70)."""
    example = "examples/aluminium_frame.asm"
    blocker = tmp_path / "file"
    blocker.write_text("")
    cases = [
        (tmp_path, "it is a directory"),
        (tmp_path / "missing" / "x.plan.json", f"no such directory: {tmp_path / 'missing'}"),
        (blocker / "x.plan.json", f"{blocker} is not a directory"),
    ]
    for output, reason in cases:
        _cannot_write(_rolecast("compile", example, "-o", str(output), cache=cache), output,
                      reason)
    if SYS.is_dir():
        denied = SYS / "rolecast-test.plan.json"
        _cannot_write(_rolecast("compile", example, "-o", str(denied), cache=cache), denied,
                      "permission denied")


@pytest.mark.skipif(os.geteuid() == 0 if hasattr(os, "geteuid") else True,
                    reason="root writes into a read-only folder: sysfs stands in for it in the "
                    "tests beside this one")
def test_fmt_write_into_a_read_only_folder(tmp_path: Path, cache: Path) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    spec = folder / "messy.asm"
    spec.write_text("part A{mass 1 kg}\n")
    folder.chmod(0o555)
    try:
        _cannot_write(_rolecast("fmt", "--write", str(spec), cache=cache), spec,
                      "permission denied")
    finally:
        folder.chmod(0o755)
    assert spec.read_text() == "part A{mass 1 kg}\n"


def test_model_human_and_run_log_that_cannot_be_written(tmp_path: Path, cache: Path) -> None:
    sys.path.insert(0, str(ROOT / "tests"))
    from exec_fixtures import frame_plan, write

    _cannot_write(_rolecast("model", "human", "-o", str(tmp_path), cache=cache), tmp_path,
                  "it is a directory")
    missing = tmp_path / "missing" / "h.urdf"
    _cannot_write(_rolecast("model", "human", "-o", str(missing), cache=cache), missing,
                  f"no such directory: {missing.parent}")
    write(frame_plan(), tmp_path / "frame.plan.json")
    for log, reason in ((tmp_path, "it is a directory"),
                        (tmp_path / "missing" / "x.log", "no such file or directory")):
        _cannot_write(_rolecast("run", "frame.plan.json", "--headless", "--log", str(log),
                                cache=cache, cwd=tmp_path), log, reason)
    if SYS.is_dir():
        denied = SYS / "rolecast-test.urdf"
        _cannot_write(_rolecast("model", "human", "-o", str(denied), cache=cache), denied,
                      "permission denied")
        denied = SYS / "rolecast-test.log"
        _cannot_write(_rolecast("run", "frame.plan.json", "--headless", "--log", str(denied),
                                cache=cache, cwd=tmp_path), denied, "permission denied")


def test_a_spec_from_standard_input_compiles_to_standard_output(tmp_path: Path,
                                                                 cache: Path) -> None:
    text = (ROOT / "examples" / "aluminium_frame.asm").read_text()
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(cache))
    done = subprocess.run([sys.executable, "-m", "compiler.cli", "compile", "-"],
                          cwd=ROOT / "examples", env=env, input=text, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    plan = json.loads(done.stdout)  # the plan alone on standard output
    assert plan["format"] == "rolecast-plan" and plan["spec"]["path"] == "<stdin>"
    assert "plan written to standard output" in done.stderr and "Timeline" in done.stderr
    out = tmp_path / "frame.plan.json"
    out.write_text(done.stdout)
    assert _rolecast("verify", str(out), cache=cache).returncode == 0
    to_stdout = _rolecast("compile", "examples/aluminium_frame.asm", "-o", "-", cache=cache)
    assert to_stdout.returncode == 0 and json.loads(to_stdout.stdout)["tasks"]


# -- saying what the solver proved, and why not more ---------------------------------------------


def test_a_plan_not_proven_optimal_says_why(tmp_path: Path, cache: Path) -> None:
    """Regression: motor_mount printed `NOT proven optimal, bound None, gap None` and nothing
    more (the accumulated-fatigue iteration had not converged). Now its rounds converge (the
    costs are recomputed along the plan's own times) and the plan is proven optimal; a solve
    whose rounds do not settle says why, in the plan and in the lines `compile` prints."""
    out = tmp_path / "motor.plan.json"
    result = _rolecast("compile", "examples/motor_mount.asm", "-o", str(out), cache=cache)
    assert result.returncode == 0, result.stderr
    solver = json.loads(out.read_text())["solver"]
    assert solver["status"] == "OPTIMAL" and solver["converged"], solver
    shown = " ".join(result.stdout.split())
    assert "None" not in shown and "proven optimal" in shown

    from bench.instances import Params, generate, spec_for
    from compiler.cost.table import CostTable
    from compiler.language.spec import Settings
    from compiler.plan import build_plan
    from compiler.report.tables import solver_summary
    from compiler.solve.api import solve

    instance = generate(Params(parts=3, agents=2, rotations=1, seed=4))

    def contrary(timed: dict[str, list[tuple[str, float, float]]]) -> CostTable:
        """Whoever did a task in the plan given finds it dearer: the next plan swaps them."""
        mine = {(t, agent) for agent, rows in timed.items() for t, _, _ in rows}
        return CostTable(costs={task: {agent: entry.model_copy(update={
            "total": entry.total + 5.0, "effort": (entry.effort or 0.0) + 5.0})
            if entry.total is not None and (task, agent) in mine else entry
            for agent, entry in row.items()} for task, row in instance.costs.costs.items()})

    solution = solve(instance.graph, instance.costs,
                     Settings(fatigue="accumulated", time_limit=5.0), recost=contrary)
    plan = build_plan(spec_for(instance), instance.graph, instance.costs, solution)
    assert plan.solver.status == "FEASIBLE" and not plan.solver.converged
    assert any("accumulated fatigue" in n and "did not converge" in n for n in plan.solver.notes)
    printed = " ".join(" ".join(solver_summary(plan)).split())
    assert "bound None" not in printed and "gap None" not in printed
    assert "why: with accumulated fatigue" in printed and "no bound or gap is proven" in printed


def test_astar_says_what_its_times_are(tmp_path: Path, cache: Path) -> None:
    """Regression: `--solver astar` is cost only, yet printed a timeline and a makespan."""
    out = tmp_path / "astar.plan.json"
    result = _rolecast("compile", "examples/aluminium_frame.asm", "--solver", "astar", "-o",
                       str(out), cache=cache)
    assert result.returncode == 0, result.stderr
    shown = " ".join(result.stdout.split())
    assert "Timeline (0 to 180 s; a greedy list schedule, not optimised)" in shown
    assert "makespan 180.0 s of a list schedule (astar" in shown
    assert "why: A* minimises the cost only" in shown
    notes = json.loads(out.read_text())["solver"]["notes"]
    assert notes and "greedy list schedule" in notes[0]


def test_costs_says_its_table_is_the_rested_one_under_accumulated_fatigue(cache: Path) -> None:
    result = _rolecast("costs", "examples/motor_mount.asm", cache=cache)
    assert result.returncode == 0, result.stderr
    shown = " ".join(result.stdout.split())
    assert "fatigue accumulated: each cost above is the task's with its agent rested" in shown
    plain = _rolecast("costs", "examples/aluminium_frame.asm", cache=cache)
    assert "fatigue accumulated" not in plain.stdout
