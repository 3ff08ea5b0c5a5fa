"""The CP-SAT model of the allocation: one `_add_*` function per constraint, in the paper's words.

A Boolean per hyperarc, exactly one alternative for each needed node (the goal is needed, and so
is every child of a chosen hyperarc); per task a start and an end, and an optional interval per
(task, agent) for the pairs of finite cost, exactly one present when the task's hyperarc is
chosen; no overlap per agent; stages in order, children before the first stage of the join that
uses them, the tasks of a `together` group at one start on distinct agents. The search that runs
it, and why twice, is compiler.solve.cpsat.
"""

from __future__ import annotations

from ortools.sat.python import cp_model

from compiler.solve.problem import Problem
from compiler.solve.schedule import Schedule, makespan_ticks
from compiler.solve.scope import Scope, identical_agents

Lit = cp_model.IntVar


class _Variables:
    """The solver variables, by the names the paper gives their meaning."""

    def __init__(self) -> None:
        self.chosen: dict[str, Lit] = {}
        self.start: dict[str, Lit] = {}
        self.end: dict[str, Lit] = {}
        self.assign: dict[str, dict[str, Lit]] = {}
        self.intervals: dict[str, list[cp_model.IntervalVar]] = {}
        """agent -> what it does: the (task, agent) intervals and its busy blocks."""
        self.does: dict[str, list[cp_model.IntervalVar]] = {}
        """task -> its (task, agent) intervals, one present when its hyperarc is chosen."""
        self.makespan: Lit | None = None
        self.needed: dict[str, Lit] = {}
        self.used: list[tuple[Lit, str, list[str]]] = []
        """(literal, agent, tasks): the agent does one of these tasks (symmetry breaking)."""


class AllocationModel:
    def __init__(self, problem: Problem, scope: Scope, horizon: int) -> None:
        self.problem = problem
        self.scope = scope
        self.horizon = horizon
        self.model = cp_model.CpModel()
        self.vars = _Variables()
        self._cost_terms: list[tuple[Lit, int]] = []
        self.cost_constant = 0
        """The integer cost of the tasks whose agent no choice can change (cost_expr omits it)."""
        _add_hyperarc_choice(self)
        _add_task_variables(self)
        _add_no_overlap(self)
        _add_stage_order(self)
        _add_children_first(self)
        _add_together(self)
        _add_makespan(self)
        _add_group_costs(self)
        _add_shared_capacity(self)
        self.classes = identical_agents(problem, scope)
        _add_agent_symmetry(self)

    def enforce(self, constraint: cp_model.Constraint, hyperarc: str) -> None:
        if hyperarc not in self.scope.mandatory:
            constraint.only_enforce_if(self.vars.chosen[hyperarc])

    def cost_expr(self) -> cp_model.LinearExpr:
        """The plan's integer cost, less the constant part (fixed tasks) no choice can change."""
        lits = [x for x, _ in self._cost_terms]
        return cp_model.LinearExpr.weighted_sum(lits, [c for _, c in self._cost_terms])

    def max_cost(self) -> int:
        return sum(
            max(self.problem.options[t][a].steps for a in agents)
            for t, agents in self.scope.candidates.items()
        )

    def hint(self, chosen: list[str], schedule: Schedule) -> None:
        """A complete hint: the plan, and the tasks it does not use parked at its end."""
        v, problem, chosen_set = self.vars, self.problem, set(chosen)
        span = makespan_ticks(problem, schedule)
        for arc, lit in v.chosen.items():
            self.model.add_hint(lit, arc in chosen_set)
        made = {problem.graph.hyperarcs[a].makes for a in chosen}
        for node, lit in v.needed.items():
            self.model.add_hint(lit, node in made)
        for task, by_agent in v.assign.items():
            agent = schedule[task][0] if task in schedule else None
            for a, lit in by_agent.items():
                self.model.add_hint(lit, a == agent)
        for task, start_var in v.start.items():
            if task in problem.pinned:
                continue
            if task in schedule:
                agent, start = schedule[task]
                end = start + problem.duration_ticks(task, agent)
            else:
                start = end = span
            self.model.add_hint(start_var, start)
            self.model.add_hint(v.end[task], end)
        for lit, agent, tasks in v.used:
            self.model.add_hint(lit, any(schedule.get(t, ("", 0))[0] == agent for t in tasks))
        assert v.makespan is not None
        self.model.add_hint(v.makespan, span)


def _add_hyperarc_choice(m: AllocationModel) -> None:
    """Exactly one alternative per needed node; the goal is needed; children of chosen arcs too."""
    graph, scope, v = m.problem.graph, m.scope, m.vars
    for arc in scope.hyperarcs:
        if arc not in scope.mandatory:
            v.chosen[arc] = m.model.new_bool_var(f"chosen[{arc}]")
    for arc in sorted(m.problem.forced):
        if arc in v.chosen:
            m.model.add(v.chosen[arc] == 1)
    in_scope = set(scope.hyperarcs)
    parents: dict[str, list[str]] = {}
    for arc in scope.hyperarcs:
        for child in graph.hyperarcs[arc].children:
            parents.setdefault(child, []).append(arc)
    for name, node in graph.nodes.items():
        alternatives = [a for a in node.hyperarcs if a in in_scope]
        if not alternatives or all(a in scope.mandatory for a in alternatives):
            continue
        picked = sum(1 if a in scope.mandatory else v.chosen[a] for a in alternatives)
        users = parents.get(name, [])
        if name == graph.goal or any(p in scope.mandatory for p in users):
            m.model.add(picked == 1)
            continue
        needed = v.needed[name] = m.model.new_bool_var(f"needed[{name}]")
        m.model.add(picked == needed)
        for parent in users:
            m.model.add_implication(v.chosen[parent], needed)
        m.model.add(needed <= sum(v.chosen[p] for p in users))


def _add_task_variables(m: AllocationModel) -> None:
    """Start and end per task, one optional interval per allowed agent, one agent if chosen.

    An optional interval is built as start + fixed size (its end an expression of its start), never
    with the task's end variable: OR-Tools 9.15 proves models infeasible that have a solution when
    an optional interval with an end variable of its own sits in a no-overlap or a cumulative
    after two precedences (the minimal model is tests/test_cpsat_bug.py). The task's end is tied
    to the present interval by one linear equation instead, which says the same.
    """
    problem, scope, v = m.problem, m.scope, m.vars
    for agent in problem.agents:
        v.intervals[agent] = []
    for arc in scope.hyperarcs:
        for task in problem.graph.hyperarcs[arc].tasks:
            agents = scope.candidates[task]
            if task in problem.pinned:
                start, end = problem.pinned_ticks[task]
                v.start[task] = m.model.new_constant(start)
                v.end[task] = m.model.new_constant(end)
                m.cost_constant += problem.options[task][agents[0]].steps
                continue
            v.start[task] = m.model.new_int_var(problem.release_tick, m.horizon, f"start[{task}]")
            v.end[task] = m.model.new_int_var(problem.release_tick, m.horizon, f"end[{task}]")
            ticks = {a: problem.options[task][a].ticks for a in agents}
            if arc in scope.mandatory and len(agents) == 1:
                (agent,) = agents
                interval = m.model.new_interval_var(
                    v.start[task], ticks[agent], v.end[task], f"do[{task},{agent}]")
                v.intervals[agent].append(interval)
                v.does[task] = [interval]
                m.cost_constant += problem.options[task][agent].steps
                continue
            v.assign[task] = {a: m.model.new_bool_var(f"assign[{task},{a}]") for a in agents}
            lits = v.assign[task]
            v.does[task] = []
            for agent in agents:
                interval = m.model.new_optional_fixed_size_interval_var(
                    v.start[task], ticks[agent], lits[agent], f"do[{task},{agent}]")
                v.intervals[agent].append(interval)
                v.does[task].append(interval)
                m._cost_terms.append((lits[agent], problem.options[task][agent].steps))
            m.model.add(sum(lits.values()) == (1 if arc in scope.mandatory else v.chosen[arc]))
            m.model.add(v.end[task] == v.start[task] + sum(ticks[a] * lits[a] for a in agents))


def _add_no_overlap(m: AllocationModel) -> None:
    """One task at a time per agent; pinned work enters as the agent's busy blocks."""
    for agent, blocks in m.problem.busy().items():
        for start, end in blocks:
            m.vars.intervals[agent].append(
                m.model.new_fixed_size_interval_var(start, end - start, f"busy[{agent},{start}]"))
    for intervals in m.vars.intervals.values():
        if len(intervals) > 1:
            m.model.add_no_overlap(intervals)


def _add_stage_order(m: AllocationModel) -> None:
    """Stage i+1 of a hyperarc starts after all of stage i has ended (unconditional: when the
    hyperarc is not chosen its tasks have no agent, no length, and may sit anywhere)."""
    graph, v, pinned = m.problem.graph, m.vars, m.problem.pinned
    for arc in m.scope.hyperarcs:
        stages = graph.hyperarcs[arc].stages
        for earlier, later in zip(stages, stages[1:], strict=False):
            for before in (t for g in earlier for t in g):
                for after in (t for g in later for t in g):
                    if not (before in pinned and after in pinned):
                        m.model.add(v.end[before] <= v.start[after])


def _add_children_first(m: AllocationModel) -> None:
    """The last tasks of a child's chosen alternative end before the join's first stage starts."""
    graph, v, pinned = m.problem.graph, m.vars, m.problem.pinned
    in_scope = set(m.scope.hyperarcs)
    for arc in m.scope.hyperarcs:
        parent = graph.hyperarcs[arc]
        for child in parent.children:
            for alternative in graph.nodes[child].hyperarcs:
                if alternative not in in_scope:
                    continue
                for before in graph.hyperarcs[alternative].last_tasks:
                    for after in parent.first_tasks:
                        if before in pinned and after in pinned:
                            continue
                        m.enforce(m.model.add(v.end[before] <= v.start[after]), alternative)


def _add_together(m: AllocationModel) -> None:
    """One start for the whole group, and no agent twice in it."""
    graph, v = m.problem.graph, m.vars
    for arc in m.scope.hyperarcs:
        for stage in graph.hyperarcs[arc].stages:
            for group in stage:
                if len(group) < 2 or all(t in m.problem.pinned for t in group):
                    continue
                for task in group[1:]:
                    m.model.add(v.start[task] == v.start[group[0]])
                for agent in m.problem.agents:
                    lits = [v.assign[t][agent] for t in group if agent in v.assign.get(t, {})]
                    fixed = sum(
                        1 for t in group
                        if t not in v.assign and m.scope.candidates[t] == [agent]
                    )
                    if len(lits) + fixed > 1:
                        m.model.add(sum(lits) + fixed <= 1)


def _add_makespan(m: AllocationModel) -> None:
    """The makespan is the end of the goal's join: every other task of a plan precedes it."""
    graph, v, problem = m.problem.graph, m.vars, m.problem
    low = max([problem.release_tick] + [e for _, e in problem.pinned_ticks.values()])
    v.makespan = m.model.new_int_var(min(low, m.horizon), m.horizon, "makespan")
    for arc in graph.nodes[graph.goal].hyperarcs:
        if arc not in v.chosen and arc not in m.scope.mandatory:
            continue
        for task in graph.hyperarcs[arc].last_tasks:
            m.enforce(m.model.add(v.makespan >= v.end[task]), arc)


def _add_group_costs(m: AllocationModel) -> None:
    """Cost first: each group of a chosen hyperarc at its least cost (singles are tight already)."""
    v, options = m.vars, m.problem.options
    for group, least in m.scope.group_cost.items():
        arc = m.problem.graph.tasks[group[0]].hyperarc
        terms: list[cp_model.LinearExprT] = []
        constant = 0
        for task in group:
            if task in v.assign:
                terms.extend(options[task][a].steps * lit for a, lit in v.assign[task].items())
            else:
                constant += options[task][m.scope.candidates[task][0]].steps
        if arc in m.scope.mandatory:
            m.model.add(sum(terms) + constant == least)
        else:
            m.model.add(sum(terms) + constant == least * v.chosen[arc])


def _add_shared_capacity(m: AllocationModel) -> None:
    """Redundant: tasks that only a set S of agents can do never run more than |S| at a time.

    No-overlap per agent with optional intervals does not see that two identical cobots share
    one queue of work; this cumulative does, and gives CP-SAT the load bound it needs to prove a
    makespan (measured: without it the bound stalls far below the load of the busiest pair).
    One interval per task, whatever agent does it, is what makes the bound strong (one optional
    interval per agent instead left 11-19 % gaps on the 200-hyperarc pairs of bench/). Built so
    that CP-SAT 9.15's bug (_add_task_variables) cannot bite: a task of one duration on all its
    agents gets start + that size; a task of a hyperarc that must be chosen gets its length as a
    variable (a mandatory interval may end on a variable); only a task of an optional hyperarc
    whose agents differ in duration enters through its per-agent intervals, exactly one of which
    is present when its hyperarc is chosen.
    """
    v, graph = m.vars, m.problem.graph
    sets = {frozenset(c) for c in m.scope.candidates.values() if len(c) > 1}
    for agents in sorted(sets, key=lambda s: sorted(s)):
        members = [t for t, c in m.scope.candidates.items()
                   if set(c) <= agents and t not in m.problem.pinned]
        if len(members) <= len(agents):
            continue
        intervals: list[cp_model.IntervalVar] = []
        for task in members:
            arc = graph.tasks[task].hyperarc
            lengths = {m.problem.options[task][a].ticks for a in m.scope.candidates[task]}
            mandatory = arc in m.scope.mandatory
            if len(lengths) == 1:
                size = lengths.pop()
                intervals.append(
                    m.model.new_fixed_size_interval_var(v.start[task], size, f"share[{task}]")
                    if mandatory else m.model.new_optional_fixed_size_interval_var(
                        v.start[task], size, v.chosen[arc], f"share[{task}]"))
            elif mandatory:
                length = m.model.new_int_var(min(lengths), max(lengths), f"length[{task}]")
                m.model.add(length == v.end[task] - v.start[task])
                intervals.append(m.model.new_interval_var(v.start[task], length, v.end[task],
                                                          f"share[{task}]"))
            else:
                intervals.extend(v.does[task])
        m.model.add_cumulative(intervals, [1] * len(intervals), len(agents))


def _add_agent_symmetry(m: AllocationModel) -> None:
    """Of two identical agents, the first to get a task (in task order) is the earlier one.

    Value precedence (Law and Lee): it keeps one plan of every set of plans that differ only by
    swapping identical agents, which the search would otherwise have to refute one by one.
    """
    v = m.vars
    order = m.problem.task_index
    for agents in m.classes:
        for first, second in zip(agents, agents[1:], strict=False):
            tasks = sorted((t for t, lits in v.assign.items() if first in lits and second in lits),
                           key=order.__getitem__)
            if not tasks:
                continue
            m.model.add(v.assign[tasks[0]][second] == 0)
            used = v.assign[tasks[0]][first]
            for previous, task in zip(tasks, tasks[1:], strict=False):
                if previous != tasks[0]:
                    grown = m.model.new_bool_var(f"used[{first},{previous}]")
                    v.used.append((grown, first, tasks[: tasks.index(previous) + 1]))
                    m.model.add_bool_or([~grown, used, v.assign[previous][first]])
                    m.model.add_implication(used, grown)
                    m.model.add_implication(v.assign[previous][first], grown)
                    used = grown
                m.model.add_implication(v.assign[task][second], used)
