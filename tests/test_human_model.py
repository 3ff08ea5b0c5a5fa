"""The generated 31-DOF human: sizes, masses, limits and conventions against the cited tables."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

import numpy as np
import pinocchio as pin
import placo
import pytest

from compiler.bodies.anthropometry import (
    JOINT_RANGE,
    JOINT_STRENGTH,
    ROM_SOURCES,
    WINTER_FRACTIONS,
    length_fraction,
)
from compiler.bodies.human_model import (
    ARM_JOINTS,
    FRAMES,
    JOINT_NAMES,
    LEG_JOINTS,
    arm_role,
)
from compiler.bodies.human_urdf import human_urdf, write_human_urdf
from compiler.cli import main


def model_human_command(height: float, mass: float, output: str | None) -> int:
    """`rolecast model human` as a user types it (exit status back)."""
    return main(["model", "human", "--height", repr(height), "--mass", repr(mass),
                 *(["-o", output] if output else [])])

ROOT = Path(__file__).resolve().parents[1]
SIZES = [(1.55, 50.0), (1.75, 75.0), (1.95, 110.0)]


@lru_cache(maxsize=None)
def _model(height: float, mass: float) -> pin.Model:
    return pin.buildModelFromXML(human_urdf(height, mass))


def _poses(model: pin.Model, q: np.ndarray | None = None) -> dict[str, pin.SE3]:
    """Every frame's pose at q (neutral by default), with the floating base at the identity."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model) if q is None else q)
    return {f.name: data.oMf[i].copy() for i, f in enumerate(model.frames)}


def _q(model: pin.Model, **angles_deg: float) -> np.ndarray:
    q = pin.neutral(model)
    for joint, angle in angles_deg.items():
        q[model.idx_qs[model.getJointId(joint)]] = math.radians(angle)
    return q


def _joint_origins(model: pin.Model) -> dict[str, np.ndarray]:
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    return {model.names[j]: data.oMi[j].translation.copy() for j in range(1, model.njoints)}


# -- structure ----------------------------------------------------------------------------------


def test_exactly_31_revolute_joints_with_the_agreed_names() -> None:
    root = ET.fromstring(human_urdf())
    types = [j.get("type") for j in root.iter("joint")]
    assert types.count("revolute") == 31
    assert set(types) == {"revolute", "fixed"}
    model = _model(1.75, 75.0)
    assert model.nq == model.nv == 31
    assert tuple(model.names[1:]) == JOINT_NAMES
    assert all(model.joints[j].shortname().startswith("JointModelR")
               and "Unbounded" not in model.joints[j].shortname()
               for j in range(1, model.njoints))
    assert len(JOINT_NAMES) == len(set(JOINT_NAMES)) == 31
    for side in ("left", "right"):
        assert ARM_JOINTS[side] == tuple(
            f"{side}_{j}" for j in ("shoulder_flexion", "shoulder_abduction", "shoulder_rotation",
                                    "elbow_flexion", "forearm_pronation", "wrist_flexion",
                                    "wrist_deviation"))
        assert LEG_JOINTS[side] == tuple(
            f"{side}_{j}" for j in ("hip_flexion", "hip_abduction", "hip_rotation",
                                    "knee_flexion", "ankle_flexion", "ankle_inversion"))
    frames = {f.name for f in model.frames}
    assert set(FRAMES) <= frames and "pelvis" in frames
    assert root.find("link") is not None and root.findall("link")[0].get("name") == "pelvis"


@pytest.mark.parametrize(("height", "mass"), SIZES)
def test_total_mass_is_the_body_mass(height: float, mass: float) -> None:
    total = sum(inertia.mass for inertia in _model(height, mass).inertias)
    assert total == pytest.approx(mass, rel=0.005)


@pytest.mark.parametrize(("height", "mass"), SIZES)
def test_stature_from_sole_to_vertex_is_the_height(height: float, mass: float) -> None:
    poses = _poses(_model(height, mass))
    sole = min(poses["left_foot"].translation[2], poses["right_foot"].translation[2])
    assert poses["head_top"].translation[2] - sole == pytest.approx(height, rel=0.01)


@pytest.mark.parametrize(("height", "mass"), SIZES)
def test_standing_pose_has_both_soles_level_on_the_floor(height: float, mass: float) -> None:
    poses = _poses(_model(height, mass))
    left, right = poses["left_foot"], poses["right_foot"]
    for sole in (left, right):
        assert sole.translation[2] == pytest.approx(0.0, abs=1e-9)
        assert np.allclose(sole.rotation, np.eye(3), atol=1e-9)
    # the origin lies between the feet, the feet a hip width apart
    assert np.allclose(left.translation + right.translation, 0.0, atol=1e-9)
    assert left.translation[1] - right.translation[1] == pytest.approx(
        WINTER_FRACTIONS["hip width"] * height)
    waist = poses["waist"].translation
    assert waist[2] == pytest.approx(_joint_origins(_model(height, mass))["left_hip_flexion"][2])


@pytest.mark.parametrize(("height", "mass"), SIZES)
def test_segments_have_de_leva_lengths_and_agree_with_winter(height: float, mass: float) -> None:
    o = _joint_origins(_model(height, mass))
    for side in ("left", "right"):
        for a, b, segment in ((f"{side}_hip_flexion", f"{side}_knee_flexion", "thigh"),
                              (f"{side}_knee_flexion", f"{side}_ankle_flexion", "shank"),
                              (f"{side}_shoulder_flexion", f"{side}_elbow_flexion", "upper_arm"),
                              (f"{side}_elbow_flexion", f"{side}_wrist_flexion", "forearm")):
            assert np.linalg.norm(o[a] - o[b]) == pytest.approx(length_fraction(segment) * height)
    # two independent tables, one body: de Leva's chain lands on Winter's landmark heights
    assert o["left_hip_flexion"][2] == pytest.approx(WINTER_FRACTIONS["hip height"] * height,
                                                     rel=0.01)
    assert o["left_knee_flexion"][2] == pytest.approx(WINTER_FRACTIONS["knee height"] * height,
                                                      rel=0.03)
    assert o["left_wrist_flexion"][2] == pytest.approx(WINTER_FRACTIONS["wrist height"] * height,
                                                       rel=0.03)
    assert o["left_elbow_flexion"][2] == pytest.approx(WINTER_FRACTIONS["elbow height"] * height)
    assert (o["left_shoulder_flexion"][1] - o["right_shoulder_flexion"][1]
            == pytest.approx(WINTER_FRACTIONS["shoulder width"] * height))


@pytest.mark.parametrize(("height", "mass"), SIZES)
def test_every_segment_inertia_is_physical(height: float, mass: float) -> None:
    segments = 0
    for link in ET.fromstring(human_urdf(height, mass)).iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue  # massless links between the axes of one joint centre
        segments += 1
        tensor = inertial.find("inertia")
        assert tensor is not None
        moments = sorted(float(tensor.get(k, "nan")) for k in ("ixx", "iyy", "izz"))
        assert all(tensor.get(k) == "0" for k in ("ixy", "ixz", "iyz"))
        assert moments[0] > 0 and moments[0] + moments[1] >= moments[2], link.get("name")
    # pelvis, torso, head; thigh, shank, foot, upper arm, forearm, hand on each side
    assert segments == 15


# -- limits -------------------------------------------------------------------------------------


def test_every_range_is_inside_its_cited_table() -> None:
    assert set(JOINT_RANGE) == {arm_role(j) for j in JOINT_NAMES} == set(JOINT_STRENGTH)
    for generic, rom in JOINT_RANGE.items():
        assert 0.0 <= rom.positive_deg <= ROM_SOURCES[rom.positive_source], generic
        assert 0.0 <= rom.negative_deg <= ROM_SOURCES[rom.negative_source], generic


@pytest.mark.parametrize(("height", "mass"), SIZES)
def test_urdf_limits_are_the_cited_ranges_and_hold_the_neutral_pose(
    height: float, mass: float
) -> None:
    model = _model(height, mass)
    for joint in JOINT_NAMES:
        k = model.idx_qs[model.getJointId(joint)]
        rom = JOINT_RANGE[arm_role(joint)]
        assert model.lowerPositionLimit[k] == pytest.approx(-math.radians(rom.negative_deg))
        assert model.upperPositionLimit[k] == pytest.approx(math.radians(rom.positive_deg))
        assert model.lowerPositionLimit[k] <= 0.0 <= model.upperPositionLimit[k], joint
        assert model.velocityLimit[k] > 0 and model.effortLimit[k] > 0, joint


def test_effort_limits_scale_with_body_mass_and_are_the_weaker_direction() -> None:
    light, heavy = _model(1.75, 50.0), _model(1.75, 110.0)
    for joint in JOINT_NAMES:
        k = light.idx_vs[light.getJointId(joint)]
        strength = JOINT_STRENGTH[arm_role(joint)]
        weaker = min(strength.positive_nm, strength.negative_nm)
        assert heavy.effortLimit[k] / light.effortLimit[k] == pytest.approx(110.0 / 50.0)
        assert _model(1.75, 75.0).effortLimit[k] == pytest.approx(weaker)


# -- conventions --------------------------------------------------------------------------------


def _moved(frame: str, **angles_deg: float) -> np.ndarray:
    """How far a frame moves (world frame) when these joints turn from the neutral pose."""
    model = _model(1.75, 75.0)
    before = _poses(model)[frame].translation
    return _poses(model, _q(model, **angles_deg))[frame].translation - before


def test_positive_angles_are_the_named_anatomical_motions() -> None:
    forward, left, up = 0, 1, 2
    assert _moved("left_hand", left_shoulder_flexion=90)[forward] > 0.5
    assert _moved("right_hand", right_shoulder_flexion=90)[forward] > 0.5
    assert _moved("left_hand", left_shoulder_abduction=90)[left] > 0.5
    assert _moved("right_hand", right_shoulder_abduction=90)[left] < -0.5
    assert _moved("left_hand", left_elbow_flexion=90)[forward] > 0.3
    assert _moved("left_hand", left_shoulder_rotation=60, left_elbow_flexion=90)[left] < -0.1
    assert _moved("right_hand", right_shoulder_rotation=60, right_elbow_flexion=90)[left] > 0.1
    assert _moved("left_hand", left_wrist_flexion=60)[left] < -0.03  # toward the palm (medial)
    assert _moved("right_hand", right_wrist_flexion=60)[left] > 0.03
    assert _moved("left_hand", left_wrist_deviation=20)[forward] > 0.01  # toward the thumb
    assert _moved("left_foot", left_hip_flexion=60)[forward] > 0.5
    assert _moved("left_foot", left_hip_abduction=30)[left] > 0.3
    assert _moved("right_foot", right_hip_abduction=30)[left] < -0.3
    assert _moved("left_foot", left_knee_flexion=90)[forward] < -0.3
    assert _moved("head_top", torso_flexion=45)[forward] > 0.3
    assert _moved("head_top", torso_lateral=30)[left] > 0.3
    assert _moved("left_hand", torso_rotation=45)[forward] < -0.1
    assert _moved("head_top", neck_flexion=30)[forward] > 0.05
    model = _model(1.75, 75.0)
    # dorsiflexion lifts the toes: the sole's x axis turns up; inversion turns the sole inward
    sole = _poses(model, _q(model, left_ankle_flexion=20, right_ankle_inversion=20))
    assert sole["left_foot"].rotation[up, 0] > 0.3
    # the right sole's underside (-z) turns toward +y, the right foot's medial side
    assert -sole["right_foot"].rotation[left, 2] > 0.3
    # pronation turns the palm from facing the thigh to facing backward
    palm = _poses(model, _q(model, left_forearm_pronation=80))["left_hand"].rotation[:, 2]
    assert palm[forward] < -0.9


def test_palm_tcp_faces_the_thigh_with_z_out_of_the_palm() -> None:
    height = 1.75
    model = _model(height, 75.0)
    poses, origins = _poses(model), _joint_origins(model)
    for side, medial in (("left", -1.0), ("right", 1.0)):
        hand = poses[f"{side}_hand"]
        assert np.allclose(hand.rotation[:, 2], [0.0, medial, 0.0], atol=1e-9)  # palm normal
        assert np.allclose(hand.rotation[:, 0], [1.0, 0.0, 0.0], atol=1e-9)  # thumb side
        beyond = origins[f"{side}_wrist_flexion"] - hand.translation
        assert np.allclose(beyond, [0.0, 0.0, 0.4 * WINTER_FRACTIONS["hand"] * height])


def test_the_two_sides_are_mirror_images() -> None:
    model = _model(1.75, 75.0)
    rng = np.random.default_rng(3)
    angles = {g: float(rng.uniform(-0.5, 0.5)) for g in
              ("shoulder_flexion", "shoulder_abduction", "shoulder_rotation", "elbow_flexion",
               "forearm_pronation", "wrist_flexion", "wrist_deviation", "hip_flexion",
               "hip_abduction", "hip_rotation", "knee_flexion", "ankle_flexion",
               "ankle_inversion")}
    q = pin.neutral(model)
    for side in ("left", "right"):
        for generic, angle in angles.items():
            q[model.idx_qs[model.getJointId(f"{side}_{generic}")]] = angle
    poses = _poses(model, q)
    mirror = np.diag([1.0, -1.0, 1.0])
    for frame in ("hand", "foot"):
        left, right = poses[f"left_{frame}"], poses[f"right_{frame}"]
        assert np.allclose(mirror @ left.translation, right.translation, atol=1e-9)
        # a mirrored frame is left-handed: compare the two axes a mirror keeps meaningful
        assert np.allclose(mirror @ left.rotation[:, 0], right.rotation[:, 0], atol=1e-9)
        assert np.allclose(mirror @ left.rotation[:, 2], right.rotation[:, 2], atol=1e-9)


# -- files and loaders --------------------------------------------------------------------------


@pytest.mark.parametrize(("height", "mass"), SIZES)
def test_placo_loads_it_standing_at_the_origin(height: float, mass: float) -> None:
    robot = placo.RobotWrapper("", 0, human_urdf(height, mass))
    robot.update_kinematics()
    assert len(robot.joint_names()) == 31
    for sole in ("left_foot", "right_foot"):
        assert robot.get_T_world_frame(sole)[2, 3] == pytest.approx(0.0, abs=1e-9)
    assert robot.get_T_world_frame("head_top")[2, 3] == pytest.approx(height, rel=0.01)
    assert robot.total_mass() == pytest.approx(mass, rel=0.005)


def test_shipped_model_is_the_generator_default_byte_for_byte() -> None:
    assert (ROOT / "robots" / "human.urdf").read_bytes() == human_urdf(1.75, 75.0).encode()
    assert human_urdf() == human_urdf(1.75, 75.0)


def test_output_is_deterministic_and_depends_on_the_inputs() -> None:
    assert human_urdf(1.8, 80.0) == human_urdf(1.8, 80.0)
    assert human_urdf(1.8, 80.0) != human_urdf(1.8, 81.0) != human_urdf(1.81, 80.0)


def test_model_human_command_writes_a_urdf_placo_loads(tmp_path: Path) -> None:
    out = tmp_path / "h.urdf"
    out.write_text("old")
    assert model_human_command(1.80, 80.0, str(out)) == 0
    text = out.read_text()
    assert text == human_urdf(1.80, 80.0)
    robot = placo.RobotWrapper(str(out), 0)
    robot.update_kinematics()
    assert robot.get_T_world_frame("head_top")[2, 3] == pytest.approx(1.80, rel=0.01)
    assert [p.name for p in tmp_path.iterdir()] == ["h.urdf"]  # no temporary file left behind


def test_model_human_command_prints_to_stdout(capsys: pytest.CaptureFixture[str]) -> None:
    assert model_human_command(1.62, 58.0, None) == 0
    assert capsys.readouterr().out == human_urdf(1.62, 58.0)


@pytest.mark.parametrize(("height", "mass"),
                         [(0.5, 70.0), (2.5, 70.0), (1.7, 20.0), (1.7, 250.0),
                          (float("nan"), 70.0), (1.7, float("inf"))])
def test_model_human_command_rejects_impossible_bodies(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], height: float, mass: float
) -> None:
    out = tmp_path / "h.urdf"
    assert model_human_command(height, mass, str(out)) == 2
    err = capsys.readouterr().err
    assert err.startswith("rolecast: error: ") and err.count("\n") == 1
    assert not out.exists()
    with pytest.raises(ValueError):
        human_urdf(height, mass)


def test_model_human_command_reports_an_unwritable_path(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert model_human_command(1.75, 75.0, str(blocker / "h.urdf")) == 1
    err = capsys.readouterr().err
    assert err.startswith("rolecast: error: cannot write") and err.count("\n") == 1


def test_write_human_urdf_replaces_the_file(tmp_path: Path) -> None:
    out = tmp_path / "human.urdf"
    write_human_urdf(str(out), 1.75, 75.0)
    write_human_urdf(str(out), 1.90, 90.0)
    assert out.read_text() == human_urdf(1.90, 90.0)
