"""Names from a plan are text in the dashboard (issue 25): Textual reads Rich markup in a plain
string, so an agent named `[link=...]op[/link]` became a live terminal hyperlink in the what-if
screen (and a name that is no widget id crashed it)."""

from __future__ import annotations

import json
from pathlib import Path

from exec_fixtures import as_plan, fake_replan, frame_plan
from textual.widgets import Label

from compiler.execution.events import WorkerSim
from compiler.execution.runlog import open_run
from tui.app import make_app
from tui.screens import WhatIfScreen

NAME = '[link="https://evil.example/"]op[/link]'


async def test_a_name_with_markup_is_shown_as_typed(tmp_path: Path) -> None:
    data = json.loads(json.dumps(frame_plan(helper=True)).replace('"operator"', json.dumps(NAME)))
    plan = as_plan(data)
    start = open_run(plan, plan_path="frame.plan.json", log_path=tmp_path / "frame.plan.log",
                     resume=False, sim=WorkerSim(enabled=False, timeout=10.0), seed=1,
                     replan=fake_replan(plan))
    app = make_app(start=start, paused=True)
    async with app.run_test(size=(120, 40)) as pilot:
        for _ in range(100):
            if app._live:
                break
            await pilot.pause(0.01)
        await pilot.press("w")
        assert isinstance(app.screen, WhatIfScreen)
        labels = [label.render() for label in app.screen.query(Label)]
        shown = [getattr(r, "plain", str(r)) for r in labels]
        assert NAME in shown, shown
        for rendered in labels:
            for span in getattr(rendered, "spans", []):
                assert "link" not in str(span.style), span


def test_every_event_of_a_shift_reads_as_words() -> None:
    """The event log panel reads each event as the typed event of the stream's contract
    (compiler.execution.stream) and says it in words: a shift's `cycle` once showed as a bare
    word, and the line was built from a dict with three type: ignore."""
    from compiler.execution.session import Session
    from tui.render import event_line

    plan = as_plan(frame_plan())
    session = Session(plan, sim=WorkerSim(miss_rate=0.5, timeout=1.0), seed=3, cycles=2)
    session.run_to_end()
    kinds = {str(e["type"]) for e in session.events}
    assert {"start", "await", "ack", "warn", "cycle", "end"} <= kinds
    for event in session.events:
        line = event_line(event)
        assert line.split(maxsplit=1)[1] != event["type"], line
        assert "cannot read" not in line, line
    cycle = next(e for e in session.events if e["type"] == "cycle")
    assert "cycle 2 begins" in event_line(cycle)
    assert "cannot read" in event_line({"type": "bogus", "t": 1.0, "n": 0})
