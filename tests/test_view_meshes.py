"""A URDF's visual meshes in the view: COLLADA (`.dae`, most ROS descriptions) read through
pycollada, and a mesh that cannot be read is the URDF's mistake in one line, never exit 70.

The real `.dae` URDF is example-robot-data's UR5 (a test dependency), compiled and viewed by the
command as a user would; what is served is compared with the mesh files read here on their own.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pictures_helpers import ROOT, env, free_port, rolecast
from viser_state import read_scene

SPEC = """robot ur5 {{
  urdf "{urdf}"
  tcp tool0
  skills all
  capacity 100
}}
pose bench = (0.40, 0.1, 0.20)
part A {{ mass 100 g }}
part B {{ mass 100 g }}
agent arm : ur5 {{ base (0, 0, 0) }}
assembly AB {{
  feed A: pickup A at bench, place A at bench
  feed B: pickup B at bench, place B at bench
  join A, B -> AB {{
    task fix: place B at bench
  }}
}}
"""


def _ur5() -> Path:
    import cmeel

    site = Path(cmeel.__file__).resolve().parent.parent
    path = (site / "cmeel.prefix" / "share" / "example-robot-data" / "robots" / "ur_description"
            / "urdf" / "ur5_robot.urdf")
    if not path.is_file():
        pytest.skip("example-robot-data is not installed")
    return path


def test_a_urdf_with_collada_meshes_is_drawn_with_them(tmp_path: Path) -> None:
    """Regression (issue 22): `rolecast view` exited 70 (missing pycollada) on any URDF with
    `.dae` meshes."""
    import trimesh

    urdf = _ur5()
    spec = tmp_path / "ur5.asm"
    spec.write_text(SPEC.format(urdf=urdf))
    port = free_port()
    process = subprocess.Popen(
        [sys.executable, "-m", "compiler.cli", "view", str(spec), "--no-browser", "--port",
         str(port)], cwd=ROOT, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)
    try:
        line = process.stdout.readline() if process.stdout else ""
        assert f"http://127.0.0.1:{port}" in line, (line, process.stderr and
                                                    process.stderr.read())
        scene = read_scene(port)
    finally:
        process.kill()
        _, err = process.communicate(timeout=30)
    assert "not found" not in err and "Traceback" not in err
    meshes = urdf.parent.parent / "meshes" / "ur5" / "visual"
    for link, file in (("base_link", "base"), ("shoulder_link", "shoulder"),
                       ("upper_arm_link", "upperarm"), ("forearm_link", "forearm"),
                       ("wrist_1_link", "wrist1"), ("wrist_2_link", "wrist2"),
                       ("wrist_3_link", "wrist3")):
        node = scene.nodes[f"/agents/arm/links/{link}"]
        served = np.asarray(node.props["vertices"]).reshape(-1, 3)
        mesh = trimesh.load(meshes / f"{file}.dae", force="mesh")  # the visual's origin is 0
        assert len(served) == len(mesh.vertices) > 1000, link
        assert np.allclose(served, np.asarray(mesh.vertices, dtype=np.float32), atol=1e-6)


ARM = """<robot name="arm">
  <link name="base"><visual><geometry><mesh filename="{mesh}"/></geometry></visual></link>
  <link name="l1"/>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="tip"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="1"/></joint>
</robot>
"""


def test_a_mesh_that_cannot_be_read_is_the_urdf_s_mistake_in_one_line(tmp_path: Path) -> None:
    """A corrupt COLLADA file: `check` and `compile` never read visuals, the view does; it
    was exit 70 (`DaeMalformedError`)."""
    (tmp_path / "base.dae").write_text("<not COLLADA")
    urdf = (ROOT / "robots" / "ur5.urdf").read_text().replace(
        '<link name="base_link"/>', '<link name="base_link"><visual><geometry>'
        '<mesh filename="base.dae"/></geometry></visual></link>')
    (tmp_path / "ur5.urdf").write_text(urdf)
    spec = tmp_path / "arm.asm"
    spec.write_text(SPEC.format(urdf="ur5.urdf"))
    assert rolecast("compile", str(spec), "-o", str(tmp_path / "arm.plan.json")).returncode == 0
    done = rolecast("view", str(spec), "--no-browser", "--port", str(free_port()))
    assert done.returncode == 1, done.stderr
    assert done.stderr.startswith("rolecast: error: the URDF of agent 'arm': link base_link: "
                                  "mesh base.dae: cannot be read as a dae file: ")
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr


@pytest.mark.parametrize(("make", "said"), [
    ("fifo", "a FIFO (named pipe), not a regular file"),
    ("directory", "a directory, not a regular file"),
    ("garbage", "cannot be read as a stl file"),
    ("bad scale", '<mesh scale="1 x 1"> is not three numbers'),
    ("bad origin", '<origin xyz="0 0"> is not three numbers'),
])
def test_every_way_a_mesh_cannot_be_read_is_said(tmp_path: Path, make: str, said: str) -> None:
    """Each in one line, none a hang (a FIFO opened for reading waits for a writer) or a
    traceback."""
    from compiler.bodies.urdf import ModelError
    from compiler.pictures.bodies import link_shapes

    mesh = tmp_path / "part.stl"
    visual = '<mesh filename="part.stl"/>'
    origin = ""
    if make == "fifo":
        os.mkfifo(mesh)
    elif make == "directory":
        mesh.mkdir()
    else:
        mesh.write_bytes(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nendloop\n"
                         b"endfacet\nendsolid\n")  # a facet of one vertex
        if make == "bad scale":
            visual = '<mesh filename="part.stl" scale="1 x 1"/>'
        elif make == "bad origin":
            origin = '<origin xyz="0 0"/>'
    urdf = ARM.replace('<mesh filename="{mesh}"/>', visual).replace(
        "<visual><geometry>", f"<visual>{origin}<geometry>")
    with pytest.raises(ModelError, match="link base") as raised:
        link_shapes(urdf, "robot", tmp_path)
    assert said in str(raised.value)


def test_a_mesh_with_no_triangles_is_drawn_from_the_joint_frames_and_said(
        tmp_path: Path) -> None:
    """example-robot-data's ANYmal B foot is such a COLLADA file: the link is not an error,
    it is drawn as the links without visuals are, with a note."""
    import shutil

    from compiler.pictures.bodies import link_shapes

    foot = (_ur5().parents[2] / "anymal_b_simple_description" / "meshes" / "foot"
            / "anymal_foot.dae")
    if not foot.is_file():
        pytest.skip("example-robot-data has no ANYmal B foot")
    shutil.copy(foot, tmp_path / "base.dae")
    notes: list[str] = []
    shapes = {s.link: s for s in link_shapes(ARM.format(mesh="base.dae"), "robot", tmp_path,
                                             notes)}
    assert notes == ["link base: mesh base.dae holds no triangles, drawn from its joint frames"]
    assert not shapes["base"].from_urdf
