"""The dashboard under Textual's Pilot: the keys a person presses, and what the screen then says."""

from __future__ import annotations

import asyncio
from pathlib import Path
from typing import Any

import pytest
from exec_fixtures import as_plan, fake_replan, frame_plan
from textual.message import Message
from textual.widgets import Input, TabbedContent

from compiler.execution.events import Status, WorkerSim
from compiler.execution.runlog import RunStart, open_run
from tui.app import RolecastApp, RunScreen, make_app
from tui.render import DONE, PENDING, RUNNING, task_label
from tui.screens import CompileScreen, WhatIfScreen
from tui.widgets import (
    AgentsPanel,
    CostPanel,
    EventLog,
    GraphTree,
    PendingPanel,
    ReachChart,
    StatusLine,
    Timeline,
)

SIZE = (100, 30)
MANUAL = WorkerSim(enabled=False, timeout=10.0)
SIM = WorkerSim(delay=1.0, miss_rate=0.0)


def start(tmp_path: Path, sim: WorkerSim = MANUAL, helper: bool = True) -> RunStart:
    plan = as_plan(frame_plan(helper=helper))
    return open_run(plan, plan_path="frame.plan.json", log_path=tmp_path / "frame.plan.log",
                    resume=False, sim=sim, seed=1, replan=fake_replan(plan))


def app_for(tmp_path: Path, sim: WorkerSim = MANUAL, **kw: Any) -> RolecastApp:
    return make_app(start=start(tmp_path, sim), paused=True, **kw)


async def live(pilot: Any, app: RolecastApp) -> None:
    """Wait until the dashboard is drawn and takes keys."""
    for _ in range(100):
        if app._live:
            return
        await pilot.pause(0.01)
    raise AssertionError("the dashboard never came up")


def text(app: RolecastApp, widget: type) -> str:
    return app.screen.query_one(widget).text.plain


def screen_lines(app: RolecastApp) -> list[str]:
    """What the terminal shows, line by line: the composited screen, borders and all."""
    strips = app.screen._compositor.render_strips()
    return ["".join(segment.text for segment in strip) for strip in strips]


async def test_the_dashboard_shows_every_panel(tmp_path: Path) -> None:
    app = app_for(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        assert isinstance(app.screen, RunScreen)
        assert "paused" in text(app, StatusLine) and "0/8 tasks done" in text(app, StatusLine)
        timeline = text(app, Timeline)
        assert timeline.splitlines()[0].startswith("cobot") and "│" in timeline
        assert "next → feed_SP" in text(app, AgentsPanel) and "V ▕" in text(app, AgentsPanel)
        assert "no gesture awaited" in text(app, PendingPanel)
        cost = text(app, CostPanel)
        assert "feed_SP" in cost and "1.360 ◀" in cost and "unreachable" in cost
        assert "cobot won by" not in cost or "only" not in cost
        tree = app.screen.query_one(GraphTree)
        assert str(tree.root.label) == "frame"


async def test_step_applies_one_event_and_relabels_the_task(tmp_path: Path) -> None:
    app = app_for(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        await pilot.press("n")
        session = app.session
        assert session is not None and len(session.events) == 1
        tree = app.screen.query_one(GraphTree)
        node = tree._task_nodes["feed_SP"][0]
        assert str(node.label).startswith(RUNNING)
        await pilot.press("n")
        assert session.status("feed_SP") is Status.AWAITING
        assert "operator: feed_SP (release from cobot)" in text(app, PendingPanel)
        assert "feed_SP waits" in text(app, EventLog)


async def test_acknowledge_ends_the_awaited_gesture(tmp_path: Path) -> None:
    app = app_for(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        await pilot.press("n", "n", "a")
        session = app.session
        assert session is not None
        assert session.events[2]["type"] == "ack" and session.events[2]["by"] == "manual"
        assert session.status("feed_CJ") is Status.RUNNING
        await pilot.press("a")  # nothing waits: a warning, no crash
        await pilot.pause()
        assert len(session.events) == 4


async def test_pause_resume_runs_the_clock_and_speed_keys(tmp_path: Path) -> None:
    app = app_for(tmp_path, SIM, speed=10.0, tick=0.05)
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        await pilot.press("minus")
        assert app.speed == 5.0
        await pilot.press("plus", "plus")
        assert app.speed == 20.0
        await pilot.press("space")
        assert not app.paused
        await pilot.pause(0.3)
        session = app.session
        assert session is not None and 1.0 < session.now < 150.0
        await pilot.press("space")
        frozen = session.now
        await pilot.pause(0.2)
        assert session.now == frozen and "paused" in text(app, StatusLine)


async def test_the_run_completes_on_screen(tmp_path: Path) -> None:
    app = app_for(tmp_path, SIM, speed=500.0, tick=0.02)
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        await pilot.press("space")
        for _ in range(100):
            await pilot.pause(0.05)
            if app.session is not None and app.session.finished:
                break
        await pilot.pause(0.1)
        assert app.session is not None and app.session.finished
        assert "assembly done" in text(app, StatusLine)
        assert all(str(n[0].label).startswith(DONE) for n in
                   app.screen.query_one(GraphTree)._task_nodes.values())


async def test_tab_and_arrows_select_a_task(tmp_path: Path) -> None:
    seen: list[str] = []

    def hook(message: Message) -> None:
        if isinstance(message, GraphTree.TaskHighlighted):
            seen.append(message.task)

    app = app_for(tmp_path)
    async with app.run_test(size=SIZE, message_hook=hook) as pilot:
        await live(pilot, app)
        assert app.selected == "feed_SP"
        await pilot.press("tab")
        assert app.selected == "feed_CJ" and "feed_CJ" in text(app, CostPanel)
        await pilot.press("shift+tab", "shift+tab")
        assert app.selected == "screw_lp"  # wraps round to the last task
        assert "only operator" not in text(app, CostPanel)
        await pilot.press("down")
        await pilot.pause()
        assert seen and seen[-1] == app.selected


async def test_the_cost_panel_explains_the_winner(tmp_path: Path) -> None:
    app = app_for(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        app.screen.query_one(GraphTree).select_task("hold_lp")
        await pilot.pause()
        cost = text(app, CostPanel)
        assert "cobot" in cost and "0.313 ◀" in cost
        assert "won by 0.141 over operator" in cost and "ΔD" in cost and "ΔV" in cost


async def test_reject_replans_in_a_thread(tmp_path: Path) -> None:
    app = app_for(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        session = app.session
        assert session is not None
        await pilot.press("n", "n", "a", "n", "a")  # SP and CJ handed over: align_cj starts
        assert session.status("align_cj") is Status.RUNNING
        app.screen.query_one(GraphTree).select_task("align_cj")
        await pilot.press("r")
        await app.workers.wait_for_complete()
        await pilot.pause()
        kinds = [e["type"] for e in session.events]
        assert "reject" in kinds and "replan" in kinds
        assert session.agent_of("align_cj") == "helper"
        assert "align_cj · helper" in str(app.screen.query_one(GraphTree)._task_nodes[
            "align_cj"][0].label)


async def test_what_if_panel_resolves_and_adopts(tmp_path: Path) -> None:
    app = app_for(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        session = app.session
        assert session is not None
        await pilot.press("w")
        assert isinstance(app.screen, WhatIfScreen)
        field = app.screen.query_one("#w-operator-effort", Input)
        field.value = "5"
        field.focus()
        await pilot.press("enter")
        await app.workers.wait_for_complete()
        await pilot.pause()
        assert app.screen.answer is not None
        await pilot.click("#adopt")
        await pilot.pause()
        assert isinstance(app.screen, RunScreen)
        assert session.events[-1]["type"] == "replan" or any(
            e["type"] == "replan" and e["reason"] == "what-if" for e in session.events)
        assert session.weights["operator"]["effort"] == 5.0
        assert app.paused  # as it was before the panel


async def test_what_if_refuses_a_bad_weight(tmp_path: Path) -> None:
    app = app_for(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        await pilot.press("w")
        field = app.screen.query_one("#w-cobot-dexterity", Input)
        field.value = "-1"
        field.focus()
        await pilot.press("enter")
        await pilot.pause()
        assert app.screen.answer is None  # type: ignore[attr-defined]
        await pilot.press("escape")
        assert isinstance(app.screen, RunScreen)


async def test_view_key_shows_the_reachability_chart(tmp_path: Path) -> None:
    app = app_for(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        await pilot.press("v")
        assert app.screen.query_one(TabbedContent).active == "reach"
        chart = text(app, ReachChart)
        assert "bench" in chart and "0.90" in chart
        await pilot.press("v")
        assert app.screen.query_one(TabbedContent).active == "run"


async def test_quit_key(tmp_path: Path) -> None:
    app = app_for(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        await pilot.press("q")
        await pilot.pause()
    assert app.return_code == 0


def _log_events(path: Path) -> list[dict[str, Any]]:
    import json

    return [json.loads(line) for line in path.read_text().splitlines()[1:]]


async def test_quit_mid_task_keeps_the_clock_and_resume_continues_there(tmp_path: Path) -> None:
    """Regression: `q` 14 s into a 30 s task left a log that resumed at 0 s (the clock between
    events was never logged). The stop event keeps what the header showed."""
    # Slow enough (4x) that a busy machine's stall between two looks at the clock cannot carry
    # the run past the end of the 30 s task (at 20x a 1 s stall did).
    app = make_app(start=start(tmp_path, SIM), paused=True, speed=4.0, tick=0.05)
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        await pilot.press("space")
        session = app.session
        assert session is not None
        for _ in range(600):
            await pilot.pause(0.05)
            if session.now > 8.0:
                break
        await pilot.press("space")  # pause, to read the header the user reads
        await pilot.pause()
        shown = text(app, StatusLine)
        now = session.now
        assert f"t = {now:7.1f} s" in shown
        assert 8.0 < now < 30.0 and session.status("feed_SP") is Status.RUNNING
        await pilot.press("q")
        await pilot.pause()
    assert app.return_code == 0
    app.start.log.close()  # type: ignore[union-attr]
    events = _log_events(tmp_path / "frame.plan.log")
    assert events[-1]["type"] == "stop" and events[-1]["t"] == pytest.approx(now)

    plan = as_plan(frame_plan(helper=True))
    again = open_run(plan, plan_path="frame.plan.json", log_path=tmp_path / "frame.plan.log",
                     resume=True, sim=SIM, seed=1, replan=fake_replan(plan))
    resumed = again.session
    assert resumed.clock == pytest.approx(now) and resumed.now == pytest.approx(now)
    assert resumed.status("feed_SP") is Status.RUNNING
    assert resumed.run_of("feed_SP").start == 0.0  # type: ignore[union-attr]
    resumed.run_to_end()
    again.log.close()

    whole = open_run(plan, plan_path="frame.plan.json", log_path=tmp_path / "whole.log",
                     resume=False, sim=SIM, seed=1, replan=fake_replan(plan))
    whole.session.run_to_end()
    whole.log.close()

    def story(events: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [{k: v for k, v in e.items() if k != "n"} for e in events if e["type"] != "stop"]

    assert story(_log_events(tmp_path / "frame.plan.log")) == story(
        _log_events(tmp_path / "whole.log"))


async def test_the_dashboard_fits_80_by_24(tmp_path: Path) -> None:
    """Regression: at 80 columns the footer was cut before `q Quit`, and the gestures and
    events panels were a few characters wide."""
    app = make_app(start=start(tmp_path, helper=False), paused=True)
    async with app.run_test(size=(80, 24)) as pilot:
        await live(pilot, app)
        await pilot.pause()
        lines = screen_lines(app)
        assert len(lines) == 24 and all(len(line) == 80 for line in lines)
        footer = lines[-1]
        for key in ("q Quit", "space Pause", "a Ack", "r Reject", "n Step", "w What-if",
                    "v View"):
            assert key in footer, footer
        shown = "\n".join(lines)
        for title in ("Timeline", "Agents", "Cost c(w, task)", "Gestures", "Events"):
            assert title in shown, title
        assert "1.360 ◀" in shown  # the cost row whole, with its mark
        assert "no gesture" in shown and "feed_SP" in shown


@pytest.mark.parametrize("size", [SIZE, (80, 24)])
async def test_the_what_if_dialog_shows_what_is_typed(tmp_path: Path,
                                                      size: tuple[int, int]) -> None:
    """Regression: Textual's focus border on the 1-line Input covered the typed value."""
    app = app_for(tmp_path)
    async with app.run_test(size=size) as pilot:
        await live(pilot, app)
        await pilot.press("w")
        await pilot.pause()
        field = app.screen.query_one("#w-cobot-complexity", Input)
        assert app.focused is field
        await pilot.press("backspace", "7", "full_stop", "5")
        await pilot.pause()
        assert field.value == "7.5"
        row = screen_lines(app)[field.region.y]
        assert "cobot" in row and "7.5" in row, row
        await pilot.press("tab", "backspace", "2")
        await pilot.pause()
        row = screen_lines(app)[field.region.y]
        assert "7.5" in row and " 2 " in row, row  # the unfocused one still reads


async def test_a_spec_compiles_in_a_thread_with_progress(tmp_path: Path) -> None:
    stages: list[tuple[str, int, int]] = []

    def job(progress: Any) -> RunStart:
        for k in range(3):
            progress("reachability", k, 3)
            stages.append(("reachability", k, 3))
        return start(tmp_path)

    app = make_app(job=job, target="frame.asm", paused=True)
    async with app.run_test(size=SIZE) as pilot:
        await app.workers.wait_for_complete()
        await live(pilot, app)
        await pilot.pause()
        assert isinstance(app.screen, RunScreen) and len(stages) == 3


async def test_a_failed_compile_exits_with_its_message(tmp_path: Path) -> None:
    def job(progress: Any) -> RunStart:
        raise ValueError("frame.asm:3:1: error: unknown pose 'bnch'")

    app = make_app(job=job, target="frame.asm")
    async with app.run_test(size=SIZE) as pilot:
        assert isinstance(app.screen, CompileScreen) or app.return_code == 1
        await app.workers.wait_for_complete()
        await pilot.pause()
    assert app.return_code == 1


def test_status_is_never_colour_alone(tmp_path: Path) -> None:
    session = start(tmp_path).session
    labels = {task_label(session, t).plain[0] for t in session.allocation.tasks}
    assert labels == {PENDING}
    session.step()
    assert task_label(session, "feed_SP").plain.startswith(RUNNING)


@pytest.mark.parametrize("press", [[], ["n", "n", "n"]])
def test_snapshot_main_screen(tmp_path: Path, snap_compare: Any, press: list[str]) -> None:
    app = app_for(tmp_path)
    assert snap_compare(app, press=press, terminal_size=SIZE)


async def open_what_if_with_a_steady_cursor(pilot: Any) -> None:
    """Open the what-if form and stop its cursor blinking, so the picture does not depend on time.

    An Input's cursor toggles every 0.5 s; on a loaded machine the screenshot came a blink late
    and showed no cursor. With the blink off before the field takes focus again, the cursor is
    drawn steadily, as it is at the first instant.
    """
    await live(pilot, pilot.app)
    await pilot.press("w")
    for _ in range(100):
        if isinstance(pilot.app.screen, WhatIfScreen) and pilot.app.screen.focused is not None:
            break
        await pilot.pause(0.01)
    screen = pilot.app.screen
    assert isinstance(screen, WhatIfScreen), "the what-if form never opened"
    focused = screen.focused
    for field in screen.query(Input):
        field.cursor_blink = False
        field.select_on_focus = False  # focus given back is not a person selecting the text
    screen.set_focus(None)
    screen.set_focus(focused)
    await pilot.pause()


async def open_what_if_and_wait_a_blink(pilot: Any) -> None:
    await open_what_if_with_a_steady_cursor(pilot)
    await asyncio.sleep(0.6)


@pytest.mark.parametrize("before", [open_what_if_with_a_steady_cursor,
                                    open_what_if_and_wait_a_blink],
                         ids=["at_once", "a_blink_later"])
def test_snapshot_what_if(tmp_path: Path, snap_compare: Any, before: Any) -> None:
    # both draw the one picture: the form does not change while a person reads it
    assert snap_compare(app_for(tmp_path), run_before=before, terminal_size=SIZE)


def test_snapshot_reachability(tmp_path: Path, snap_compare: Any) -> None:
    assert snap_compare(app_for(tmp_path), press=["v"], terminal_size=SIZE)


# -- rolecast run: the ways it refuses, before any terminal is needed -------------------------


def test_run_command_refusals(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from exec_fixtures import write

    from tui.run import run_command

    assert run_command(str(tmp_path / "missing.plan.json")) == 2
    assert "no such file" in capsys.readouterr().err
    plan = write(frame_plan(), tmp_path / "frame.plan.json")
    log = tmp_path / "frame.plan.log"
    log.write_text("precious\n")
    assert run_command(str(plan)) == 1
    assert "--resume" in capsys.readouterr().err and log.read_text() == "precious\n"
    assert run_command(str(plan), resume=True) == 1
    assert "not a rolecast run log" in capsys.readouterr().err
    assert run_command(str(plan), resume=True, log=str(tmp_path / "none.log")) == 1
    assert "no run log to resume" in capsys.readouterr().err
    bad = tmp_path / "bad.plan.json"
    bad.write_text('{"format": "rolecast-plan", "version": 1, "tasks": 3}')
    assert run_command(str(bad)) == 1
    assert "corrupt rolecast plan" in capsys.readouterr().err


def test_run_command_will_not_resume_a_changed_spec(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    import shutil

    from exec_fixtures import write

    from tui.run import run_command

    root = Path(__file__).resolve().parent.parent
    spec = tmp_path / "aluminium_frame.asm"
    shutil.copy(root / "examples" / "aluminium_frame.asm", spec)
    write(frame_plan(), tmp_path / "aluminium_frame.plan.json")  # its spec hash is not this one
    (tmp_path / "aluminium_frame.plan.log").write_text("x\n")
    assert run_command(str(spec), resume=True) == 1
    assert "changed since" in capsys.readouterr().err


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full (a disk that is full)")
async def test_a_run_log_that_refuses_a_write_ends_the_run_with_the_reason(
        tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    """A full disk mid-run: the dashboard stops with `rolecast: error: cannot write ...` (exit 1)
    and what was logged before stays whole, not a traceback out of a key handler (review)."""
    app = app_for(tmp_path)
    assert app.start is not None
    async with app.run_test(size=SIZE) as pilot:
        await live(pilot, app)
        await pilot.press("n")
        await pilot.pause()
        logged = (tmp_path / "frame.plan.log").read_bytes()
        app.start.log._file.close()
        app.start.log._file = open("/dev/full", "ab")  # noqa: SIM115 - the disk fills here
        await pilot.press("n")
        await pilot.pause()
    assert app.return_code == 1
    assert (tmp_path / "frame.plan.log").read_bytes() == logged
    captured = capfd.readouterr()  # Textual prints the exit message on the terminal
    said = " ".join((captured.out + captured.err).split())
    assert "rolecast: error: cannot write" in said and "no space left on device" in said, said
