"""The structure of the allocation being run: who waits for whom, what starts together, in which
order each agent takes its tasks, and whose gesture ends a task.

Tasks become ready when their predecessors are done (compiler.andor.graph's precedence: stage
order inside a hyperarc, the child's last tasks before the parent's first) and start on their
agent in the allocation's per-agent order, a `together` group when all its tasks are ready and
all its agents free. A robot's task finishes by itself, except at a hand-over: when the robot
releases a part to the worker (its direct successor is a human's task) or holds while the worker
works (a `together` with a human's task), it finishes on that worker's gesture, as in the
paper's experiment where a gesture releases the corner joint from the gripper. A human's task
finishes only on the worker's gesture.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from compiler.andor.graph import AndOrGraph
from compiler.execution.allocation import Allocation
from compiler.execution.events import Status, TaskRun
from compiler.plan.model import Plan


@dataclass(frozen=True)
class TaskStructure:
    """Read-only all the way down (a run's frozen state holds it)."""

    preds: Mapping[str, tuple[str, ...]]
    succs: Mapping[str, tuple[str, ...]]
    groups: Mapping[str, tuple[str, ...]]
    """task -> the group it starts with (itself alone, or its `together`)."""
    order: Mapping[str, tuple[str, ...]]
    """agent -> its tasks in the order it takes them (by planned start, then plan order)."""
    gesture_by: Mapping[str, str | None]
    """task -> the worker whose gesture ends it (None: it ends by itself)."""

    @staticmethod
    def of(plan: Plan, graph: AndOrGraph, allocation: Allocation) -> TaskStructure:
        preds = graph.predecessors(allocation.chosen)
        groups = {t: group for name in allocation.chosen
                  for stage in graph.hyperarcs[name].stages for group in stage for t in group}
        succs: dict[str, list[str]] = {t: [] for t in preds}
        for t, ps in preds.items():
            for p in ps:
                succs[p].append(t)
        index = plan.task_order
        order: dict[str, list[str]] = {a.name: [] for a in plan.agents}
        for t in sorted(allocation.tasks, key=lambda t: (allocation.tasks[t][1], index[t])):
            order[allocation.tasks[t][0]].append(t)
        humans = {a.name for a in plan.agents if a.is_human}

        def gesturer(task: str) -> str | None:
            """Whose gesture ends this task: its worker's, or the worker a robot hands over to."""
            agent = allocation.tasks[task][0]
            if agent in humans:
                return agent
            for peer in groups.get(task, ()):
                other = allocation.tasks[peer][0]
                if peer != task and other in humans:
                    return other
            for after in succs.get(task, ()):
                other = allocation.tasks[after][0]
                if other in humans:
                    return other
            return None

        gesture_by = {t: gesturer(t) for t in allocation.tasks}
        return TaskStructure(
            MappingProxyType(preds), MappingProxyType({t: tuple(s) for t, s in succs.items()}),
            MappingProxyType(groups), MappingProxyType({a: tuple(ts) for a, ts in order.items()}),
            MappingProxyType(gesture_by))

    def projection(self, runs: Mapping[str, TaskRun], now: float
                   ) -> dict[str, tuple[float, float]]:
        """Expected (start, end) of every task from now: actual for what happened, else as early
        as predecessors, the agent's order and the clock allow (what the timeline draws)."""
        out: dict[str, tuple[float, float]] = {}
        free = {a: now for a in self.order}
        for t, run in runs.items():
            if run.status is Status.DONE:
                assert run.start is not None and run.end is not None
                out[t] = (run.start, run.end)
            elif run.status is not Status.PENDING:
                assert run.start is not None
                end = max(run.start + run.duration, now)
                out[t] = (run.start, end)
                free[run.agent] = max(free[run.agent], end)
        position = {a: 0 for a in self.order}

        def head(agent: str) -> str | None:
            tasks = self.order[agent]
            while position[agent] < len(tasks) and tasks[position[agent]] in out:
                position[agent] += 1
            return tasks[position[agent]] if position[agent] < len(tasks) else None

        progressed = True
        while progressed:
            progressed = False
            for agent in self.order:
                task = head(agent)
                if task is None:
                    continue
                group = self.groups.get(task, (task,))
                agents = [runs[g].agent for g in group]
                if any(p not in out for g in group for p in self.preds[g]):
                    continue
                if any(head(a) != g for a, g in zip(agents, group, strict=True)):
                    continue
                start = max([now] + [out[p][1] for g in group for p in self.preds[g]]
                            + [free[a] for a in agents])
                for g, a in zip(group, agents, strict=True):
                    out[g] = (start, start + runs[g].duration)
                    free[a] = out[g][1]
                progressed = True
        for t in runs:  # a stalled plan: draw the rest after the clock
            if t not in out:
                out[t] = (now, now + runs[t].duration)
        return out
