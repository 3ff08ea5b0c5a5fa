"""The view's labels: readable from the opening camera, and the cost terms named for what they
are, with D and V beside them.

Every example's view is served on a real viser server, each task is selected in turn, and the
scene is read back as the browser receives it (tests/viser_state.py). A label is drawn at a
constant size on the screen (viser: a 12 px em in an 800 px tall viewport, at any height), so
its box is worked out here from the initial camera the page opens with and the label's text
(0.5 em a character: the view's labels measure 0.45 em in Chromium), and no two boxes of
visible labels may overlap.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from pictures_helpers import compiled, free_port
from viser_state import SceneState, read_scene

from compiler.plan import read_plan

EXAMPLES = ("aluminium_frame", "control_box", "motor_mount")
EM = 12.0 / 800.0
Box = tuple[float, float, float, float]


def _rotation(wxyz: Any) -> np.ndarray:
    w, x, y, z = (float(v) for v in wxyz)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _screen(scene: SceneState, point: np.ndarray) -> tuple[float, float]:
    """A point on the opening camera's screen, in viewport heights (y up)."""
    eye = np.asarray(scene.camera["position"], dtype=float)
    target = np.asarray(scene.camera["look_at"], dtype=float)
    fov = scene.camera.get("fov", math.radians(75.0))  # three.js's and viser's default
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    offset = point - eye
    depth = float(offset @ forward)
    assert depth > 0
    scale = 1.0 / (2.0 * math.tan(fov / 2.0) * depth)
    return float(offset @ right) * scale, float(offset @ up) * scale


def label_boxes(scene: SceneState) -> dict[str, Box]:
    """Every visible label's box on the opening screen."""
    out = {}
    for name, node in scene.nodes.items():
        text = node.props.get("text", "")
        if node.kind != "LabelMessage" or not node.visible or not text:
            continue
        local = np.asarray(node.position, dtype=float)
        parent = scene.nodes.get(name.rsplit("/", 1)[0])
        world = local if parent is None else (
            np.asarray(parent.position) + _rotation(parent.wxyz) @ local)
        x, y = _screen(scene, world)
        lines = text.split("\n")
        width = max(len(line) for line in lines) * 0.5 * EM
        height = len(lines) * 1.1 * EM
        vertical, horizontal = node.props.get("anchor", "top-left").split("-")
        left = {"left": x, "center": x - width / 2, "right": x - width}[horizontal]
        bottom = {"bottom": y, "center": y - height / 2, "top": y - height}[vertical]
        out[name] = (left, bottom, left + width, bottom + height)
    return out


def overlapping(boxes: dict[str, Box]) -> list[tuple[str, str]]:
    names = sorted(boxes)
    found = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            p, q = boxes[a], boxes[b]
            if p[0] < q[2] and q[0] < p[2] and p[1] < q[3] and q[1] < p[3]:
                found.append((a, b))
    return found


@pytest.mark.parametrize("example", EXAMPLES)
def test_no_label_covers_another_from_the_opening_camera(example: str) -> None:
    """Regression: the paper's storage poses, 7 cm apart, had their names on top of each
    other; motor_mount's two cobots, side by side seen from the front, had their cost labels
    at one spot, and its shaft, flange and grip labels were one blot."""
    from compiler.pictures.cell import Cell, plan_bodies
    from compiler.pictures.serve import REST, start

    plan = read_plan(compiled(example))
    server, scene = start(Cell(plan, plan_bodies(plan), [], "none (this test)"), free_port())
    try:
        for task in [REST, *scene.tasks]:
            scene.task.value = task  # type: ignore[misc]
            state = read_scene(server.get_port())
            boxes = label_boxes(state)
            expected = len(plan.agents) + len(plan.poses) + (
                len(plan.agents) if task != REST else 0)
            assert len(boxes) == expected, task
            assert overlapping(boxes) == [], task
    finally:
        server.stop()


def test_the_terms_are_named_for_what_they_are_with_D_and_V_beside() -> None:
    """Regression: the view wrote `D 0.000 + V 0.688` for a worker who reaches the bench from
    every frame: those are |log D| and |log(1 - V)|; D is 1.00 there."""
    from compiler.pictures.cell import Cell, plan_bodies
    from compiler.pictures.serve import start

    plan = read_plan(compiled("aluminium_frame"))
    task = next(t for t in plan.tasks if t.name == "hold_lp")
    server, scene = start(Cell(plan, plan_bodies(plan), [], "none (this test)"), free_port(),
                          task="hold_lp")
    try:
        state = read_scene(server.get_port())
    finally:
        server.stop()
    panel = next(g["_markdown"] for g in state.gui.values()
                 if "assigned to" in str(g.get("_markdown", "")))
    for agent, cost in task.costs.items():
        assert cost.total is not None and cost.dexterity is not None
        assert cost.effort is not None
        (pose_d,) = [s.reach.D for s in cost.steps if s.reach is not None]
        terms = (f"|log D| {cost.dexterity:.3f} (D {pose_d:.2f}) + |log(1 − V)| "
                 f"{cost.effort:.3f}")
        assert f"{terms} (V at end {cost.V:.3f})" in panel, agent
        label = state.nodes[f"/terms/{agent}"].props["text"]
        assert f"c {cost.total:.3f}" in label and f"{terms} (V {cost.V:.3f})" in label
    operator = task.costs["operator"]
    assert operator.dexterity == 0.0 and "(D 1.00)" in state.nodes["/terms/operator"].props[
        "text"]


def test_a_weight_that_is_not_one_is_in_the_term_s_name() -> None:
    """control_box's worker weighs effort double: its effort term is 2·|log(1 − V)|."""
    from compiler.pictures import terms

    plan = read_plan(compiled("control_box"))
    fitter = next(a for a in plan.agents if a.name == "fitter")
    assert fitter.weights.effort == 2.0
    cost = next(t.costs["fitter"] for t in plan.tasks if t.costs["fitter"].total is not None)
    line = terms.line("fitter", cost, False, terms.weights(plan, "fitter"))
    assert f"2·|log(1 − V)| {cost.effort:.3f}" in line
