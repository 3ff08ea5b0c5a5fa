"""Everything a spec, a URDF or a plan carries is text in the view, in a real browser.

viser's panels render markdown and raw HTML unsanitised; before the panels were escaped, an
`<iframe srcdoc>` in a task name, a spec's file name or a URDF's joint name (a torque limit's
reason names it) ran script with the page's origin, and a markdown link or image went out to
the network. Here each route carries a payload that would set `window.__rolecast_pwned`, add
an element, link or load from `evil.example`; a headless Chromium renders the view (the task
panel with every agent's terms and reasons, the notes folder) and none of it may happen, while
the payload's text is on the page as typed.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from pictures_helpers import ROOT, compiled, env, free_port, needs_browser

from compiler.pictures.browser import Browser

ROUTE_IMG = '<img src=x onerror="window.__rolecast_pwned=1">'
ROUTE_FRAME = '<iframe srcdoc="<script>parent.__rolecast_pwned=2</script>"></iframe>'
ROUTE_LINK = '<a href="https://evil.example/">hold</a>'
ROUTE_STYLE = '<span style="font-family:evilfont" class="evil">op</span>'
ROUTE_MARKDOWN = ("[click](javascript:parent.__rolecast_pwned=3) ![x](http://evil.example/x.png)"
                  " https://evil.example/bare www.evil.example mail@evil.example")
NO_SLASH = '<iframe srcdoc="<img src=x onerror=parent.__rolecast_pwned=9>">'
"""A file name cannot hold a slash: this one needs none."""

HARM = ("JSON.stringify({pwned: window.__rolecast_pwned === undefined ? null : "
        "window.__rolecast_pwned, frames: document.querySelectorAll('iframe').length, "
        "planted: document.querySelectorAll('img[src=\"x\"], img[src*=\"evil\"], "
        "a[href*=\"evil\"], a[href^=\"javascript\"], .evil, [style*=\"evilfont\"]').length})")


def _serve(args: list[str], cwd: Path) -> Iterator[int]:
    port = free_port()
    process = subprocess.Popen([sys.executable, "-m", "compiler.cli", "view", *args,
                                "--no-browser", "--port", str(port)], cwd=cwd, env=env(),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = process.stdout.readline() if process.stdout else ""
        assert f"http://127.0.0.1:{port}" in line, (line, process.stderr and
                                                    process.stderr.read())
        yield port
    finally:
        process.kill()
        process.wait()


def _look(port: int, ready: str) -> tuple[dict[str, object], str, list[str], list[str]]:
    """(what the payloads did, the page's whole text, console errors, requests outside)."""
    with Browser(width=1280, height=800) as browser:
        shown = browser.load(f"http://127.0.0.1:{port}/", settle=3.0, ready=(
            f"document.querySelector('canvas') !== null && "
            f"document.body.textContent.includes({json.dumps(ready)})"))
        harm = json.loads(browser.evaluate(HARM))
        text = browser.evaluate("document.body.textContent")
    return harm, text, shown.errors, shown.outside()


@pytest.fixture(scope="module")
def hostile_plan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The paper's plan with its names and notes replaced by payloads, consistently: it still
    verifies, as a plan that travelled by mail would."""
    text = compiled("aluminium_frame").read_text()
    for name, payload in (("align_lp", ROUTE_LINK), ("operator", ROUTE_STYLE),
                          ("bench", ROUTE_IMG), ("frame", ROUTE_FRAME)):
        text = text.replace(json.dumps(name), json.dumps(payload))
    data = json.loads(text)
    data["solver"]["notes"] = [ROUTE_MARKDOWN]
    task = next(t for t in data["tasks"] if t["name"] == ROUTE_LINK)
    assert task["costs"]["cobot"]["total"] is None  # the cobot cannot align: a reason
    task["costs"]["cobot"]["reason"] += f" at {ROUTE_FRAME}"
    path = tmp_path_factory.mktemp("hostile") / "hostile.plan.json"
    path.write_text(json.dumps(data))
    from compiler.plan import read_plan
    from compiler.plan.verify import verify_plan

    assert verify_plan(read_plan(path)) == []
    return path


@needs_browser
def test_names_notes_and_reasons_of_a_plan_are_text(hostile_plan: Path) -> None:
    for port in _serve([str(hostile_plan), "--task", ROUTE_LINK], ROOT):
        harm, text, errors, outside = _look(port, "assigned to")
    assert harm == {"pwned": None, "frames": 0, "planted": 0}
    assert errors == [] and outside == []
    for payload in (ROUTE_LINK, ROUTE_STYLE, ROUTE_IMG, ROUTE_FRAME, ROUTE_MARKDOWN):
        assert payload in text, payload  # shown as typed, in the panel or the notes


ARM_SPEC = """import "worker"
robot arm {
  urdf "arm.urdf"
  tcp panda_hand_tcp
  skills all
  capacity 100
}
pose a = (0.4, 0, 0.1)
pose b = (0.5, 0.1, 0.1)
part P "p" { mass 100 g }
part Q "q" { mass 100 g }
agent cobot : arm { base (0, 0, 0) }
agent op : worker { base (1.1, 0, -0.75) yaw 180 deg }
assembly x {
  feed P: pickup P at a, place P at b
  feed Q: pickup Q at a, place Q at b
  join P, Q -> x { task t: drill at b force 20 N for 10 s }
}
"""


@needs_browser
def test_a_spec_file_name_and_a_urdf_joint_name_are_text(tmp_path: Path) -> None:
    """The two routes from files a user is sent: the spec's own file name (the panel's first
    line), and a joint name of its URDF, which the torque limit's reason names (the Panda's
    joints, renamed, with effort limits of 1 Nm that a 20 N drill exceeds)."""
    import re

    urdf = (ROOT / "robots" / "panda.urdf").read_text()
    for joint in sorted(set(re.findall(r'joint name="(panda_joint\d)"', urdf))):
        urdf = urdf.replace(f'"{joint}"', '"&lt;img src=x onerror=&quot;window.'
                            f'__rolecast_pwned=4&quot;&gt;{joint}"')
    (tmp_path / "arm.urdf").write_text(re.sub(r'effort="[0-9.]+"', 'effort="1"', urdf))
    spec = tmp_path / f"{NO_SLASH}.asm"
    spec.write_text(ARM_SPEC)
    for port in _serve([spec.name, "--task", "t"], tmp_path):
        harm, text, errors, outside = _look(port, "over its effort limit")
    assert harm == {"pwned": None, "frames": 0, "planted": 0}
    assert errors == [] and outside == []
    assert f"{NO_SLASH}.asm" in text
    assert re.search(r'at <img src=x onerror="window.__rolecast_pwned=4">panda_joint\d, over '
                     "its effort limit of 1 Nm", text)
