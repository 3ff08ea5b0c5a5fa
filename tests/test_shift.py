"""A shift of repeated cycles (`rolecast shift`, compiler.shift): V carried over cycles checked
against this file's own integration of eq. (4), recovery, breaks, an allocation that adapts as the
worker tires, reproducible files, the command as a user runs it.

The reference integration below is written from the paper's eq. (4) alone, with RK4 on the
torques the shift file records: it shares no code with the cost stage's closed forms (eq. 5).
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pictures_helpers import figures_of

from compiler.shift.breaks import parse_breaks
from compiler.shift.files import read_shift
from compiler.shift.model import Shift, shift_json_schema
from compiler.shift.simulate import ShiftRequest, run_shift

ROOT = Path(__file__).resolve().parents[1]
FRAME = ROOT / "examples" / "aluminium_frame.asm"
TIRED = ROOT / "tests" / "shift" / "tired_operator.asm"
NO_RECOVERY = ROOT / "tests" / "shift" / "no_recovery.asm"
RK4_STEP = 0.05
"""s: the reference integration's largest step."""


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """One reachability cache for this file, for the commands and the in-process shifts."""
    folder = tmp_path_factory.mktemp("cache")
    before = os.environ.get("ROLECAST_CACHE_DIR")
    os.environ["ROLECAST_CACHE_DIR"] = str(folder)
    yield folder
    if before is None:
        del os.environ["ROLECAST_CACHE_DIR"]
    else:
        os.environ["ROLECAST_CACHE_DIR"] = before


def _rolecast(*args: str, cache: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(cache))
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


def _shift(spec: Path, cycles: int, **request: Any) -> Shift:
    from compiler.cost.analysis import analyse

    return run_shift(analyse(spec), ShiftRequest(cycles=cycles, **request))


@pytest.fixture(scope="module")
def frame_shift(cache: Path, tmp_path_factory: pytest.TempPathFactory
                ) -> tuple[subprocess.CompletedProcess[str], dict[str, Any], Path]:
    """The issue's own command: the paper's frame, 40 cycles, adapted every cycle."""
    out = tmp_path_factory.mktemp("shift") / "frame.shift.json"
    done = _rolecast("shift", str(FRAME), "--cycles", "40", "--adapt", "cycle", "-o", str(out),
                     cache=cache)
    assert done.returncode == 0, done.stderr
    return done, json.loads(out.read_text()), out


# -- the reference: eq. (4) integrated along the shift's timeline ---------------------------------


def _rk4(v: np.ndarray, tau: np.ndarray, dt: float, capacity: np.ndarray, r: float,
         threshold: np.ndarray) -> np.ndarray:
    """Eq. (4) over dt at constant torque, by fourth-order Runge-Kutta in steps of RK4_STEP."""
    load = np.abs(tau)
    loaded = (load >= threshold) & (load > 1e-9)  # under 1e-9 Nm: rounding, not load

    def rate(x: np.ndarray) -> np.ndarray:
        return np.where(loaded, (1.0 - x) * load / capacity, -x * r / capacity)

    steps = max(1, math.ceil(dt / RK4_STEP))
    h = dt / steps
    for _ in range(steps):
        k1 = rate(v)
        k2 = rate(v + h / 2 * k1)
        k3 = rate(v + h / 2 * k2)
        k4 = rate(v + h * k3)
        v = v + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return v


def _reference(data: dict[str, Any]) -> dict[str, list[np.ndarray]]:
    """agent -> every fatigue joint's V at each cycle's end, integrated from rest along the
    file's own timeline: its tasks' recorded torques, rest everywhere else."""
    profiles = {(p["task"], p["agent"], tuple(p["tcps"])): p["segments"]
                for p in data["profiles"]}
    out: dict[str, list[np.ndarray]] = {}
    for agent in data["agents"]:
        name = agent["name"]
        joints = [j["name"] for j in agent["joints"]]
        capacity = np.array([j["capacity"] for j in agent["joints"]])
        threshold = np.array([j["threshold"] for j in agent["joints"]])
        r = agent["recovery"]
        zero = np.zeros(len(joints))
        v, t = zero.copy(), 0.0
        ends = []
        for cycle in data["cycles"]:
            for task in sorted((x for x in cycle["tasks"] if x["agent"] == name),
                               key=lambda x: x["start"]):
                v = _rk4(v, zero, task["start"] - t, capacity, r, threshold)
                segments = profiles[(task["task"], name, tuple(task["tcps"]))]
                assert math.isclose(sum(s["duration"] for s in segments),
                                    task["end"] - task["start"], abs_tol=1e-6)
                for s in segments:
                    tau = np.array([s["tau"].get(j, 0.0) for j in joints])
                    v = _rk4(v, tau, s["duration"], capacity, r, threshold)
                t = task["end"]
            v = _rk4(v, zero, cycle["end"] - t, capacity, r, threshold)
            t = cycle["end"]
            ends.append(v)
        out[name] = ends
    return out


def _eq6(agent: dict[str, Any], v: np.ndarray) -> float:
    index = {j["name"]: k for k, j in enumerate(agent["joints"])}
    return max(float(np.mean([v[index[j]] for j in arm])) for arm in agent["arms"].values())


def test_v_over_forty_cycles_is_eq_4_integrated_along_the_shift(
        frame_shift: tuple[subprocess.CompletedProcess[str], dict[str, Any], Path]) -> None:
    """The Done-when check: every joint's V and every agent's V at every cycle's end, as this
    test integrates them, are the shift's."""
    _, data, _ = frame_shift
    assert len(data["cycles"]) == 40
    reference = _reference(data)
    for agent in data["agents"]:
        name = agent["name"]
        for cycle, expected in zip(data["cycles"], reference[name], strict=True):
            assert np.allclose(cycle["joints"][name], expected, atol=1e-6), (name, cycle["index"])
            assert cycle["V"][name] == pytest.approx(_eq6(agent, expected), abs=1e-6)
    # fatigue really is carried: the cobot ends later cycles more tired than the first
    assert data["cycles"][-1]["V"]["cobot"] > data["cycles"][0]["V"]["cobot"] + 0.05


def test_the_command_prints_the_table_the_summary_and_the_chart(
        frame_shift: tuple[subprocess.CompletedProcess[str], dict[str, Any], Path]) -> None:
    done, data, out = frame_shift
    out = done.stdout
    assert "Cycles of the shift" in out
    assert "cycles completed: 40 of 40" in out
    assert "throughput 20.00 cycles per hour" in out
    assert "Fatigue V over the shift" in out
    last = data["cycles"][-1]
    row = next(line for line in out.splitlines() if re.match(r"^│\s+40 │", line))
    assert f"{last['V']['cobot']:.3f}" in row and f"{last['V']['operator']:.3f}" in row
    assert f"{last['cost']:.3f}" in row
    summary = data["summary"]
    assert summary["cycles_completed"] == 40
    assert summary["V"]["cobot"]["peak"] >= max(c["V"]["cobot"] for c in data["cycles"])
    assert "Traceback" not in done.stderr


def test_the_plot_beside_the_file_draws_the_files_own_curve_and_cycles(
        frame_shift: tuple[subprocess.CompletedProcess[str], dict[str, Any], Path]) -> None:
    done, data, out = frame_shift
    assert "its plot to" in done.stdout
    page = out.with_name("frame.shift.html").read_text()
    assert "<script src" not in page  # offline: plotly is inlined
    charts = figures_of(page)
    lines = {t["meta"]["agent"]: t for t in charts["chart-shift-fatigue"]["data"]
             if t.get("meta", {}).get("role") == "V"}
    assert set(lines) == {a["name"] for a in data["agents"]}
    for agent, points in data["curve"].items():
        assert lines[agent]["y"] == [v for _, v in points]
        assert lines[agent]["x"] == pytest.approx([t / 3600 for t, _ in points])
    cost = next(t for t in charts["chart-shift-cycles"]["data"] if t["meta"]["role"] == "cost")
    assert cost["y"] == [c["cost"] for c in data["cycles"]]


def test_the_shift_file_reads_back_and_matches_its_schema(
        frame_shift: tuple[subprocess.CompletedProcess[str], dict[str, Any], Path], tmp_path: Path,
        cache: Path) -> None:
    _, data, _ = frame_shift
    path = tmp_path / "again.json"
    path.write_text(json.dumps(data))
    shift = read_shift(path)
    assert shift.version == 1 and len(shift.cycles) == 40
    schema = _rolecast("schema", "--shift", cache=cache)
    assert schema.returncode == 0
    assert json.loads(schema.stdout) == json.loads(json.dumps(shift_json_schema()))
    required = set(shift_json_schema()["$defs"]["ShiftCycle"]["required"])
    assert {"index", "start", "end", "allocation", "cost", "makespan", "V"} <= required


# -- recovery, breaks, the warning near 1 ----------------------------------------------------------


def test_without_recovery_fatigue_never_decreases(cache: Path) -> None:
    shift = _shift(NO_RECOVERY, 6, breaks=parse_breaks("every 10 min for 5 min"))
    assert shift.breaks, "the breaks were taken (and still nobody recovers)"
    for agent, points in shift.curve.items():
        values = np.array([v for _, v in points])
        assert np.all(np.diff(values) >= -1e-12), agent
    for agent in shift.curve:
        ends = np.array([c.joints[agent] for c in shift.cycles])
        assert np.all(np.diff(ends, axis=0) >= -1e-12), agent


def test_a_long_break_brings_v_back_near_zero(cache: Path) -> None:
    shift = _shift(FRAME, 6, breaks=parse_breaks("at 9 min for 30 min"), adapt="never")
    assert len(shift.breaks) == 1
    taken = shift.breaks[0]
    before = next(c for c in shift.cycles if c.end == taken.start)
    after = next(c for c in shift.cycles if c.start == taken.end)
    assert before.V["cobot"] > 0.3
    assert after.V_start["cobot"] < 1e-3 and after.V_start["operator"] < 1e-3
    # and the curve shows it: V at the break's end is the rested value
    at_end = [v for t, v in shift.curve["cobot"] if t == pytest.approx(taken.end)]
    assert at_end and at_end[0] < 1e-3


def test_v_that_stays_near_one_is_warned_about(cache: Path) -> None:
    shift = _shift(NO_RECOVERY, 12, adapt="never", near_one=0.6)
    warned = [w for w in shift.summary.warnings if "not sustainable" in w and " with V = " in w]
    assert warned and "cobot" in warned[0]
    first = next(c.index for c in shift.cycles if c.V_start["cobot"] >= 0.6)
    assert f"cycle {first} " in warned[0]


# -- the allocation that follows the worker's fatigue ----------------------------------------------


def test_adapt_cycle_moves_a_task_to_the_cobot_as_the_worker_tires(cache: Path) -> None:
    adapted = _shift(TIRED, 8, adapt="cycle")
    kept = _shift(TIRED, 8, adapt="never")
    first = adapted.cycles[0].allocation
    assert first["feed_LP"] == "operator", "fresh, the worker feeds LP"
    moved = [(c.index, m) for c in adapted.cycles for m in c.moves
             if m.task == "feed_LP" and m.to == "cobot"]
    assert moved, "a tired worker's feed goes to the cobot at some cycle"
    index, move = moved[0]
    cycle = adapted.cycles[index - 1]
    assert cycle.changed and cycle.solved and cycle.allocation["feed_LP"] == "cobot"
    assert move.from_ == "operator" and move.kept_cost is not None
    # the comparison that moved it: kept, the plan would have cost more than the new one
    assert cycle.kept_cost is not None and cycle.cost is not None
    assert cycle.cost <= cycle.kept_cost + 1e-9
    assert "kept on operator it would cost" in move.why
    # never: the first plan all shift, never a change
    assert all(c.allocation == kept.cycles[0].allocation for c in kept.cycles)
    assert kept.summary.changes == 0 and not any(c.moves for c in kept.cycles)
    assert kept.cycles[0].allocation == first


def test_adapt_threshold_solves_again_only_when_v_would_pass_it(cache: Path) -> None:
    high = _shift(TIRED, 5, adapt="threshold", threshold=0.99)
    assert [c.solved for c in high.cycles] == [True, False, False, False, False]
    assert "plan kept" in high.cycles[1].why
    low = _shift(TIRED, 5, adapt="threshold", threshold=0.3)
    assert all(c.solved for c in low.cycles[1:])
    assert "would rise over 0.3" in low.cycles[1].why


def test_the_same_shift_gives_the_same_file(cache: Path) -> None:
    """Byte for byte, apart from the documented timing fields (`wall_s`)."""
    request: dict[str, Any] = {"adapt": "cycle", "takt": 200.0,
                               "breaks": parse_breaks("every 10 min for 2 min")}
    one, two = _shift(TIRED, 6, **request), _shift(TIRED, 6, **request)

    def without_timing(text: str) -> str:
        return re.sub(r'"wall_s": [0-9.e+-]+', '"wall_s": 0', text)

    assert without_timing(one.to_json()) == without_timing(two.to_json())
    assert one.breaks and any(c.changed for c in one.cycles), "a shift with something in it"


def test_cycles_start_on_the_takt_and_those_that_miss_it_are_reported(cache: Path) -> None:
    on = _shift(FRAME, 3, adapt="never", takt=240.0)
    assert [c.start for c in on.cycles] == [0.0, 240.0, 480.0]
    assert on.summary.missed_takt == []
    late = _shift(FRAME, 3, adapt="never", takt=100.0)
    assert late.summary.missed_takt == [1, 2, 3]
    assert [c.start for c in late.cycles] == [0.0, 180.0, 360.0]


# -- the command line ---------------------------------------------------------------------------


@pytest.mark.parametrize(("args", "expected"), [
    (["--breaks", "every 2 hours for 15 moments"], "--breaks:1:22: error: unknown unit of time"),
    (["--breaks", "every 10 min for 20 min"], "leaves no time to work"),
    (["--takt", "3 minuts"], "--takt:1:3: error: unknown unit of time 'minuts'"),
    (["--adapt", "threshold"], "needs one value V"),
    (["--adapt", "sometimes"], "expected one of never, cycle, threshold"),
    (["--takt", "1e400"], "--takt:1:1: error: the takt of 1e400 is more than 30 years"),
    (["--takt", "-5"], "--takt:1:1: error: the takt must be more than zero, found -5"),
])
def test_a_bad_argument_is_a_clear_error(args: list[str], expected: str, cache: Path) -> None:
    done = _rolecast("shift", str(FRAME), "--cycles", "2", *args, cache=cache)
    assert done.returncode == 2, done.stderr
    assert expected in done.stderr
    assert "Traceback" not in done.stderr


def test_the_command_takes_a_takt_breaks_and_a_threshold(cache: Path, tmp_path: Path) -> None:
    out = tmp_path / "t.shift.json"
    done = _rolecast("shift", str(TIRED), "--cycles", "12", "--takt", "3.5 min", "--breaks",
                     "every 30 min for 10 min", "--adapt", "threshold", "0.7", "-o", str(out),
                     cache=cache)
    assert done.returncode == 0, done.stderr
    shift = read_shift(out)
    assert shift.settings.takt == 210.0 and shift.settings.threshold == 0.7
    assert shift.settings.breaks == "every 30 min for 10 min"
    # due at 30 min during cycle 9 (1680-1860 s): taken when it ends, not at the next slot
    assert [(b.start, b.end) for b in shift.breaks] == [(1860.0, 2460.0)]
    starts = [c.start for c in shift.cycles]
    assert starts[:9] == [210.0 * k for k in range(9)] and starts[9] == 2460.0
    # the plan is kept while it keeps every V under the threshold, and solved again once not
    kept = [c for c in shift.cycles[1:] if not c.solved]
    again = [c for c in shift.cycles[1:] if c.solved]
    assert kept and again
    assert all(v <= 0.7 for c in kept for v in c.peak.values())
    assert all("would rise over 0.7" in c.why for c in again)
    assert "breaks taken: 1" in done.stdout and "(adapt threshold 0.7)" in done.stdout
    assert out.with_name("t.shift.html").is_file()


def test_a_cycle_plan_short_of_a_proven_converged_solve_says_so(
        frame_shift: tuple[subprocess.CompletedProcess[str], dict[str, Any], Path]) -> None:
    """A cycle whose solve is FEASIBLE only, or whose fatigue recost did not converge, is not
    shown as plainly "solved" (review: four such cycles of a tired worker's shift read
    "solved", and the task that moved in them looked like the team's choice)."""
    from rich.console import Console

    from compiler.report.shift import cycle_table, summary_lines

    _, data, _ = frame_shift
    shift = Shift.model_validate(data)
    cycles = list(shift.cycles)
    assert cycles[2].solver is not None and cycles[2].solver.status == "OPTIMAL"
    weak = cycles[2].solver.model_copy(update={"status": "FEASIBLE", "converged": False})
    cycles[2] = cycles[2].model_copy(update={"solver": weak})
    shown = shift.model_copy(update={"cycles": cycles})
    console = Console(width=200, record=True)
    console.print(cycle_table(shown))
    row = next(line for line in console.export_text().splitlines()
               if line.strip().startswith("│") and line.split("│")[1].strip() == "3")
    assert "not proven optimal" in row and "fatigue recost not converged" in row
    assert weak.shortfalls() == ["not proven optimal", "fatigue recost not converged"]
    # the summary's warning is the file's own (summary.warnings), made when the shift ran:
    # tests/test_shift_story.py checks it on a real solve that fell short, in file and page
    assert not any("less than a solved" in line for line in summary_lines(shift))
