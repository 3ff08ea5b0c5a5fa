"""The same spec, the same numbers (issue 22): a compile reads the maps its spec names and no
other, so a `rolecast map SPEC` into the cache changes nothing a later compile writes, and
`verify --spec --no-cache` of that plan finds nothing to report.

Before, a compile read every map of the cache that fitted an agent: after one `rolecast map`
the same spec compiled to 3.711 instead of 3.704. On a 4 cm grid the paper's poses lie off the
voxel centres (on a 5 cm grid they are centres, where a map's D is the exact D), so a map read
there gives other numbers than the exact computation.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FRAME = ROOT / "examples" / "aluminium_frame.asm"


def _rolecast(*args: str, cache: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROLECAST_CACHE_DIR=str(cache))
    return subprocess.run([sys.executable, "-m", "compiler.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


TIMING = re.compile(rb'\n *"wall_s": [^\n]*\n')
"""The one field of a plan that is a measurement (as tests/test_determinism.py drops it)."""


def _without_wall_time(path: Path) -> bytes:
    return TIMING.sub(b"\n", path.read_bytes())


def test_a_map_in_the_cache_does_not_change_what_compile_writes(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    before, after = tmp_path / "before.plan.json", tmp_path / "after.plan.json"
    first = _rolecast("compile", str(FRAME), "-o", str(before), cache=cache)
    assert first.returncode == 0, first.stderr
    built = _rolecast("map", str(FRAME), "--resolution", "4cm", "--chunk", "1", "--workers",
                      "1", cache=cache)
    assert built.returncode == 0, built.stderr
    assert list((cache / "maps").glob("*.zarr")), "the map did not go into the cache"
    second = _rolecast("compile", str(FRAME), "-o", str(after), cache=cache)
    assert second.returncode == 0, second.stderr
    assert _without_wall_time(after) == _without_wall_time(before)
    assert "D from reachability maps" not in second.stdout
    checked = _rolecast("verify", str(after), "--spec", str(FRAME), "--no-cache", cache=cache)
    assert checked.returncode == 0, checked.stdout + checked.stderr
