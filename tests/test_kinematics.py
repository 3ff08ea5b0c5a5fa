"""Loading agent models: any URDF, meshes or not, and a clear ModelError for what cannot work."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from compiler.base.diagnostics import Span
from compiler.bodies.human_urdf import human_urdf
from compiler.bodies.ik import PlacoIK
from compiler.bodies.ik_settings import LoopSettings, Tolerances
from compiler.bodies.kinematics import AgentModel, transform
from compiler.bodies.urdf import ModelError, clean_urdf, read_urdf
from compiler.language.spec import Placement

ROOT = Path(__file__).resolve().parent.parent
SPAN = Span(file="test.asm", line=2, column=1, end_line=2, end_column=2)

ARM = """<?xml version="1.0"?>
<robot name="arm">
  <link name="base"><visual><geometry><mesh filename="{mesh}"/></geometry></visual>
    <collision><geometry><mesh filename="{mesh}"/></geometry></collision></link>
  <link name="upper"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0"
    iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="tip"/>
  <joint name="shoulder" type="{kind}">
    <parent link="base"/><child link="upper"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    {limit}
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="upper"/><child link="tip"/><origin xyz="0.5 0 0"/>
  </joint>
</robot>
"""
LIMIT = '<limit lower="-1" upper="1" effort="10" velocity="1"/>'


def arm(mesh: str = "package://nowhere/base.stl", kind: str = "revolute",
        limit: str = LIMIT) -> str:
    return ARM.format(mesh=mesh, kind=kind, limit=limit)


def error_of(text: str, kind: str = "robot") -> ModelError:
    with pytest.raises(ModelError) as caught:
        AgentModel(text, kind, "robots/bad.urdf")  # type: ignore[arg-type]
    return caught.value


def test_package_and_missing_meshes_do_not_matter(tmp_path: Path) -> None:
    for mesh in ("package://nowhere/base.stl", str(tmp_path / "missing.dae"), "file:///x.obj"):
        model = AgentModel(arm(mesh), "robot")
        assert model.joint_names == ("shoulder",)
        assert model.default_tcp() == ("tip",)


def test_example_robot_data_panda_loads_with_its_package_meshes() -> None:
    import cmeel

    site = Path(cmeel.__file__).resolve().parent.parent
    path = (site / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
            / "panda_description" / "urdf" / "panda.urdf")
    if not path.is_file():
        pytest.skip("example-robot-data is not installed")
    text = path.read_text()
    assert "package://" in text
    model = AgentModel(text, "robot", str(path))
    assert model.default_tcp() == ("panda_hand_tcp",)


def _example_robot_data() -> Path:
    import cmeel

    site = Path(cmeel.__file__).resolve().parent.parent
    robots = site / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
    if not robots.is_dir():
        pytest.skip("example-robot-data is not installed")
    return robots


@pytest.mark.parametrize(
    ("urdf", "tcp", "joints"),
    [
        ("ur_description/urdf/ur5_robot.urdf", "tool0", 6),
        ("ur_description/urdf/ur10_robot.urdf", "tool0", 6),
        ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", 6),
        ("xarm_description/urdf/xarm7.urdf", "link_eef", 7),
        ("panda_description/urdf/panda.urdf", "panda_hand_tcp", 7),
        ("tiago_description/robots/tiago.urdf", "arm_tool_link", 8),
        ("tiago_description/robots/tiago_no_hand.urdf", "arm_tool_link", 8),
        ("baxter_description/urdf/baxter.urdf", "right_gripper", 7),
    ],
)
def test_the_default_tcp_is_the_tool_frame_of_common_arms(urdf: str, tcp: str,
                                                          joints: int) -> None:
    """Regression: the last link was Kinova's `j2s6s200_link_finger_tip_2`, Tiago's
    `hand_ring_flex_3_link`, Baxter's `r_gripper_r_finger_tip`: a fingertip, not the tool
    frame (the rule is in docs/language.md)."""
    path = _example_robot_data() / urdf
    model = AgentModel(path.read_text(), "robot", str(path))
    assert model.default_tcp() == (tcp,)
    assert len(model.chain(tcp).joints) == joints  # the whole arm (Tiago: with its torso lift)


def test_without_a_tool_name_the_default_tcp_is_where_the_arm_ends() -> None:
    """The flange rule: the wrist is where the deepest links part ways (fingers); from its link
    along fixed joints until they branch. Here: an arm, a wrist link with a camera and a
    two-finger gripper, none with a tool-frame name."""
    joint = ('<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/>'
             '<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>'
             '<limit lower="-1" upper="1" effort="10" velocity="1"/></joint>')
    links = ["base", "l1", "l2", "wrist", "mount", "camera", "finger_a", "finger_b"]
    text = ('<robot name="r">' + "".join(f'<link name="{n}"/>' for n in links)
            + joint.format(n="j1", t="revolute", p="base", c="l1")
            + joint.format(n="j2", t="revolute", p="l1", c="l2")
            + joint.format(n="j3", t="revolute", p="l2", c="wrist")
            + joint.format(n="mount_fixed", t="fixed", p="wrist", c="mount")
            + joint.format(n="camera_fixed", t="fixed", p="mount", c="camera")
            + joint.format(n="fa", t="prismatic", p="mount", c="finger_a")
            + joint.format(n="fb", t="prismatic", p="mount", c="finger_b") + "</robot>")
    model = AgentModel(text, "robot")
    assert model.default_tcp() == ("mount",)
    assert [j.name for j in model.chain("mount").joints] == ["j1", "j2", "j3"]


def test_check_says_which_tcp_it_took(tmp_path: Path) -> None:
    """An outside arm by its absolute URDF path, no `tcp`: `check` names the frame the rule
    took."""
    import subprocess
    import sys

    urdf = _example_robot_data() / "kinova_description" / "robots" / "kinova.urdf"
    spec = tmp_path / "kinova.asm"
    spec.write_text(
        f'robot kinova {{\n  urdf "{urdf}"\n  skills all\n  capacity 100\n}}\n\n'
        "pose bench = (0.40, 0, 0.20)\n\npart A { mass 100 g }\npart B { mass 100 g }\n\n"
        "agent arm : kinova { base (0, 0, 0) }\n\n"
        "assembly AB {\n  feed A: pickup A at bench, place A at bench\n"
        "  feed B: pickup B at bench, place B at bench\n"
        "  join A, B -> AB {\n    task fix: place B at bench\n  }\n}\n", encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "compiler.cli", "check", str(spec)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "tcp             arm: j2s6s200_end_effector (the default rule)" in done.stdout


def test_a_capacity_for_the_wrong_number_of_joints_is_an_error(tmp_path: Path) -> None:
    """`capacity [..]` counts the joints from the base to the (first) tcp: 7 on the Panda."""
    import subprocess
    import sys

    text = (ROOT / "examples" / "aluminium_frame.asm").read_text()
    old = "agent cobot    : panda  { base (0, 0, 0) }"
    new = "agent cobot    : panda  { base (0, 0, 0) capacity [100, 100, 100] }"
    spec = tmp_path / "frame.asm"
    spec.write_text(text.replace(old, new), encoding="utf-8")
    line = text.split("\n").index(old) + 1
    done = subprocess.run([sys.executable, "-m", "compiler.cli", "check", str(spec)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 1
    first = done.stderr.splitlines()[0]
    assert first.startswith(f"{spec}:{line}:")
    assert "agent 'cobot': capacity has 3 values, its arm has 7 joints" in first
    right = spec.read_text().replace("capacity [100, 100, 100]", "capacity [100, 100, 100, "
                                     "100, 100, 100, 100]")
    spec.write_text(right, encoding="utf-8")
    ok = subprocess.run([sys.executable, "-m", "compiler.cli", "check", str(spec)], cwd=ROOT,
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr


def test_our_robots_load_and_name_their_tool_frames() -> None:
    panda = AgentModel(read_urdf(ROOT / "robots" / "panda.urdf"), "robot")
    assert panda.default_tcp() == ("panda_hand_tcp",)
    assert [j.name for j in panda.chain("panda_hand_tcp").joints] == [
        f"panda_joint{i}" for i in range(1, 8)]
    ur5 = AgentModel(read_urdf(ROOT / "robots" / "ur5.urdf"), "robot")
    assert ur5.default_tcp() == ("tool0",)
    # The seed of every IK attempt is inside the limits (the Panda's zero pose is not).
    assert panda.within_limits(panda.rest) and ur5.within_limits(ur5.rest)


def test_malformed_xml_names_the_line() -> None:
    error = error_of('<?xml version="1.0"?>\n<robot name="x">\n  <link name="a">\n</robot>\n')
    assert "robots/bad.urdf is not well-formed XML" in error.message
    assert "line 4" in error.message
    assert error.hint is not None and "<robot>" in error.hint


def test_a_missing_file_says_so(tmp_path: Path) -> None:
    (tmp_path / "panda.urdf").write_text(arm())
    with pytest.raises(ModelError) as caught:
        read_urdf(tmp_path / "pandaa.urdf")
    assert caught.value.message == f"URDF file not found: {tmp_path / 'pandaa.urdf'}"
    assert caught.value.hint == "URDF files there: panda.urdf"


def test_a_tcp_frame_that_does_not_exist_lists_the_frames_that_do() -> None:
    model = AgentModel(arm(), "robot", "robots/arm.urdf")
    with pytest.raises(ModelError) as caught:
        model.chain("tpi")
    assert caught.value.message == "robots/arm.urdf: no frame 'tpi' in the model"
    assert caught.value.hint is not None
    assert caught.value.hint == "did you mean 'tip'? frames (links): base, upper, tip"


def test_a_robot_with_no_movable_joints_is_refused() -> None:
    error = error_of(arm(kind="fixed", limit=""))
    assert error.message == "robots/bad.urdf: robot 'arm' has no movable joints"


def test_a_frame_no_joint_moves_is_refused() -> None:
    with pytest.raises(ModelError) as caught:
        AgentModel(arm(), "robot").chain("base")
    assert caught.value.message == "URDF: no movable joint moves frame 'base'"


def test_a_broken_tree_is_named_before_urdfdom_sees_it() -> None:
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    two_roots = ('<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
                 '<joint name="j" type="revolute"><parent link="a"/><child link="c"/>'
                 f"{limit}</joint></robot>")
    error = error_of(two_roots)
    assert error.message == "robots/bad.urdf: a URDF has one root link, this one has 2: a, b"
    missing = ('<robot name="r"><link name="a"/><joint name="j" type="revolute">'
               f'<parent link="a"/><child link="zz"/>{limit}</joint></robot>')
    error = error_of(missing)
    assert error.message == (
        "robots/bad.urdf: joint 'j' names child link 'zz', which is not defined")
    assert error.hint == "links: a"
    bad = arm().replace('xyz="0 0 0.1"', 'xyz="0 0 x"')
    assert error_of(bad).message == (
        "robots/bad.urdf: joint 'shoulder': <origin xyz=\"0 0 x\"> is not a number")


def test_other_unusable_files_get_their_own_message() -> None:
    assert "its root element is <sdf>" in error_of("<sdf/>").message
    xacro = ('<robot xmlns:xacro="http://ros.org/wiki/xacro" name="x">'
             '<xacro:macro name="m"/></robot>')
    assert "xacro" in error_of(xacro).message
    assert "has no <limit>" in error_of(arm(limit="")).message
    assert "of type 'floating'" in error_of(arm(kind="floating", limit="")).message
    assert "a human model needs the frames left_foot, right_foot, waist" in error_of(
        arm(), kind="human").message


def test_a_continuous_joint_becomes_a_wide_revolute_one() -> None:
    model = AgentModel(arm(kind="continuous", limit=""), "robot")
    assert math.isclose(model.upper[7], 2 * math.pi) and math.isclose(model.lower[7], -2 * math.pi)
    assert "<visual" not in clean_urdf(arm()) and "<collision" not in clean_urdf(arm())


def test_the_human_stands_between_its_soles_with_its_waist_held() -> None:
    human = AgentModel(human_urdf(1.75, 75.0), "human")
    left, right = human.supports["left_foot"], human.supports["right_foot"]
    assert np.allclose((left[:3, 3] + right[:3, 3]) / 2, 0.0, atol=1e-9)
    assert left[2, 3] == pytest.approx(0.0, abs=1e-9)
    assert human.default_tcp() == ("right_hand", "left_hand")
    assert "right_knee_flexion" in human.masked and "torso_rotation" not in human.masked
    chain = human.chain("right_hand")
    assert chain.joints[0].name == "torso_flexion" and len(chain.joints) == 10


def test_placing_a_model_puts_its_frames_in_the_world() -> None:
    base = Placement(position=(1.10, 0.0, -0.75), rpy=(0.0, 0.0, math.pi), span=SPAN)
    human = AgentModel(human_urdf(1.75, 75.0), "human")
    joints = human.q_dict(human.rest)
    human.place(joints, base)
    world = human.robot.get_T_world_frame("left_foot")
    assert np.allclose(world, transform(base) @ human.supports["left_foot"], atol=1e-9)


def test_placo_ik_reaches_a_target_and_is_checked_by_forward_kinematics() -> None:
    panda = AgentModel(read_urdf(ROOT / "robots" / "panda.urdf"), "robot")
    chain = panda.chain("panda_hand_tcp")
    ik = PlacoIK(panda, chain, Tolerances(), LoopSettings())
    target = np.eye(4)
    target[:3, :3] = np.diag([1.0, -1.0, -1.0])
    target[:3, 3] = (0.45, 0.1, 0.35)
    q = ik.solve(target)
    assert q is not None and ik.valid(q, target)
    assert np.allclose(panda.frame_pose(q, "panda_hand_tcp")[:3, 3], target[:3, 3], atol=1e-3)
    target[:3, 3] = (2.0, 0.0, 0.0)
    assert ik.solve(target) is None


SLIDER = """<robot name="slider">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="tool"/>
  <joint name="turn" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.2" rpy="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0.1 0 0"/><axis xyz="0.6 0.8 0"/>
    <limit lower="0" upper="0.4" effort="1" velocity="1"/></joint>
  <joint name="tilt" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0 0.05 0.3" rpy="0 0.3 0.2"/><axis xyz="1 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="c"/><child link="tool"/>
    <origin xyz="0.2 0 0.1" rpy="0.5 0 0"/></joint>
</robot>"""


def test_the_batched_kinematics_agree_with_pinocchio() -> None:
    """The pre-check's own FK and Jacobian, on prismatic and unaligned axes, match pinocchio."""
    import pinocchio as pin

    from compiler.bodies.ik_precheck import BatchIK

    model = AgentModel(SLIDER, "robot")
    chain = model.chain("tool")
    batch = BatchIK(chain, Tolerances(), LoopSettings())
    rng = np.random.default_rng(1)
    qs = rng.uniform(chain.lower, chain.upper, size=(5, 3))
    rot, pos, axes, origins = batch.forward(qs)
    fid = model.model.getFrameId("tool")
    for k, values in enumerate(qs):
        q = model.rest.copy()
        q[chain.q_indices] = values
        tcp = model.frame_pose(q, "tool")
        assert np.allclose(rot[k], tcp[:3, :3]) and np.allclose(pos[k], tcp[:3, 3])
        jacobian = pin.computeFrameJacobian(model.model, model.data, q, fid,
                                            pin.LOCAL_WORLD_ALIGNED)
        columns = [model.model.idx_vs[model.model.getJointId(j.name)] for j in chain.joints]
        ours = batch._jacobian(axes[:, k:k + 1], origins[:, k:k + 1], pos[k:k + 1],
                               np.ones(1))[0]
        assert np.allclose(ours.T, jacobian[:, columns])
