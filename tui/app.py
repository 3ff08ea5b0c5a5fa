"""The dashboard app, its one factory (`make_app`, for the CLI and the tests), and `rolecast run`.

The app owns the clock: a timer advances the Session by wall time times the speed; everything else
is rendering the Session (tui/widgets.py) and forwarding keys to it. Anything that may run the
solver (a rejection, a replan the simulated worker caused, the what-if panel) runs in a thread
worker while the dashboard shows "solving" and stays responsive.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable
from typing import Any

from textual import work
from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.screen import Screen
from textual.widgets import Footer, TabbedContent, TabPane

from compiler.base.atomic import WriteError
from compiler.base.defaults import ExitCode
from compiler.execution.events import ActionError, Event
from compiler.execution.replanning import SolverReplan
from compiler.execution.runlog import RunStart
from compiler.execution.session import Session
from tui import keys
from tui.screens import CompileScreen, Job, WhatIfScreen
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


class RunScreen(Screen[None]):
    """The dashboard. Keys that a focused Tree also uses are priority bindings."""

    BINDINGS = [
        Binding("q", "app.quit", "Quit", priority=True),
        Binding("space", "app.toggle_pause", "Pause", priority=True),
        Binding("a", "app.acknowledge", "Ack", priority=True),
        Binding("r", "app.reject", "Reject", priority=True),
        Binding("n", "app.step", "Step", priority=True),
        Binding("tab", "app.next_task(1)", "Select", priority=True),
        Binding("shift+tab", "app.next_task(-1)", "Prev task", show=False, priority=True),
        Binding("plus,equals_sign", "app.faster", "Speed", key_display="+/-", priority=True),
        Binding("minus", "app.slower", "Slower", show=False, priority=True),
        Binding("w", "app.what_if", "What-if", priority=True),
        Binding("v", "app.switch_view", "View", priority=True),
    ]
    """Quit first: the footer is cut at the terminal's edge, and at 80 columns every key must
    still show (the footer lists them in this order)."""
    HORIZONTAL_BREAKPOINTS = [(0, "-narrow"), (100, "-wide")]
    """Below 100 columns (down to 80) the panels take the narrow widths of app.tcss."""
    VERTICAL_BREAKPOINTS = [(0, "-short"), (30, "-tall")]
    """Below 30 rows (down to 24) the gestures panel gives its rows to the events."""

    def __init__(self, session: Session, notes: list[str] | None = None) -> None:
        super().__init__()
        self.session = session
        self.notes = notes if notes is not None else []
        self.logged = 0
        """events already written to the event log widget"""

    def compose(self) -> ComposeResult:
        s = self.session
        yield StatusLine(s, id="status")
        with TabbedContent(id="views"):
            with TabPane("Run", id="run"):
                with Horizontal(id="main"):
                    with Vertical(id="graph-box", classes="box"):
                        yield GraphTree(s, id="graph")
                    with Vertical(id="right"):
                        with Vertical(id="timeline-box", classes="box"):
                            yield Timeline(s, id="timeline")
                        with Vertical(id="agents-box", classes="box"):
                            yield AgentsPanel(s, id="agents")
                        with Horizontal(id="bottom"):
                            with VerticalScroll(id="cost-box", classes="box"):
                                yield CostPanel(s, id="cost")
                            with Vertical(id="side"):
                                with Vertical(id="pending-box", classes="box"):
                                    yield PendingPanel(s, id="pending")
                                with Vertical(id="log-box", classes="box"):
                                    yield EventLog(s, self.notes, id="log")
            with TabPane("Reachability", id="reach"):
                with VerticalScroll(classes="box"):
                    yield ReachChart(s, id="reach-chart")
        yield Footer(compact=True)

    def on_mount(self) -> None:
        titles = {"graph-box": "AND/OR graph (● chosen)", "timeline-box": "Timeline",
                  "agents-box": "Agents: current, next, fatigue V", "cost-box": "Cost c(w, task)",
                  "pending-box": "Gestures awaited", "log-box": "Events"}
        for box, title in titles.items():
            self.query_one(f"#{box}").border_title = title
        from tui.render import LEGEND

        self.query_one("#timeline-box").border_subtitle = LEGEND
        self.query_one(GraphTree).focus()

    def redraw(self, events: list[Event], *, speed: float, paused: bool, busy: str | None,
               selected: str | None) -> None:
        """Redraw from the Session: labels only of the tasks the events touched."""
        status = self.query_one(StatusLine)
        status.speed, status.paused, status.busy = speed, paused, busy
        status.show()
        touched: set[str] = set()
        replanned = False
        for event in events:
            touched.update(event.get("tasks") or [event.get("task") or ""])
            # a replan changes any task; a shift's next cycle sets every task pending again
            # (its event names none): both relabel every task, or cycle 1's ticks stay
            replanned |= event["type"] in ("replan", "replan_failed", "reject", "cycle")
        tree = self.query_one(GraphTree)
        if replanned:
            tree.show_tasks(None)
        elif touched:
            tree.show_tasks(touched & set(self.session.plan.task_order))
        timeline = self.query_one(Timeline)
        timeline.selected = selected
        for widget in (timeline, self.query_one(AgentsPanel), self.query_one(PendingPanel)):
            widget.show()
        if selected in touched or replanned or not events:
            self.query_one(CostPanel).show()
        fresh = self.session.events[self.logged:]
        if fresh:
            self.query_one(EventLog).add(fresh)
            self.logged = len(self.session.events)
        elif not events:
            self.query_one(EventLog).show()

    def select(self, task: str) -> None:
        """Show a task's costs and mark it on the timeline."""
        cost = self.query_one(CostPanel)
        cost.task_name = task
        cost.show()
        timeline = self.query_one(Timeline)
        timeline.selected = task
        timeline.show()


class RolecastApp(App[None]):
    """Runs one plan: from a Session ready to go, or from a job that compiles a spec first."""

    CSS_PATH = "app.tcss"
    TITLE = "rolecast"
    ENABLE_COMMAND_PALETTE = False

    def __init__(self, *, start: RunStart | None = None, job: Job | None = None,
                 target: str = "", speed: float = 1.0, paused: bool = False,
                 tick: float = 0.1) -> None:
        super().__init__()
        self.start = start
        self.job = job
        self.target = target
        self.speed = speed
        self.paused = paused
        self.tick = tick
        self.busy: str | None = None
        self.selected: str | None = None
        self.notes: list[str] = []
        self.session: Session | None = None
        self.dashboard: RunScreen | None = None
        self._live = False
        """True once the dashboard is drawn and the clock runs (keys are ignored before)."""
        self._last = time.monotonic()
        self._quit_when_idle = False
        """`q` came while the solver ran in a thread: quit once it has answered."""

    # -- starting -----------------------------------------------------------------------------

    def on_mount(self) -> None:
        if self.start is not None:
            self._begin(self.start)
        elif self.job is not None:
            self.push_screen(CompileScreen(self.target, self.job, self._begin))

    def _begin(self, start: RunStart) -> None:
        self.start = start
        self.session = start.session
        self.notes = list(start.notes)
        if isinstance(self.screen, CompileScreen):
            self.pop_screen()
        self.dashboard = RunScreen(start.session, self.notes)
        self.push_screen(self.dashboard)
        self.call_after_refresh(self._after_start)

    def _after_start(self) -> None:
        session = self._session()
        assert self.dashboard is not None
        for note in self.notes:
            self.notify(note, timeout=6, markup=False)
        order = sorted(session.allocation.tasks, key=lambda t: session.allocation.tasks[t][1])
        self._live = True
        if order:
            self.dashboard.query_one(GraphTree).select_task(order[0])
            self._select(order[0])
        self.refresh_dashboard([])
        self._last = time.monotonic()
        self.set_interval(self.tick, self._on_tick)
        gc.freeze()  # the start-up's objects stay: later collections need not walk them
        if isinstance(session.replan, SolverReplan):  # after the first frame: no GIL contest
            self.set_timer(0.5, lambda: self._prepare_solver(session.replan))

    @work(thread=True, group="prepare")
    def _prepare_solver(self, replan: SolverReplan) -> None:
        replan.prepare()

    def _session(self) -> Session:
        assert self.session is not None
        return self.session

    # -- the clock ----------------------------------------------------------------------------

    def _on_tick(self) -> None:
        now = time.monotonic()
        elapsed, self._last = now - self._last, now
        session = self.session
        if session is None or self.busy or self.paused or session.finished:
            if session is not None and not self.busy:
                self._show_clock()
            return
        if session.replan_pending is not None:
            self._mutate(lambda: session.advance_to(session.now), "replanning")
            return
        try:
            events = session.advance_to(session.now + elapsed * self.speed, until_replan=True)
        except WriteError as error:
            self.log_refused(error)
            return
        self.refresh_dashboard(events)

    def log_refused(self, error: WriteError) -> None:
        """The run log refused a write (a full disk): the run stops with the reason, as
        `--headless` does, not a traceback; what was logged before resumes with --resume."""
        self.busy = None
        self._live = False  # no `stop` event: the log takes no more
        self.exit(return_code=ExitCode.INVALID, message=f"rolecast: error: {error}")

    def _dashboard(self) -> RunScreen | None:
        """The dashboard, once drawn and until teardown (also under a modal screen)."""
        screen = self.dashboard
        if self._live and screen is not None and screen.is_attached and screen.query(StatusLine):
            return screen
        return None

    def _show_clock(self) -> None:
        screen = self._dashboard()
        if screen is not None:
            screen.query_one(StatusLine).show()

    def refresh_dashboard(self, events: list[Event]) -> None:
        """Redraw from the Session (RunScreen.redraw), and say what the events call for."""
        screen = self._dashboard()
        if screen is None or self.session is None:
            return
        screen.redraw(events, speed=self.speed, paused=self.paused, busy=self.busy,
                      selected=self.selected)
        if events:
            for event in events:
                if event["type"] in ("warn", "replan_failed"):
                    self.notify(str(event.get("message")), severity="warning", timeout=5,
                                markup=False)
                elif event["type"] == "end":
                    self.notify(f"assembly done at {event['t']:.1f} s", timeout=8)

    # -- running something that may call the solver -------------------------------------------

    def _mutate(self, action: Callable[[], Any], label: str) -> None:
        session = self._session()
        self.busy = label
        before = len(session.events)
        self.refresh_dashboard([])
        self._in_thread(action, before)

    @work(thread=True, exclusive=True, group="session")
    def _in_thread(self, action: Callable[[], Any], before: int) -> None:
        error: str | None = None
        try:
            action()
        except ActionError as problem:
            error = str(problem)
        except WriteError as refused:
            self.call_from_thread(self.log_refused, refused)
            return
        self.call_from_thread(self._mutated, before, error)

    def _mutated(self, before: int, error: str | None) -> None:
        self.busy = None
        if self._quit_when_idle:
            self.stop_session()
            self.exit()
            return
        self._last = time.monotonic()
        if error:
            self.notify(error, severity="warning", timeout=4, markup=False)
        self.refresh_dashboard(self._session().events[before:])

    # -- keys ---------------------------------------------------------------------------------

    async def action_quit(self) -> None:
        """Quit with the clock the dashboard shows logged (Session.stop), so that `--resume`
        continues from there; while the solver runs in a thread, once it has answered."""
        if self.busy:
            self._quit_when_idle = True
            self.notify(f"quitting once {self.busy} is over…", timeout=5)
            return
        self.stop_session()
        self.exit()

    def stop_session(self) -> None:
        """Log where the run stands (a no-op before the dashboard runs, and when nothing moved)."""
        session = self.session
        if session is None or not self._live or self.busy:
            return
        before = len(session.events)
        session.stop()
        self.refresh_dashboard(session.events[before:])

    def _idle_session(self) -> Session | None:
        if not self._live or self._dashboard() is None or self.screen is not self.dashboard:
            return None
        if self.busy:
            self.notify(f"{self.busy}…", timeout=2)
            return None
        return self.session

    def action_acknowledge(self) -> None:
        session = self._idle_session()
        if session is None:
            return
        before = len(session.events)
        try:
            session.acknowledge(keys.ack_target(session, self.selected))
        except ActionError as problem:
            self.notify(str(problem), severity="warning", timeout=3, markup=False)
        except WriteError as error:
            self.log_refused(error)
            return
        self.refresh_dashboard(session.events[before:])

    def action_reject(self) -> None:
        session = self._idle_session()
        if session is None:
            return
        task = keys.reject_target(session, self.selected)
        self._mutate(lambda: session.reject(task), "replanning")

    def action_toggle_pause(self) -> None:
        if not self._live:
            return
        self.paused = not self.paused
        self._last = time.monotonic()
        self.refresh_dashboard([])

    def action_step(self) -> None:
        session = self._idle_session()
        if session is None:
            return
        if session.replan_pending is not None:
            self._mutate(session.step, "replanning")
            return
        try:
            event = session.step()
        except WriteError as error:
            self.log_refused(error)
            return
        self.refresh_dashboard([event] if event else [])
        if event is None and not session.finished:
            self.notify("nothing happens until a person acts (a: acknowledge)", timeout=3)

    def action_faster(self) -> None:
        self.speed = keys.faster(self.speed)
        self.refresh_dashboard([])

    def action_slower(self) -> None:
        self.speed = keys.slower(self.speed)
        self.refresh_dashboard([])

    def action_next_task(self, direction: int) -> None:
        session = self._idle_session()
        if session is None:
            return
        task = keys.task_after(session, self.selected, direction)
        self.dashboard.query_one(GraphTree).select_task(task)  # type: ignore[union-attr]
        self._select(task)

    def action_what_if(self) -> None:
        session = self._idle_session()
        if session is None:
            return
        if session.replan is None:
            self.notify("no solver is available for a what-if", severity="warning")
            return
        was_paused, self.paused = self.paused, True
        before = len(session.events)

        def closed(adopted: bool | None) -> None:
            self.paused = was_paused
            self._last = time.monotonic()
            self.refresh_dashboard(session.events[before:])

        self.push_screen(WhatIfScreen(session, session.what_if), closed)

    def action_switch_view(self) -> None:
        if self._idle_session() is None:
            return
        tabs = self.screen.query_one(TabbedContent)
        tabs.active = "reach" if tabs.active == "run" else "run"

    def on_graph_tree_task_highlighted(self, message: GraphTree.TaskHighlighted) -> None:
        self._select(message.task)

    def _select(self, task: str) -> None:
        self.selected = task
        screen = self._dashboard()
        if screen is not None:
            screen.select(task)


def make_app(*, start: RunStart | None = None, job: Job | None = None, target: str = "",
             speed: float = 1.0, paused: bool = False, tick: float = 0.1) -> RolecastApp:
    """The one way to build the dashboard, for `rolecast run` and for the tests alike."""
    return RolecastApp(start=start, job=job, target=target, speed=speed, paused=paused,
                       tick=tick)
