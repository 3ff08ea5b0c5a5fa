"""The dashboard of a shift (`rolecast run --shift N`): it runs the cycles one after the other,
says which cycle it is in, and its fatigue gauge carries on across them."""

from __future__ import annotations

from pathlib import Path

from exec_fixtures import as_plan, frame_plan

from compiler.execution.events import WorkerSim
from compiler.execution.runlog import open_run
from tui.app import make_app
from tui.widgets import AgentsPanel, StatusLine

SIZE = (100, 30)
SIM = WorkerSim(delay=1.0, miss_rate=0.0)


async def test_a_shift_of_two_cycles_runs_to_its_end_on_screen(tmp_path: Path) -> None:
    plan = as_plan(frame_plan())
    start = open_run(plan, plan_path="frame.plan.json", log_path=tmp_path / "frame.plan.log",
                     resume=False, sim=SIM, seed=1, replan=None, cycles=2)
    app = make_app(start=start, paused=True, speed=100.0, tick=0.02)
    async with app.run_test(size=SIZE) as pilot:
        for _ in range(100):
            if app._live:
                break
            await pilot.pause(0.01)
        assert "cycle 1/2" in app.screen.query_one(StatusLine).text.plain
        await pilot.press("space")
        seen_second = False
        for _ in range(1000):
            await pilot.pause(0.02)
            session = app.session
            assert session is not None
            if session.cycle == 2 and not session.finished:
                seen_second = seen_second or (
                    "cycle 2/2" in app.screen.query_one(StatusLine).text.plain)
            if session.finished:
                break
        await pilot.pause(0.1)
        session = app.session
        assert session is not None and session.finished and session.cycle == 2
        assert seen_second, "the status line said which cycle was under way"
        status = app.screen.query_one(StatusLine).text.plain
        assert "assembly done" in status and "cycle 2/2" in status
        # the gauge reads the shift: the cobot starts cycle 2 as tired as cycle 1 left it
        second = session.cycle_starts[1]
        assert session.fatigue("cobot", second) > 0.05
        assert "cobot" in app.screen.query_one(AgentsPanel).text.plain
    start.log.close()
