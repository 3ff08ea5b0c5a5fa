"""A torque no motor or muscle can give makes a task impossible, with the joint and its limit
(review of the trust issues): eq. (6) averages fatigue over the chain's joints, so before this a
Panda pushing 1e7 N at a pose got the same finite cost as one pushing 1e4 N."""

from __future__ import annotations

from pathlib import Path

import pytest

from compiler.cost.analysis import analyse
from compiler.cost.table import AgentTaskCost

CELL = """import "panda"
import "worker"
pose a = (0.4, 0, 0.1)
pose b = (0.5, 0.1, 0.1)
part P "p" {{ mass 100 g }}
part Q "q" {{ mass 100 g }}
agent cobot : panda {{ base (0, 0, 0) }}
agent op : worker {{ base (1.1, 0, -0.75) yaw 180 deg }}
assembly x {{
  feed P: pickup P at a, place P at b
  feed Q: pickup Q at a, place Q at b
  join P, Q -> x {{ task t: drill at b force {force} N for 10 s }}
}}
"""


def _drill(tmp_path: Path, force: float) -> dict[str, AgentTaskCost]:
    spec = tmp_path / f"drill_{force:.6g}.asm"
    spec.write_text(CELL.format(force=f"{force:.6g}"), encoding="utf-8")
    return analyse(spec, workers=1).costs.costs["t"]


@pytest.fixture(scope="module")
def limit_force(tmp_path_factory: pytest.TempPathFactory) -> float:
    """The force at which the cobot's worst joint reaches its effort limit: torques are linear
    in the force (no own weight, a massless load), so a 10 N probe finds it."""
    import pinocchio as pin

    probe = _drill(tmp_path_factory.mktemp("probe"), 10.0)["cobot"]
    assert probe.total is not None
    (step,) = probe.steps
    urdf = Path(__file__).resolve().parents[1] / "robots" / "panda.urdf"
    model = pin.buildModelFromUrdf(str(urdf))
    limits = {model.names[j]: float(model.effortLimit[model.idx_vs[j]])
              for j in range(1, model.njoints) if model.nvs[j] == 1}
    ratio = max(abs(v) / limits[j] for j, v in step.tau.items())
    return 10.0 / ratio


def test_just_under_the_limit_is_priced(tmp_path: Path, limit_force: float) -> None:
    cobot = _drill(tmp_path, 0.98 * limit_force)["cobot"]
    assert cobot.total is not None, cobot.reason


def test_just_over_the_limit_is_impossible_with_the_joint_named(
        tmp_path: Path, limit_force: float) -> None:
    cobot = _drill(tmp_path, 1.02 * limit_force)["cobot"]
    assert cobot.total is None
    assert cobot.reason is not None and "over its effort limit of" in cobot.reason
    assert "panda_joint" in cobot.reason


def test_an_absurd_force_is_impossible_for_robot_and_person(tmp_path: Path) -> None:
    costs = _drill(tmp_path, 1e7)
    for agent in ("cobot", "op"):
        assert costs[agent].total is None
        assert "over its effort limit" in (costs[agent].reason or ""), costs[agent].reason


def test_verify_refuses_a_finite_cost_over_a_limit(tmp_path: Path, limit_force: float) -> None:
    import json

    from compiler.pipeline import compile_spec
    from compiler.plan.model import Plan
    from compiler.plan.verify import verify_plan

    spec = tmp_path / "drill.asm"
    spec.write_text(CELL.format(force=f"{0.98 * limit_force:.6g}"), encoding="utf-8")
    _, _, plan = compile_spec(spec, workers=1)
    assert verify_plan(plan) == []
    data = json.loads(plan.to_json())
    (task,) = [t for t in data["tasks"] if t["name"] == "t"]
    (step,) = task["costs"]["cobot"]["steps"]
    step["tau"] = {j: 1.1 * v for j, v in step["tau"].items()}
    found = [str(v) for v in verify_plan(Plan.model_validate(data))]
    assert any("'t' on 'cobot'" in v and "over its effort limit" in v for v in found), found
