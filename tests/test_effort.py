"""The effort stage: static torques tau = J^T f_ext and the fatigue V they cause (eqs. 4-7).

The torques are checked against pinocchio's RNEA with the same force applied at the TCP, and the
cost table against what a user changes in a spec: a heavier part, a longer hold, a lower capacity.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from compiler.andor.load import load_spec
from compiler.base.defaults import GRAVITY
from compiler.bodies.agents import load_agent_models
from compiler.cost.agent_bodies import AgentBodies
from compiler.pipeline import Analysis, analyse

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "aluminium_frame.asm"


@pytest.fixture(autouse=True)
def _private_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROLECAST_CACHE_DIR", str(tmp_path / "cache"))


def _rnea_torque(model: pin.Model, q: np.ndarray, frame: str, force: np.ndarray) -> np.ndarray:
    """Joint torques that a world-frame force at `frame` causes, by RNEA with an external force.

    RNEA returns the torque the motors must give; with the force it changes by -J^T f, so the
    torque the force itself causes is the difference, negated.
    """
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    fid = model.getFrameId(frame)
    parent = model.frames[fid].parentJoint
    joint_pose = data.oMi[parent]
    point = data.oMf[fid].translation
    local_force = joint_pose.rotation.T @ force
    arm = joint_pose.rotation.T @ (point - joint_pose.translation)
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[parent] = pin.Force(local_force, np.cross(arm, local_force))
    zero = np.zeros(model.nv)
    with_force = pin.rnea(model, data, q, zero, zero, fext)
    without = pin.rnea(model, model.createData(), q, zero, zero)
    return -(with_force - without)


@pytest.mark.parametrize("agent", ["cobot", "operator"])
def test_torques_agree_with_rnea_on_random_configurations(agent: str) -> None:
    spec = load_spec(EXAMPLE)
    loaded = load_agent_models(spec)
    bodies = AgentBodies(spec, loaded, {})
    entry = loaded[agent]
    model = entry.model
    tcp = next((t for t in entry.tcps if t.startswith("right")), entry.tcps[0])
    arm = bodies.arm_joints(agent, tcp)
    rng = np.random.default_rng(11)
    for _ in range(25):
        joints = {j: float(rng.uniform(model.lower[model.model.idx_qs[model.model.getJointId(j)]],
                                        model.upper[model.model.idx_qs[model.model.getJointId(j)]]))
                  for j in arm}
        tau = bodies.torques(agent, joints, [tcp], load=1.7, force=0.0)
        config = np.asarray(model.robot.state.q).copy()
        reference = _rnea_torque(model.model, config, tcp, np.array([0.0, 0.0, -1.7 * GRAVITY]))
        for joint in arm:
            index = model.model.idx_vs[model.model.getJointId(joint)]
            assert tau[joint] == pytest.approx(reference[index], abs=1e-9)


def _analysis(tmp_path: Path, *replacements: tuple[str, str]) -> Analysis:
    text = EXAMPLE.read_text()
    for old, new in replacements:
        assert old in text
        text = text.replace(old, new)
    spec = tmp_path / "frame.asm"
    spec.write_text(text)
    return analyse(spec, workers=1)


def test_zero_load_gives_zero_fatigue(tmp_path: Path) -> None:
    costs = _analysis(tmp_path).costs.costs
    screw = costs["screw_cj"]["operator"]
    assert screw.V == 0.0 and screw.effort == 0.0
    assert all(step.load == 0.0 for step in screw.steps)


def test_fatigue_grows_with_mass_duration_and_lower_capacity(tmp_path: Path) -> None:
    base = _analysis(tmp_path).costs.costs["hold_lp"]
    heavier = _analysis(tmp_path, ("mass 865 g", "mass 2 kg")).costs.costs["hold_lp"]
    longer = _analysis(tmp_path, ("for 60 s", "for 120 s")).costs.costs["hold_lp"]
    weaker = _analysis(tmp_path, ("{ base (1.10, 0, -0.75) yaw 180 deg }",
                                  "{ base (1.10, 0, -0.75) yaw 180 deg capacity 25 }"))
    for agent in ("cobot", "operator"):
        assert heavier[agent].V > base[agent].V > 0
        assert longer[agent].V > base[agent].V
    assert weaker.costs.costs["hold_lp"]["operator"].V > base["operator"].V
    assert weaker.costs.costs["hold_lp"]["cobot"].V == pytest.approx(base["cobot"].V)


def test_infinite_costs_are_null_with_a_reason(tmp_path: Path) -> None:
    costs = _analysis(tmp_path).costs.costs
    assert costs["align_cj"]["cobot"].total is None
    assert costs["align_cj"]["cobot"].reason == "skill align not in cobot's skills"
    unreachable = costs["feed_SP"]["operator"]
    assert unreachable.total is None
    assert unreachable.reason is not None and "pose storage_sp unreachable" in unreachable.reason


def test_cost_is_the_sum_of_the_weighted_terms(tmp_path: Path) -> None:
    analysis = _analysis(tmp_path, ("agent cobot    : panda  { base (0, 0, 0) }",
                                    "agent cobot : panda { base (0, 0, 0) "
                                    "weights { dexterity 2, effort 3 } }"))
    plain = _analysis(tmp_path).costs.costs
    for task, by_agent in analysis.costs.costs.items():
        for agent, cost in by_agent.items():
            if cost.total is None:
                continue
            assert cost.complexity is not None and cost.dexterity is not None
            assert cost.effort is not None
            assert cost.total == pytest.approx(cost.complexity + cost.dexterity + cost.effort)
            before = plain[task][agent]
            assert before.dexterity is not None and before.effort is not None
            if agent == "cobot":
                assert cost.dexterity == pytest.approx(2 * before.dexterity)
                assert cost.effort == pytest.approx(3 * before.effort)
