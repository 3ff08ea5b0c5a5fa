"""The README's first command where there is no terminal (CI, an IDE's run pane, `make demo
</dev/null`): it compiled the example and then failed with exit 2, since the dashboard needs a
terminal (issue 22). Now it says so and runs the plan headless to its end."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAKE = shutil.which("make")


@pytest.mark.skipif(MAKE is None or not (ROOT / ".venv" / ".installed-stamp").exists(),
                    reason="make demo runs in the environment `make setup` made (.venv)")
def test_make_demo_without_a_terminal_runs_the_plan_headless(tmp_path: Path) -> None:
    spec = tmp_path / "aluminium_frame.asm"
    shutil.copy(ROOT / "examples" / "aluminium_frame.asm", spec)
    plan = tmp_path / "aluminium_frame.plan.json"
    assert MAKE is not None
    done = subprocess.run(
        [MAKE, "--no-print-directory", "-C", str(ROOT), "demo", f"EXAMPLE={spec}",
         f"PLAN={plan}"],
        stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=600,
        env=dict(os.environ, ROLECAST_CACHE_DIR=str(tmp_path / "cache")))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "no terminal for the dashboard: running the plan headless" in done.stdout
    assert '"type":"end"' in done.stdout
    assert "8/8 tasks" in done.stdout + done.stderr
    assert plan.exists() and plan.with_suffix(".log").exists()
