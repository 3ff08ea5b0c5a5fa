"""`rolecast view`: the cell served by viser, checked in what it serves and in a real browser.

The end-to-end test starts the command in a subprocess on a free port, reads the scene back as
viser's web client receives it (tests/viser_state.py), checks it against the plan file read on
its own (agents, poses, the reach points of every sphere, the configurations), lets a headless
Chromium render it, and stops it with Ctrl-C. The task selector is driven in-process on a real
viser server.
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pictures_helpers import ROOT, compiled, env, free_port, needs_browser
from viser_state import SceneState, read_scene

from compiler.plan import read_plan


def _rotation(wxyz: Any) -> np.ndarray:
    w, x, y, z = (float(v) for v in wxyz)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _fixed_child(urdf: str, frame: str) -> tuple[str, np.ndarray]:
    """(parent link, offset) of a frame hung on a fixed joint, read from the URDF text."""
    for joint in ET.fromstring(urdf).iter("joint"):
        child = joint.find("child")
        if child is not None and child.get("link") == frame:
            origin = joint.find("origin")
            xyz = [float(v) for v in (origin.get("xyz") if origin is not None else "0 0 0")
                   .split()]
            parent = joint.find("parent")
            assert parent is not None
            return parent.get("link", ""), np.asarray(xyz)
    raise AssertionError(f"no fixed joint to {frame}")


def _urdf(agent: dict[str, Any]) -> str:
    if agent["kind"] == "human":
        from compiler.bodies.human_urdf import human_urdf

        return human_urdf(agent["body"]["height"], agent["body"]["mass"])
    return (ROOT / agent["urdf"]).read_text()


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """`rolecast view examples/aluminium_frame.asm --task hold_lp` running on a free port."""
    plan_path = compiled("aluminium_frame")  # fills the cache; the view compiles again itself
    port = free_port()
    process = subprocess.Popen(
        [sys.executable, "-m", "compiler.cli", "view", "examples/aluminium_frame.asm",
         "--no-browser", "--port", str(port), "--task", "hold_lp"],
        cwd=ROOT, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = process.stdout.readline() if process.stdout else ""
        assert f"http://127.0.0.1:{port}" in line, (line, process.stderr and process.stderr.read())
        yield process, port, json.loads(plan_path.read_text())
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


def test_the_view_serves_every_agent_pose_and_reach_point(served: Any) -> None:
    _, port, plan = served
    scene: SceneState = read_scene(port)
    for agent in plan["agents"]:
        links = scene.under(f"/agents/{agent['name']}/links/")
        assert len(links) >= 6 and all(n.kind == "MeshMessage" for n in links.values())
        base = scene.nodes[f"/agents/{agent['name']}/base"]
        assert np.allclose(base.position, agent["base"]["position"])
    for pose in plan["poses"]:
        node = scene.nodes[f"/poses/{pose['name']}"]
        assert node.kind == "FrameMessage" and np.allclose(node.position, pose["position"])
        assert scene.nodes[f"/poses/{pose['name']}/label"].props["text"] == pose["name"]
    samples, radius = plan["physics"]["reach"]["samples"], plan["physics"]["reach"]["radius"]
    checked = set()
    for task in plan["tasks"]:
        for agent, cost in task["costs"].items():
            for step in cost["steps"]:
                reach = step["reach"]
                if not step["pose"] or reach is None or len(reach["tcps"]) != 1:
                    continue
                cloud = scene.nodes[f"/reach/{step['pose']}/{agent}/{reach['tcp']}"]
                points = np.asarray(cloud.props["points"]).reshape(-1, 3)
                colours = np.asarray(cloud.props["colors"]).reshape(-1, 3)
                assert len(points) == samples
                assert np.allclose(np.linalg.norm(points, axis=1), radius, atol=1e-6)
                pose = next(p for p in plan["poses"] if p["name"] == step["pose"])
                assert np.allclose(cloud.position, pose["position"])
                green = int(np.sum(colours[:, 1] > colours[:, 0]))
                assert green == reach["R"], (step["pose"], agent)  # the plan's R, point by point
                checked.add((step["pose"], agent))
    assert len(checked) == len(plan["poses"]) + 1  # the cobot everywhere, the worker at the bench
    # The worker cannot reach the storage poses: its spheres there are all red.
    for pose in ("storage_sp", "storage_cj", "storage_lp"):
        for hand in ("left_hand", "right_hand"):
            colours = np.asarray(scene.nodes[f"/reach/{pose}/operator/{hand}"].props["colors"])
            assert not np.any(colours.reshape(-1, 3)[:, 1] > colours.reshape(-1, 3)[:, 0])


def test_the_view_puts_every_agent_in_its_hold_configuration(served: Any) -> None:
    _, port, plan = served
    scene = read_scene(port)
    task = next(t for t in plan["tasks"] if t["name"] == "hold_lp")
    bench = next(p for p in plan["poses"] if p["name"] == "bench")["position"]
    for agent in plan["agents"]:
        cost = task["costs"][agent["name"]]
        reach = cost["steps"][0]["reach"]
        # The served links put the TCP where the plan's q puts it: at the bench, within the
        # IK's 1 mm (the TCP hangs on a fixed joint of its link, read from the URDF here).
        parent, offset = _fixed_child(_urdf(agent), reach["tcp"])
        link = scene.nodes[f"/agents/{agent['name']}/links/{parent}"]
        tcp = np.asarray(link.position) + _rotation(link.wxyz) @ offset
        assert np.linalg.norm(tcp - np.asarray(bench)) < 1.5e-3, agent["name"]
        load = scene.nodes[f"/loads/{agent['name']}"]
        assert load.kind == "BoxMessage" and load.visible
        assert np.linalg.norm(np.asarray(load.position) - tcp) < 1e-3
        label = scene.nodes[f"/terms/{agent['name']}"]
        assert label.visible and f"c {cost['total']:.3f}" in label.props["text"]
    selector = scene.gui_by_label("task")
    assert selector["value"] == "hold_lp"
    order = sorted(plan["tasks"], key=lambda t: (t["start"] is None, t["start"] or 0.0))
    assert selector["options"][1:] == [t["name"] for t in order]
    panel = next(g for g in scene.gui.values() if "hold_lp" in str(g.get("_markdown", "")))
    assert f"cobot (assigned): c = {task['costs']['cobot']['total']:.3f}" in panel["_markdown"]


def test_the_cobots_links_are_its_forward_kinematics_at_the_plans_q(served: Any) -> None:
    """Every served Panda link against pinocchio's own forward kinematics of the URDF."""
    import pinocchio as pin

    from compiler.bodies.urdf import clean_urdf

    _, port, plan = served
    scene = read_scene(port)
    agent = next(a for a in plan["agents"] if a["name"] == "cobot")
    q = next(t for t in plan["tasks"] if t["name"] == "hold_lp")["costs"]["cobot"]["steps"][0][
        "reach"]["q"]
    model = pin.buildModelFromXML(clean_urdf(_urdf(agent)))
    data = model.createData()
    config = pin.neutral(model)
    for name, value in q.items():
        config[model.idx_qs[model.getJointId(name)]] = value
    pin.framesForwardKinematics(model, data, config)
    links = scene.under("/agents/cobot/links/")
    for name, node in links.items():
        frame = data.oMf[model.getFrameId(name.rsplit("/", 1)[1])]
        assert np.allclose(node.position, frame.translation, atol=1e-6), name
        assert np.allclose(_rotation(node.wxyz), frame.rotation, atol=1e-6), name


@needs_browser
def test_a_real_browser_renders_the_view(served: Any) -> None:
    from compiler.pictures.browser import Browser, non_blank

    _, port, _ = served
    with Browser(width=1280, height=800) as browser:
        shown = browser.load(f"http://127.0.0.1:{port}/", ready=(
            "document.querySelector('canvas') !== null && "
            "document.body.innerText.includes('hold_lp')"), settle=3.0)
    assert shown.errors == []
    assert shown.outside() == []
    assert non_blank(shown.png)
    from io import BytesIO

    from PIL import Image

    # The 3D canvas itself (left of the control panel) is drawn, not a blank page: the agents'
    # colours are in it.
    canvas = Image.open(BytesIO(shown.png)).convert("RGB").crop((0, 150, 900, 800))
    colours = {c for _, c in canvas.getcolors(maxcolors=1 << 20) or []}
    assert any(b > r + 40 and b > g for r, g, b in colours)  # the worker's blue


def test_ctrl_c_stops_the_view_cleanly(served: Any) -> None:
    process, port, _ = served
    read_scene(port)  # it serves until then
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=20)
    assert process.returncode == 0, err
    assert "rolecast view: stopped" in out and "Traceback" not in err


# -- in-process: the task selector on a real viser server ----------------------------------------


def test_the_task_selector_moves_every_agent_to_each_configuration() -> None:
    from compiler.pictures.cell import Cell, moments, plan_bodies, posture
    from compiler.pictures.serve import REST, start

    plan = read_plan(compiled("aluminium_frame"))
    cell = Cell(plan, plan_bodies(plan), [], "none (this test)")
    server, scene = start(cell, free_port())
    try:
        for task in plan.tasks:
            scene.task.value = task.name  # type: ignore[misc]
            for moment in moments(plan, task.name):
                scene.step.value = moment.label  # type: ignore[misc]
                for agent, cost in task.costs.items():
                    held = posture(cost, agent, moment)
                    assert scene.current[agent] == (held.q if held else {}), (task.name, agent)
                    assert scene.loads[agent].visible == bool(held and held.load > 0)
        feed = next(t for t in plan.tasks if t.name == "feed_SP")
        path = feed.costs["cobot"].steps[1].path
        scene.task.value = "feed_SP"  # type: ignore[misc]
        scene.step.value = "2/3 transport, path point 3/5"  # type: ignore[misc]
        assert scene.current["cobot"] == path[2].q
        scene.task.value = REST  # type: ignore[misc]
        assert all(q == {} for q in scene.current.values())
    finally:
        server.stop()


def test_gestures_are_the_ones_a_run_waits_for() -> None:
    """The report's hourglasses are the gestures a run really waits for: every example's plan
    run to its end with the simulated worker, and the tasks it acknowledged by a gesture (an
    `ack` event) are exactly the ones the report marks, each by the worker it names."""
    from compiler.execution.session import Session
    from compiler.pictures.gestures import gesture_waits

    for example in ("aluminium_frame", "control_box", "motor_mount"):
        plan = read_plan(compiled(example))
        session = Session(plan, seed=1)
        session.run_to_end()
        assert session.finished, example
        acked = {e["task"] for e in session.events if e["type"] == "ack"}
        waits = gesture_waits(plan)
        assert acked == {t for t, worker in waits.items() if worker is not None}, example
        awaited = {e["task"] for e in session.events if e["type"] == "await"}
        assert awaited == acked, example


def test_a_plan_without_its_spec_gets_its_points_from_its_own_numbers(tmp_path: Path) -> None:
    from compiler.pictures.cell import load_cell

    data = json.loads(compiled("aluminium_frame").read_text())
    data["spec"]["path"] = str(tmp_path / "gone.asm")
    alone = tmp_path / "alone.plan.json"
    alone.write_text(json.dumps(data))
    import os

    before = os.environ.get("ROLECAST_CACHE_DIR")
    os.environ["ROLECAST_CACHE_DIR"] = env()["ROLECAST_CACHE_DIR"]
    try:
        cell = load_cell(alone)
    finally:
        if before is None:
            del os.environ["ROLECAST_CACHE_DIR"]
        else:
            os.environ["ROLECAST_CACHE_DIR"] = before
    assert cell.notes[0].startswith("the reach points are recomputed from the plan's numbers")
    assert "is not found" in cell.notes[0]
    # Every (agent, pose, TCP) has its sphere; where its R differs from the plan's (the plan's
    # numbers are rounded), a note says so, never silently.
    assert {(s.agent, s.pose) for s in cell.spheres} == {
        (a["name"], p["name"]) for a in data["agents"] for p in data["poses"]}
    stated = {(a, s["pose"], s["reach"]["tcp"]): s["reach"]["R"] for t in data["tasks"]
              for a, c in t["costs"].items() for s in c["steps"] if s["reach"] and s["pose"]}
    for sphere in cell.spheres:
        want = stated.get((sphere.agent, sphere.pose, sphere.tcp))
        if want is not None and want != sphere.R:
            assert any(sphere.pose in n and sphere.agent in n for n in cell.notes[1:])


def test_a_urdf_with_visuals_is_drawn_with_them(tmp_path: Path) -> None:
    from compiler.pictures.bodies import link_shapes

    urdf = """<robot name="r">
      <link name="base"><visual><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.1 0.1"/>
        </geometry></visual></link>
      <link name="arm"><visual><geometry><mesh filename="package://r/meshes/arm.stl"/>
        </geometry></visual></link>
      <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
        <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>"""
    notes: list[str] = []
    shapes = {s.link: s for s in link_shapes(urdf, "robot", tmp_path, notes)}
    box = shapes["base"]
    assert box.from_urdf
    assert np.allclose(box.vertices.min(axis=0), [-0.1, -0.05, 0.0], atol=1e-6)
    assert np.allclose(box.vertices.max(axis=0), [0.1, 0.05, 0.1], atol=1e-6)
    # A mesh that is not on this machine: the link is left undrawn and the view says so.
    assert "arm" not in shapes and "mesh package://r/meshes/arm.stl not found" in notes[0]


def test_every_reach_job_records_its_points_and_a_cache_entry_without_them_is_redone(
        tmp_path: Path) -> None:
    from compiler.base.diagnostics import Span
    from compiler.bodies.urdf import read_urdf
    from compiler.language.spec import Placement
    from compiler.reach.cache import ReachCache
    from compiler.reach.pool import reachability
    from compiler.reach.problem import ReachProblem, sphere_points

    span = Span(file="t", line=1, column=1, end_line=1, end_column=1)
    problem = ReachProblem(agent="cobot", pose="p", kind="robot",
                           urdf=read_urdf(ROOT / "robots" / "panda.urdf"),
                           base=Placement(position=(0.1, 0.0, 0.0), rpy=(0.0, 0.0, 0.3),
                                          span=span),
                           position=(0.6, 0.0, 0.2), samples=30)
    cache = ReachCache(tmp_path)
    first = reachability([problem], workers=1, cache=cache)[problem.key]
    answer = next(iter(first.tcps.values()))
    assert answer.reached == sorted(answer.reached) and len(answer.reached) == first.R > 0
    assert all(0 <= i < 30 for i in answer.reached)
    points = sphere_points(problem)
    assert points.shape == (30, 3)
    assert np.allclose(np.linalg.norm(points - np.array([0.6, 0.0, 0.2]), axis=1), 0.025)
    (entry,) = list(cache.directory.glob("*.json"))
    stored = json.loads(entry.read_text())
    del stored["value"]["reached"]  # an entry written before the per-point record existed
    entry.write_text(json.dumps(stored))
    again = reachability([problem], workers=1, cache=cache)[problem.key]
    assert again.R == first.R and next(iter(again.tcps.values())).reached == answer.reached
    assert "reached" in json.loads(entry.read_text())["value"]
    assert math.isclose(again.D, first.D)


def test_view_errors_are_one_line_and_never_a_traceback(tmp_path: Path) -> None:
    from pictures_helpers import rolecast

    done = rolecast("view", "specs/panda.asm", "--no-browser")
    assert done.returncode == 1
    assert done.stderr.strip() == "specs/panda.asm: error: no assembly to compile (a module)"
    bad = tmp_path / "bad.asm"
    bad.write_text("\npart A { mass 1 kg }\nagent x : nothere { base (0, 0, 0) }\n")
    done = rolecast("view", str(bad), "--no-browser")
    assert done.returncode == 1 and f"{bad}:3:11: error: unknown agent type" in done.stderr
    done = rolecast("view", str(tmp_path / "nope.plan.json"), "--no-browser")
    assert done.returncode == 2 and "rolecast: error: no such plan file" in done.stderr
    done = rolecast("view", str(compiled("aluminium_frame")), "--task", "nope", "--no-browser")
    assert done.returncode == 2 and "no task 'nope' in the plan" in done.stderr
    for result in (done,):
        assert "Traceback" not in result.stderr
