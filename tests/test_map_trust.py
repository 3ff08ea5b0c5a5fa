"""A map is not taken on its word (issue 25): its values are checked against the exact
computation at a few voxel centres when it is read, and `verify --spec` computes every D
exactly, whatever map the plan trusted.

Before, a map of the right identity whose resolution was edited to 1e300 compiled silently to
cost 5.48 (exact 2.43); one with D = 1 everywhere to 1.03, and `verify --spec` with the same
cache said ok. The maps here are the tiny one of tests/test_maps.py (36 voxels around the
paper's bench), edited as those were.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
FRAME = ROOT / "examples" / "aluminium_frame.asm"
REGION = "0.45:0.6,-0.05:0.05,0.05:0.15"
EXACT_COST = json.loads((ROOT / "tests" / "golden" / "aluminium_frame.golden.json")
                        .read_text())["objective"]["cost"]


def _rolecast(*args: str, cache: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(cache))
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


def _map(cache: Path, out: Path | None = None) -> Path:
    """The tiny Panda map, into `out` or the cache; its store's path."""
    where = ["-o", str(out)] if out is not None else []
    done = _rolecast("map", "panda", "--region", REGION, "--chunk", "2", "--workers", "1",
                     *where, cache=cache)
    assert done.returncode == 0, done.stderr
    if out is not None:
        return out
    (store,) = (cache / "maps").glob("*.zarr")
    return store


def _reach_everywhere(store: Path) -> None:
    """R = N at every voxel: D = 1 everywhere, identity untouched."""
    import zarr

    group = zarr.open_group(str(store), mode="r+")
    samples = dict(group.attrs)["rolecast_map"]["identity"]["samples"]
    group["R"][...] = np.full(group["R"].shape, samples, dtype="int16")
    group["D"][...] = np.ones(group["D"].shape, dtype="float32")


def _resolution(store: Path, value: float) -> None:
    meta = store / "zarr.json"
    data = json.loads(meta.read_text())
    data["attributes"]["rolecast_map"]["grid"]["resolution"] = value
    meta.write_text(json.dumps(data))


def _spec_naming(folder: Path, name: str) -> Path:
    spec = folder / "frame.asm"
    spec.write_text(FRAME.read_text() + f'\nsettings {{\n  map "{name}"\n}}\n')
    return spec


@pytest.mark.parametrize("edit", ["resolution 1e300", "D = 1 everywhere"])
def test_a_map_whose_values_are_not_its_own_is_refused_at_its_setting(
        tmp_path: Path, edit: str) -> None:
    store = _map(tmp_path / "cache", tmp_path / "panda.zarr")
    if edit == "D = 1 everywhere":
        _reach_everywhere(store)
    else:
        _resolution(store, 1e300)
    spec = _spec_naming(tmp_path, "panda.zarr")
    line = next(k for k, text in enumerate(spec.read_text().splitlines(), 1)
                if text.strip().startswith("map "))
    plan = tmp_path / "x.plan.json"
    done = _rolecast("compile", str(spec), "-o", str(plan), cache=tmp_path / "cache")
    assert done.returncode == 1, done.stdout + done.stderr
    assert f"frame.asm:{line}:7: error: cannot use map 'panda.zarr': it holds D " in done.stderr
    assert "where the exact computation gives" in done.stderr
    assert "Traceback" not in done.stderr and not plan.exists()


def test_an_honest_map_passes_its_check(tmp_path: Path) -> None:
    """The check is no refusal of every map: the map as built is read, and the plan says so."""
    _map(tmp_path / "cache", tmp_path / "panda.zarr")
    spec = _spec_naming(tmp_path, "panda.zarr")
    plan = tmp_path / "x.plan.json"
    done = _rolecast("compile", str(spec), "-o", str(plan), cache=tmp_path / "cache")
    assert done.returncode == 0, done.stderr
    sources = {(s["agent"], s["pose"]): s for s in json.loads(plan.read_text())["reach_sources"]}
    assert sources[("cobot", "bench")]["source"] == "map"


def test_verify_spec_computes_d_exactly_whatever_map_the_plan_trusted(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A D = 1 map in the cache: a compile does not read it (its cost is the exact one), and a
    plan built from it anyway (as a compile that read the cache did) fails `verify --spec`
    with the same cache, naming the D that is not the exact one."""
    cache = tmp_path / "cache"
    store = _map(cache)
    _reach_everywhere(store)
    compiled = tmp_path / "compiled.plan.json"
    done = _rolecast("compile", str(FRAME), "-o", str(compiled), cache=cache)
    assert done.returncode == 0, done.stderr
    assert json.loads(compiled.read_text())["objective"]["cost"] == pytest.approx(EXACT_COST,
                                                                          abs=1e-5)

    from compiler.cost.analysis import analyse
    from compiler.pipeline import solve_analysis
    from compiler.plan.build import build_plan
    from compiler.plan.read import write_plan
    from compiler.reach.map_file import read_map

    monkeypatch.setenv("ROLECAST_CACHE_DIR", str(cache))
    analysis = analyse(FRAME, workers=1, maps=[read_map(store)])
    assert analysis.reach[("cobot", "bench")].source.source == "map"
    solution = solve_analysis(analysis)
    trusted = tmp_path / "trusted.plan.json"
    write_plan(build_plan(analysis.spec, analysis.graph, analysis.costs, solution,
                          analysis.builder), trusted)
    exact_bench = analyse(FRAME, workers=1, maps=[]).reach[("cobot", "bench")].D
    assert exact_bench < 0.9, "D = 1 would be no lie at the bench"

    checked = _rolecast("verify", str(trusted), "--spec", str(FRAME), cache=cache)
    assert checked.returncode == 1, checked.stdout + checked.stderr
    said = checked.stdout + checked.stderr
    assert ("spec-reach: D of 'cobot' at pose 'bench' (panda_hand_tcp) is 1.000 in the plan, "
            f"read from map '{store}'; computed exactly it is {exact_bench:.3f}") in said, said


def test_layout_passes_over_a_cached_map_that_fails_its_check(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    store = _map(cache)
    _reach_everywhere(store)
    done = _rolecast("layout", str(FRAME), "--vary", "operator.base", "x=1.1", "--workers",
                     "1", cache=cache)
    assert done.returncode == 0, done.stderr
    assert (f"rolecast: warning: map '<cache>/maps/{store.name}' not used: it holds D 1.00 "
            "for panda_hand_tcp at its voxel centre") in done.stderr
    assert "D from 0 maps" in done.stdout
