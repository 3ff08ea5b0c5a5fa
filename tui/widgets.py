"""The dashboard's widgets, each self-contained: its own DEFAULT_CSS, messages and refresh.

Every widget renders a Session and nothing else; none changes it. The app calls `show()` after
events or a clock tick, and the widget redraws from the Session's state (the text comes from
tui/render.py, so the widgets hold no logic of their own beyond layout).
"""

from __future__ import annotations

from rich.text import Text
from textual.message import Message
from textual.widget import Widget
from textual.widgets import Tree
from textual.widgets.tree import TreeNode

from compiler.execution.events import Event
from compiler.execution.session import Session
from tui import render


class GraphTree(Tree[str]):
    """The AND/OR graph: goal at the root, alternatives (● chosen, ○ not) under each node, and
    under a hyperarc its tasks with their state and agent, then its children."""

    DEFAULT_CSS = """
    GraphTree { min-width: 24; }
    """

    class TaskHighlighted(Message):
        """The cursor is on a task: the cost panel follows it."""

        def __init__(self, task: str) -> None:
            self.task = task
            super().__init__()

    def __init__(self, session: Session, **kwargs: object) -> None:
        goal = session.plan.goal
        super().__init__(goal, data=f"node:{goal}", **kwargs)  # type: ignore[arg-type]
        self.session = session
        self.show_root = True
        self.guide_depth = 2
        self._task_nodes: dict[str, list[TreeNode[str]]] = {}
        self._arc_nodes: dict[str, list[TreeNode[str]]] = {}
        self._populate()

    def _populate(self) -> None:
        plan = self.session.plan
        self.root.expand()

        def add_arc(parent: TreeNode[str], arc: str, makes: str | None) -> None:
            info = plan.hyperarc(arc)
            chosen = arc in self.session.allocation.chosen
            branch = parent.add(self._arc_label(arc, makes), data=f"arc:{arc}", expand=chosen)
            self._arc_nodes.setdefault(arc, []).append(branch)
            for task in info.tasks:
                leaf = branch.add_leaf(render.task_label(self.session, task), data=f"task:{task}")
                self._task_nodes.setdefault(task, []).append(leaf)
            for child in info.from_:
                add_node(branch, child, expand=chosen)

        def add_node(parent: TreeNode[str], node: str, expand: bool) -> None:
            arcs = plan.alternatives(node)
            if not arcs:
                parent.add_leaf(Text(f"{node} (in place)", style="dim"), data=f"node:{node}")
            elif len(arcs) == 1:  # no choice here: one line for the node and its hyperarc
                add_arc(parent, arcs[0], node)
            else:
                branch = parent.add(Text(f"{node} ({len(arcs)} alternatives)"),
                                    data=f"node:{node}", expand=expand)
                for arc in arcs:
                    add_arc(branch, arc, None)

        goal_arcs = plan.alternatives(plan.goal)
        for arc in goal_arcs:
            add_arc(self.root, arc, None)

    def _arc_label(self, arc: str, makes: str | None = None) -> Text:
        chosen = arc in self.session.allocation.chosen
        mark = render.CHOSEN if chosen else render.NOT_CHOSEN
        text = Text(f"{mark} {arc}", style="bold" if chosen else "dim")
        if makes is not None and not arc.endswith(makes):
            text.append(f" → {makes}")
        if not chosen:
            text.append(" (not chosen)")
        return text

    def show_tasks(self, tasks: set[str] | None = None) -> None:
        """Relabel the given tasks (all when None) and the hyperarcs' marks."""
        for task in tasks if tasks is not None else self._task_nodes:
            for node in self._task_nodes.get(task, ()):
                node.set_label(render.task_label(self.session, task))
        if tasks is None:
            for arc, nodes in self._arc_nodes.items():
                makes = self.session.plan.hyperarc(arc).makes
                for node in nodes:
                    single = len(self.session.plan.alternatives(makes)) == 1
                    node.set_label(self._arc_label(arc, makes if single else None))
                    if arc in self.session.allocation.chosen:
                        node.expand()

    def select_task(self, task: str) -> None:
        nodes = self._task_nodes.get(task)
        if not nodes:
            return
        node = nodes[0]
        ancestor = node.parent
        while ancestor is not None:
            ancestor.expand()
            ancestor = ancestor.parent
        self.move_cursor(node)

    def on_tree_node_highlighted(self, event: Tree.NodeHighlighted[str]) -> None:
        data = event.node.data or ""
        if data.startswith("task:"):
            self.post_message(self.TaskHighlighted(data[5:]))


class _SessionStatic(Widget):
    """A widget drawn from the Session by one function of tui.render.

    It repaints only when its text changed, and asks for a new layout only when its number of
    lines changed: a layout pass costs tens of milliseconds, a repaint of one widget almost
    nothing, and the clock redraws some widget twenty times a second.
    """

    DEFAULT_CSS = """
    _SessionStatic { height: auto; text-wrap: nowrap; text-overflow: ellipsis; }
    """

    def __init__(self, session: Session, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.session = session
        self.text = Text()
        """What it shows now (the tests read it)."""

    wraps = False
    """True for a widget whose lines may wrap (its height then follows its width too)."""

    def render(self) -> Text:
        return self.text

    def on_mount(self) -> None:
        self.show()

    def on_resize(self) -> None:
        self.show()

    def show(self) -> None:
        text = self.draw()  # never wrapped (DEFAULT_CSS): a line of text is a line of screen
        if text.plain == self.text.plain and text.spans == self.text.spans:
            return
        relayout = self.wraps or text.plain.count("\n") != self.text.plain.count("\n")
        self.text = text
        self.refresh(layout=relayout)

    def draw(self) -> Text:
        raise NotImplementedError


class Timeline(_SessionStatic):
    """A bar per agent from 0 to the projected end, the clock at `│`, the selection reversed."""

    DEFAULT_CSS = """
    Timeline { height: auto; }
    """
    selected: str | None = None

    def draw(self) -> Text:
        width = self.content_region.width or 70
        return render.timeline(self.session, width, self.selected)


class AgentsPanel(_SessionStatic):
    """Per agent: current and next task, fatigue gauge and its curve so far."""

    DEFAULT_CSS = """
    AgentsPanel { height: auto; }
    """

    def draw(self) -> Text:
        width = self.content_region.width or 70
        text = Text()
        for k, agent in enumerate(a.name for a in self.session.plan.agents):
            if k:
                text.append("\n")
            text.append(render.agent_lines(self.session, agent, width))
        return text


class PendingPanel(_SessionStatic):
    """The gestures the session waits for, oldest first (what `a` acknowledges)."""

    DEFAULT_CSS = """
    PendingPanel { height: 3; }
    """

    def draw(self) -> Text:
        return render.pending_lines(self.session, rows=3)


class CostPanel(_SessionStatic):
    """The selected task's cost for every agent (T, D, V, total, why infinite) and why it went
    to its agent rather than the runner-up."""

    DEFAULT_CSS = """
    CostPanel { height: auto; text-wrap: wrap; }
    """
    task_name: str | None = None
    wraps = True

    def draw(self) -> Text:
        if self.task_name is None:
            return Text("select a task (↑ ↓ or tab) to see its costs", style="dim")
        return render.cost_table(self.session, self.task_name)


class StatusLine(_SessionStatic):
    """Clock, speed, pause, progress and the run's outcome, in words and symbols."""

    DEFAULT_CSS = """
    StatusLine { height: 1; padding: 0 1; }
    """
    speed: float = 1.0
    paused: bool = False
    busy: str | None = None

    def draw(self) -> Text:
        session = self.session
        done, total = session.done_count()
        text = Text(f"{session.name}  ", style="bold")
        text.append(f"t = {session.now:7.1f} s  ")
        if session.finished:
            text.append(f"{render.DONE} assembly done at {session.clock:.1f} s — q quits",
                        style="bold")
        elif self.busy:
            text.append(f"↻ {self.busy}")
        elif self.paused:
            text.append("⏸ paused (space resumes)")
        else:
            text.append(f"▶ ×{self.speed:g}")
        text.append(f"   {done}/{total} tasks done")
        if session.cycles > 1:
            text.append(f"   cycle {session.cycle}/{session.cycles}")
        warnings = sum(1 for *_, w in session.pending_acks() if w)
        if warnings:
            text.append(f"   {render.WARNING} {warnings} gesture{'s' if warnings > 1 else ''} "
                        "missing")
        return text


class ReachChart(_SessionStatic):
    """The reachability index per (pose, agent), like the paper's Fig. 4."""

    def draw(self) -> Text:
        return render.reach_chart(self.session, self.content_region.width or 70)


class EventLog(_SessionStatic):
    """The run's latest events in words, newest last: as many as the panel has lines for.

    A fixed-height panel rather than a scrolling log: a log that grows changes its virtual size,
    and that costs the whole screen a layout pass at every event. The log file keeps them all.
    """

    DEFAULT_CSS = """
    EventLog { height: 1fr; }
    """

    def __init__(self, session: Session, notes: list[str] | None = None,
                 **kwargs: object) -> None:
        super().__init__(session, **kwargs)
        self.notes = notes if notes is not None else []
        """What the run's start had to say (a resume, the plan not proven optimal), shown in
        the lines the events do not fill yet."""

    def draw(self) -> Text:
        rows = max(self.content_region.height, 1)
        events = self.session.events[-rows:]
        text = Text("\n".join(render.event_line(e) for e in events))
        notes = self.notes
        if len(events) < rows and notes:
            text = Text("\n".join([f"note: {n}" for n in notes][: rows - len(events)]) + (
                "\n" if events else ""), style="dim") + text
        return text

    def add(self, events: list[Event]) -> None:
        self.show()
