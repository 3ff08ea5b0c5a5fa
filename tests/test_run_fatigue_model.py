"""The run's fatigue is the plan's (issues 20 and 25): one model, `fatigue_joints`, read by the
cost stage's plan, `verify` and the run alike.

The run once re-derived each joint's capacity and threshold from the agent's raw `capacity` and
`threshold`: a `5 %` threshold became 0 Nm (V 0.0175 in the dashboard where the plan said 0.0),
a capacity the plan's joints did not have passed verify and the run used it, and a transport's
path points were one torque. Here a run that keeps the plan's own times (a worker who gestures
exactly at each task's end) reaches, at the end of every task, the V the plan gives it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from compiler.execution.events import WorkerSim
from compiler.execution.session import Session
from compiler.plan.model import Plan
from compiler.plan.verify import verify_plan

ROOT = Path(__file__).resolve().parents[1]
PUNCTUAL = WorkerSim(delay=0.0, miss_rate=0.0, reject_rate=0.0, timeout=60.0)
"""Every gesture at its task's nominal end: the run keeps the plan's times."""

VARIANTS = {
    "threshold %": ("agent operator : worker { base (1.10, 0, -0.75) yaw 180 deg }",
                    "agent operator : worker { base (1.10, 0, -0.75) yaw 180 deg threshold 5 % }"),
    "per-joint capacity and threshold": (
        "agent cobot    : panda  { base (0, 0, 0) }",
        "agent cobot    : panda  { base (0, 0, 0) capacity [120, 110, 100, 90, 80, 70, 60] "
        "threshold 0.5 Nm recovery 2 }"),
}


def _compile(tmp_path: Path, old: str, new: str) -> Plan:
    text = (ROOT / "examples" / "aluminium_frame.asm").read_text()
    assert old in text
    spec = tmp_path / "frame.asm"
    spec.write_text(text.replace(old, new) + "\nsettings { fatigue accumulated }\n")
    out = tmp_path / "frame.plan.json"
    done = subprocess.run([sys.executable, "-m", "compiler.cli", "compile", str(spec), "-o",
                           str(out)], cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env=dict(os.environ, ROLECAST_CACHE_DIR=str(tmp_path / "cache")))
    assert done.returncode == 0, done.stderr
    return Plan.model_validate_json(out.read_text())


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_the_run_reaches_the_plans_V_at_the_end_of_every_task(tmp_path: Path,
                                                               variant: str) -> None:
    plan = _compile(tmp_path, *VARIANTS[variant])
    session = Session(plan, sim=PUNCTUAL, seed=1)
    checked = 0
    ends = sorted({t.end for t in plan.tasks if t.agent is not None and t.end is not None})
    for end in ends:
        session.advance_to(end - 1e-9)
        for task in plan.tasks:
            if task.agent is None or task.end != end:
                continue
            agent = plan.agent(task.agent)
            cost = task.costs[task.agent]
            v = session.joints_at(task.agent, end)
            arms = [[k for k, j in enumerate(agent.fatigue_joints) if tcp in j.arms]
                    for tcp in cost.tcps]
            run_v = max(float(np.mean(v[arm])) for arm in arms if arm)
            assert run_v == pytest.approx(cost.V, abs=1e-6), (task.name, run_v, cost.V)
            checked += 1
    assert checked == sum(t.agent is not None for t in plan.tasks)
    if variant == "threshold %":
        align = plan.task("align_cj")
        assert align.agent == "operator" and align.costs["operator"].V == 0.0


def test_a_capacity_the_plans_joints_do_not_have_is_a_violation() -> None:
    from exec_fixtures import frame_plan

    data = json.loads(json.dumps(frame_plan()))
    for agent in data["agents"]:
        agent["capacity"] = [c * 10_000 for c in agent["capacity"]]
    found = [str(v) for v in verify_plan(Plan.model_validate(data))]
    assert any("fatigue-model" in v and "capacity" in v for v in found), found
