"""Deleting a key of a plan must not switch its physical checks off in silence (review of the
trust issues): a compiled plan whose torques were tampered with is refused while its models are in
it; with the models deleted, `verify` and `run` say that its physics was not checked."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from compiler.plan.model import Plan
from compiler.plan.verify import verify_plan
from compiler.plan.verify_physics import physics_gaps

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "aluminium_frame.asm"


@pytest.fixture(scope="module")
def compiled(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """The paper's example as `rolecast compile` writes it: every model key in place."""
    plan = tmp_path_factory.mktemp("gaps") / "frame.plan.json"
    done = _rolecast("compile", str(EXAMPLE), "-o", str(plan))
    assert done.returncode == 0, done.stderr
    data: dict[str, Any] = json.loads(plan.read_text(encoding="utf-8"))
    assert verify_plan(Plan.model_validate(data)) == []
    assert physics_gaps(Plan.model_validate(data)) == []
    return data


def _rolecast(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300, check=False)


def _worker_hold(data: dict[str, Any]) -> dict[str, Any]:
    (task,) = [t for t in data["tasks"] if t["name"] == "hold_lp"]
    cost: dict[str, Any] = task["costs"]["operator"]
    assert cost["total"] is not None and cost["steps"][0]["reach"]["q"]
    return cost


def test_a_step_without_its_configuration_is_a_violation(compiled: dict[str, Any]) -> None:
    data = copy.deepcopy(compiled)
    step = _worker_hold(data)["steps"][0]
    step["reach"]["q"] = {}
    step["tau"] = {joint: 0.0 for joint in step["tau"]}
    found = [str(v) for v in verify_plan(Plan.model_validate(data))]
    assert any("hold_lp' on 'operator'" in v and "no configuration q" in v for v in found), found


def test_a_transport_point_without_its_configuration_is_a_violation(
        compiled: dict[str, Any]) -> None:
    data = copy.deepcopy(compiled)
    (task,) = [t for t in data["tasks"] if t["name"] == "feed_SP"]
    (step,) = [s for s in task["costs"]["cobot"]["steps"] if s["path"]]
    step["path"][2]["q"] = {}
    found = [str(v) for v in verify_plan(Plan.model_validate(data))]
    assert any("feed_SP' on 'cobot'" in v and "path point(s) 3" in v for v in found), found


@pytest.mark.parametrize("delete", ["physics", "fatigue_joints"])
def test_deleted_models_are_said_by_verify_not_passed_as_checked(
        tmp_path: Path, compiled: dict[str, Any], delete: str) -> None:
    data = copy.deepcopy(compiled)
    cost = _worker_hold(data)
    cost["steps"][0]["tau"] = {j: 10.0 * v for j, v in cost["steps"][0]["tau"].items()}
    tampered = tmp_path / "tampered.plan.json"
    tampered.write_text(json.dumps(data), encoding="utf-8")
    refused = _rolecast("verify", str(tampered))
    assert refused.returncode == 1 and "torque" in refused.stderr

    if delete == "physics":
        data["physics"] = None
    else:
        (operator,) = [a for a in data["agents"] if a["name"] == "operator"]
        operator["fatigue_joints"] = []
    tampered.write_text(json.dumps(data), encoding="utf-8")
    said = _rolecast("verify", str(tampered))
    assert "physics NOT checked" in said.stdout, said.stdout
    assert "note: physics not checked:" in said.stderr
    if delete == "fatigue_joints":
        assert "no fatigue_joints for 'operator'" in said.stderr

    run = _rolecast("run", str(tampered), "--headless", "--log", str(tmp_path / "run.log"),
                    "--seed", "1")
    if delete == "fatigue_joints":
        # the run's fatigue is the plan's model (issue 20): without it there is none to run
        assert run.returncode == 1, run.stderr
        assert "agent operator: the plan's steps load its joints but it has no fatigue_joints" in (
            run.stderr)
        assert not (tmp_path / "run.log").exists()
        return
    assert run.returncode == 0, run.stderr
    assert "costs not physically checked" in run.stdout + run.stderr
