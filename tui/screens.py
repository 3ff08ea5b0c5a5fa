"""The screens around the dashboard: compiling a spec, and the what-if panel.

Both do their heavy work (the pipeline, CP-SAT) in thread workers and only show its progress, so
the terminal stays responsive; the solver releases the GIL while it searches.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import Any

from rich.text import Text
from textual import on, work
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Grid, Horizontal, Vertical
from textual.screen import ModalScreen, Screen
from textual.widgets import Button, Footer, Input, Label, ProgressBar, Static

from compiler.base.progress import Progress
from compiler.cost.terms import TERMS as COST_TERMS_TABLE
from compiler.execution.allocation import Allocation
from compiler.execution.runlog import RunStart
from compiler.execution.session import Session

TERMS: tuple[str, ...] = tuple(term.name for term in COST_TERMS_TABLE)
Job = Callable[[Progress], RunStart]
"""Compile a spec and open its run (in a thread worker); raises a user-facing error."""


class CompileScreen(Screen[None]):
    """Shown while a spec compiles: the stage, and a bar of its progress."""

    DEFAULT_CSS = """
    CompileScreen { align: center middle; }
    CompileScreen > Vertical { width: 70; height: auto; border: round $accent; padding: 1 2; }
    CompileScreen ProgressBar { margin: 1 0; }
    """

    def __init__(self, target: str, job: Job, begin: Callable[[RunStart], None]) -> None:
        super().__init__()
        self.target = target
        self.job = job
        self.begin = begin
        """What the app does with the run once the spec is compiled and the run opened."""

    def on_mount(self) -> None:
        self._compile()

    @work(thread=True, exclusive=True, group="compile")
    def _compile(self) -> None:
        def progress(stage: str, done: int, total: int) -> None:
            self.app.call_from_thread(self.progress, stage, done, total)

        try:
            start = self.job(progress)
        except Exception as error:  # a user-facing error from the compiler or the log
            message = str(error)
            if ": error: " not in message.split("\n")[0]:
                message = f"rolecast: error: {message}"
            self.app.call_from_thread(self.app.exit, None, 1, message)
            return
        self.app.call_from_thread(self.begin, start)

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Label(Text(f"compiling {self.target}"))
            yield ProgressBar(total=None, show_eta=False, id="compile-bar")
            yield Label("starting…", id="compile-stage")
        yield Footer()

    def progress(self, stage: str, done: int, total: int) -> None:
        bar = self.query_one("#compile-bar", ProgressBar)
        bar.update(total=max(total, 1), progress=done)
        self.query_one("#compile-stage", Label).update(Text(f"{stage}: {done}/{total}"))


class WhatIfScreen(ModalScreen[bool]):
    """Other betas for eq. (7): re-cost the plan's own T, D, V and re-solve what is left.

    Nothing changes until `Adopt`: the answer is shown beside the plan in force, and adopting it
    is one logged replan event (so a replay shows the same run).
    """

    DEFAULT_CSS = """
    WhatIfScreen { align: center middle; }
    WhatIfScreen > Vertical { width: 90; max-width: 100%; height: auto; max-height: 100%;
                              border: round $accent; padding: 0 1; }
    WhatIfScreen Grid { grid-size: 4; grid-columns: 14 1fr 1fr 1fr; grid-gutter: 0 1;
                        height: auto; grid-rows: 1; }
    WhatIfScreen Input { padding: 0 1; background: $boost; }
    WhatIfScreen Input:focus { background: $accent 35%; text-style: bold; }
    WhatIfScreen #whatif-result { height: auto; max-height: 10; margin: 1 0 0 0; }
    WhatIfScreen Horizontal { height: auto; }
    WhatIfScreen Button { margin: 0 1 0 0; }
    """
    BINDINGS = [
        Binding("escape", "cancel", "Cancel"),
        Binding("ctrl+s", "solve", "Solve"),
    ]

    def __init__(self, session: Session, solve: Callable[[dict[str, dict[str, float]]],
                                                           Allocation | None]) -> None:
        super().__init__()
        self.session = session
        self.solve = solve
        self.answer: Allocation | None = None
        self.weights: dict[str, dict[str, float]] = {}

    def compose(self) -> ComposeResult:
        with Vertical():
            yield Label(Text("What if: other weights β (eq. 7) for an agent", style="bold"))
            with Grid():
                yield Label("agent")
                for term in TERMS:
                    yield Label(Text(term))
                for k, (agent, betas) in enumerate(self.session.weights.items()):
                    yield Label(Text(agent))
                    for term in TERMS:
                        # compact: one line, no border. A 1-line Input keeps Textual's tall
                        # focus border otherwise, which covers the very line it types on.
                        yield Input(f"{betas[term]:g}", type="number", compact=True,
                                    id=_field_id(k, agent, term))
            yield Static(Text("enter or Solve re-solves the rest of the run with these weights",
                              style="dim"), id="whatif-result")
            with Horizontal():
                yield Button("Solve", id="solve", variant="primary")
                yield Button("Adopt", id="adopt", disabled=True)
                yield Button("Cancel", id="cancel")
        yield Footer()

    def _read(self) -> dict[str, dict[str, float]] | None:
        out: dict[str, dict[str, float]] = {}
        for k, agent in enumerate(self.session.weights):
            row = {}
            for term in TERMS:
                raw = self.query_one(f"#{_field_id(k, agent, term)}", Input).value
                try:
                    value = float(raw)
                except ValueError:
                    self._say(f"⚠ {agent} {term}: '{raw}' is not a number")
                    return None
                if value < 0 or math.isnan(value) or math.isinf(value):
                    self._say(f"⚠ {agent} {term}: a weight is a number ≥ 0")
                    return None
                row[term] = value
            out[agent] = row
        return out

    def _say(self, message: str | Text) -> None:
        # a name from the plan is text, never Rich markup ([link=...] made a live link)
        self.query_one("#whatif-result", Static).update(
            Text(message) if isinstance(message, str) else message)

    @on(Input.Submitted)
    @on(Button.Pressed, "#solve")
    def action_solve(self) -> None:
        weights = self._read()
        if weights is None:
            return
        self.weights = weights
        self.answer = None
        self.query_one("#adopt", Button).disabled = True
        self._say("↻ solving…")
        self._solve_in_thread(weights)

    @work(thread=True, exclusive=True, group="whatif")
    def _solve_in_thread(self, weights: dict[str, dict[str, float]]) -> None:
        try:
            answer = self.solve(weights)
        except Exception as error:  # the solver's word, shown rather than crashing the run
            self.app.call_from_thread(self._say, f"⚠ {error}")
            return
        self.app.call_from_thread(self._show, weights, answer)

    def _show(self, weights: dict[str, dict[str, float]], answer: Allocation | None) -> None:
        if answer is None:
            self._say("⚠ no plan for the rest of the run with these weights")
            return
        self.answer = answer
        self._say(describe(self.session, weights, answer))
        self.query_one("#adopt", Button).disabled = False

    @on(Button.Pressed, "#adopt")
    def adopt(self) -> None:
        if self.answer is not None:
            self.session.adopt(self.answer, self.weights)
            self.dismiss(True)

    @on(Button.Pressed, "#cancel")
    def action_cancel(self) -> None:
        self.dismiss(False)


def _field_id(index: int, agent: str, term: str) -> str:
    """The weight field's widget id: `w-AGENT-TERM` for a name that can be one, else by the
    agent's place (a plan's names are any text, and a widget id is not)."""
    name = agent if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", agent) else f"-{index}"
    return f"w-{name}-{term}"


def describe(session: Session, weights: dict[str, dict[str, float]], answer: Allocation) -> Text:
    """The answer beside the plan in force, both costed with the new weights."""
    merged = {**session.weights, **weights}
    costs = session.plan.reweighted_costs(merged)
    now_cost = _cost(costs, session.allocation.tasks)
    text = Text()
    text.append(f"re-solved: cost {_fmt(answer.cost)}, makespan {_fmt(answer.makespan)} s\n")
    text.append(f"the plan in force, with these weights: cost {_fmt(now_cost)}, makespan "
                f"{_fmt(session.allocation.makespan)} s\n")
    moved = [f"{t} {session.agent_of(t) or '—'} → {a}" for t, (a, _, _) in answer.tasks.items()
             if session.agent_of(t) != a]
    dropped = [t for t in session.allocation.tasks if t not in answer.tasks]
    if moved:
        text.append("moves: " + ", ".join(moved) + "\n")
    if dropped:
        text.append("drops: " + ", ".join(dropped) + "\n")
    if not moved and not dropped:
        text.append("the same allocation: nothing would move\n")
    text.append("Adopt runs it from now on; Cancel keeps the plan", style="dim")
    return text


def _cost(costs: dict[str, dict[str, float | None]], tasks: Any) -> float | None:
    total = 0.0
    for task, (agent, _, _) in tasks.items():
        value = costs[task][agent]
        if value is None:
            return None
        total += value
    return total


def _fmt(value: float | None) -> str:
    return "∞" if value is None else f"{value:.3f}"
