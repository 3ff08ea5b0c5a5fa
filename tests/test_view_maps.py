"""The view of a cell whose D came from reachability maps, and where its notes go.

A map holds D per voxel, not which of a sphere's N points were reached: such a sphere is drawn
grey and said once, never as "0 points reached" per pair (which is what the view said, with up
to 15 notes above the task selector). A tiny map of the paper's bench is built on a real Dask
cluster by `rolecast map`, named by a copy of the paper's spec, and viewed as a user would.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pictures_helpers import ROOT, compiled, env, free_port, rolecast
from viser_state import SceneState, read_scene

REGION = "0.45:0.6,-0.05:0.05,0.05:0.15"
"""A box around the paper's bench (0.55, 0, 0.1): 4 x 3 x 3 voxels at 5 cm."""


@pytest.fixture(scope="module")
def mapped_spec(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("mapped")
    built = rolecast("map", "panda", "--region", REGION, "--chunk", "2", "--workers", "1",
                     "-o", str(folder / "panda.zarr"))
    assert built.returncode == 0, built.stderr
    spec = folder / "frame.asm"
    spec.write_text((ROOT / "examples" / "aluminium_frame.asm").read_text()
                    + '\nsettings {\n  map "panda.zarr"\n}\n')
    return spec


def _serve(target: Path, *more: str) -> tuple[SceneState, str]:
    """The scene `rolecast view TARGET` serves, and what it printed on standard error."""
    port = free_port()
    process = subprocess.Popen(
        [sys.executable, "-m", "compiler.cli", "view", str(target), "--no-browser", "--port",
         str(port), *more], cwd=ROOT, env=env(), stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    try:
        line = process.stdout.readline() if process.stdout else ""
        assert f"http://127.0.0.1:{port}" in line, (line, process.stderr and
                                                    process.stderr.read())
        scene = read_scene(port)
    finally:
        process.kill()
        _, err = process.communicate(timeout=30)
    return scene, err


def _colours(scene: SceneState, name: str) -> np.ndarray:
    return np.asarray(scene.nodes[name].props["colors"]).reshape(-1, 3)


def _notes(scene: SceneState) -> tuple[dict[str, Any], str]:
    """(the notes folder, the text of the notes in it)."""
    folder = next(g for g in scene.gui.values()
                  if str(g.get("label", "")).startswith("notes ("))
    inside = [g for g in scene.gui.values() if g.get("container_uuid") == folder["uuid"]]
    return folder, " ".join(str(g.get("_markdown", "")) for g in inside)


def test_a_sphere_read_from_a_map_is_grey_and_said_once(mapped_spec: Path) -> None:
    scene, err = _serve(mapped_spec, "--task", "hold_lp")
    from_map = _colours(scene, "/reach/bench/cobot/panda_hand_tcp")
    assert len(from_map) == 100
    # Neither green nor red: one grey for every point.
    assert len({tuple(c) for c in from_map}) == 1
    r, g, b = from_map[0]
    assert abs(int(r) - int(g)) < 20 and abs(int(g) - int(b)) < 20
    # The exact spheres keep their points: the cobot reaches most of the storage poses.
    exact = _colours(scene, "/reach/storage_sp/cobot/panda_hand_tcp")
    assert np.any(exact[:, 1] > exact[:, 0]) and np.any(exact[:, 0] > exact[:, 1])
    # Regression: "cobot at bench (panda_hand_tcp): 0 points reached here, the plan says R = 79".
    assert "0 points reached" not in err
    said = [n for n in err.splitlines() if "read from reachability map" in n]
    assert said == ["rolecast view: note: D of 1 (agent, pose) pair was read from reachability "
                    "map (panda.zarr): a map keeps D per voxel, not which of a sphere's N "
                    "points were reached, so those spheres are drawn grey, their D in the task "
                    "panel"]
    folder, text = _notes(scene)
    assert "read from reachability map" in text and "0 points reached" not in text
    legend = " ".join(str(g.get("_markdown", "")) for g in scene.gui.values())
    assert "grey: D read from a map" in legend


def test_notes_are_one_closed_folder_below_the_task_selector(mapped_spec: Path) -> None:
    """Regression: up to 15 notes sat in the first panel, above the task selector, and
    pushed it off the screen."""
    plan = json.loads(compiled("aluminium_frame").read_text())
    plan["objective"]["cost"] += 1.0  # a plan that does not verify: a note per violation
    for task in plan["tasks"]:
        for cost in task["costs"].values():
            if cost["total"] is not None:
                cost["total"] += 0.5
    target = mapped_spec.parent / "edited.plan.json"
    target.write_text(json.dumps(plan))
    scene, err = _serve(target)
    folder, text = _notes(scene)
    assert folder["expand_by_default"] is False
    count = int(folder["label"].removeprefix("notes (").removesuffix(")"))
    assert count == len([n for n in err.splitlines() if n.startswith("rolecast view: note:")])
    assert count >= 5 and "does not verify" in text
    selector = scene.gui_by_label("task")
    assert selector["order"] < folder["order"]
    first = min((g for g in scene.gui.values() if g.get("container_uuid") == "root"),
                key=lambda g: g["order"])
    assert "note" not in str(first.get("_markdown", ""))  # the header names the plan only


def test_a_plan_whose_D_came_from_a_map_draws_grey_spheres_without_its_spec(
        mapped_spec: Path, tmp_path: Path) -> None:
    """The same from a plan alone (its spec gone): the plan's `reach_sources` say which D came
    from a map, and those spheres are not recomputed point by point."""
    plan = tmp_path / "frame.plan.json"
    done = rolecast("compile", str(mapped_spec), "-o", str(plan))
    assert done.returncode == 0, done.stderr
    data = json.loads(plan.read_text())
    assert any(s["source"] == "map" for s in data["reach_sources"])
    data["spec"]["path"] = str(tmp_path / "gone.asm")
    plan.write_text(json.dumps(data))
    scene, err = _serve(plan)
    assert "is not found" in err
    from_map = _colours(scene, "/reach/bench/cobot/panda_hand_tcp")
    assert len({tuple(c) for c in from_map}) == 1
    assert "0 points reached" not in err and "read from reachability map" in err
