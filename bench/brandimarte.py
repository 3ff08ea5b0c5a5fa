"""Brandimarte's flexible job shop MK08 as an allocation instance (the solver's hard benchmark).

Source: P. Brandimarte, "Routing and scheduling in a flexible job shop by tabu search", Annals of
Operations Research 41(3):157-183, 1993, instance MK08: 20 jobs, 10 machines, 225 operations,
each operation on one or two machines with a machine-dependent time. Its optimal makespan, 523,
is known (it equals the machines' load bound). The data below is the published instance in the
usual text form: the first line "jobs machines", then per job the number of operations and, per
operation, the number of machines that can do it followed by (machine, time) pairs; machines are
numbered from 0.

As an AND/OR graph: a job is a hyperarc that makes part J<k> with one stage per operation (the
operations in order), and the goal is one join of every part by a 1 s task that only an extra
agent, the "inspector", does; so the plan's makespan is the job shop's plus 1 s. Every (operation,
machine) pair costs the same, so the cost level is fixed and CP-SAT minimises the makespan, as on
an assembly whose cost every plan shares.
"""

from __future__ import annotations

from bench.instances import Instance, Params, _finite, span
from compiler.andor.graph import AndOrGraph, Hyperarc, Node, TaskNode
from compiler.cost.table import AgentTaskCost, CostTable

MK08 = "\n".join((
    "20 10",
    "10 2 6 18 3 5 2 4 7 6 7 1 2 19 1 6 14 2 3 5 9 12 1 0 10 1 9 18 2 6 10 7 19 2 2 11 7 9 2 "
    "2 5 7 12",
    "12 1 1 5 2 6 18 3 5 2 2 5 7 12 1 0 10 1 9 19 2 2 15 3 19 1 6 14 1 4 9 2 4 14 8 5 1 0 19 "
    "2 6 10 7 19 1 0 16",
    "14 2 4 14 8 5 1 0 19 1 0 10 1 2 19 2 6 18 3 5 2 3 5 9 12 2 2 5 7 12 1 9 10 1 4 9 1 0 7 2 "
    "6 10 7 19 1 0 10 1 9 19 1 9 18",
    "10 1 9 10 2 4 7 6 7 1 6 14 1 0 10 1 9 18 2 2 15 6 13 2 9 14 4 7 2 2 11 7 9 1 8 11 1 4 9",
    "12 1 4 9 2 4 14 8 5 2 6 18 3 5 2 2 11 7 9 1 0 10 1 8 11 1 0 7 1 6 14 2 3 5 9 12 2 2 15 3 "
    "19 1 7 18 1 9 19",
    "10 2 2 15 6 13 1 2 19 1 4 9 1 9 19 2 2 5 7 12 2 6 18 3 5 2 7 14 9 9 2 3 5 9 12 1 9 18 1 "
    "0 7",
    "12 1 0 10 1 9 18 1 0 7 1 4 9 2 7 14 9 9 2 6 10 7 19 2 2 15 3 19 2 9 14 4 7 1 7 18 1 9 19 "
    "1 0 19 1 0 10",
    "11 1 0 10 1 6 14 1 0 10 2 2 15 3 19 2 4 14 8 5 2 6 18 3 5 1 2 19 1 0 19 2 3 5 9 12 1 4 9 "
    "1 9 19",
    "14 2 6 10 7 19 2 7 14 9 9 1 0 19 1 9 19 2 9 14 4 7 1 1 5 2 3 5 9 12 2 4 7 6 7 1 0 16 1 0 "
    "7 1 8 11 1 2 19 1 0 10 1 9 18",
    "11 1 9 19 2 9 14 4 7 1 7 18 2 2 11 7 9 1 0 7 1 0 10 2 4 14 8 5 2 2 15 3 19 1 9 18 1 2 19 "
    "1 0 19",
    "11 2 4 14 8 5 1 0 10 1 7 18 2 2 15 3 19 2 6 10 7 19 2 2 5 7 12 2 2 11 7 9 2 7 14 9 9 1 9 "
    "10 1 8 11 1 2 19",
    "10 1 9 19 2 2 11 7 9 2 4 7 6 7 1 0 16 1 6 14 2 6 18 3 5 2 3 5 9 12 1 0 10 1 7 18 2 4 14 "
    "8 5",
    "11 2 9 14 4 7 1 9 19 2 6 10 7 19 2 2 15 3 19 1 0 19 1 7 18 2 7 14 9 9 2 2 11 7 9 1 9 18 "
    "2 4 14 8 5 1 1 5",
    "11 1 0 10 2 4 7 6 7 1 0 10 1 8 11 1 6 14 2 2 15 6 13 2 7 14 9 9 1 0 16 2 2 5 7 12 2 4 14 "
    "8 5 1 1 5",
    "11 2 4 14 8 5 2 4 7 6 7 1 6 14 1 9 10 2 6 10 7 19 2 2 15 3 19 2 6 18 3 5 1 0 7 2 2 11 7 "
    "9 1 0 19 1 7 18",
    "11 1 1 5 2 6 10 7 19 1 9 10 1 8 11 1 7 18 2 9 14 4 7 2 4 14 8 5 1 0 10 1 0 19 2 2 15 6 "
    "13 2 7 14 9 9",
    "13 1 9 10 2 4 14 8 5 1 4 9 1 9 19 1 0 10 2 2 5 7 12 1 1 5 2 9 14 4 7 1 0 10 2 7 14 9 9 2 "
    "2 15 6 13 1 0 16 1 6 14",
    "11 2 2 15 6 13 1 1 5 1 9 19 1 2 19 1 7 18 1 0 7 1 4 9 1 6 14 2 6 18 3 5 1 0 10 2 4 14 8 "
    "5",
    "10 2 6 10 7 19 1 1 5 2 2 11 7 9 1 8 11 2 3 5 9 12 1 9 18 2 6 18 3 5 2 7 14 9 9 2 2 5 7 "
    "12 1 9 19",
    "10 1 9 18 1 9 10 1 6 14 1 8 11 2 2 15 6 13 1 1 5 2 7 14 9 9 2 2 5 7 12 1 4 9 1 0 16",
)) + "\n"
MK08_OPTIMUM = 523
"""The proven optimal makespan of MK08 (time units; here seconds)."""

Operation = dict[int, int]
"""machine -> processing time"""


def parse_fjsp(text: str) -> tuple[int, list[list[Operation]]]:
    """(machines, jobs) from the text form; each job a list of operations in order."""
    lines = [line.split() for line in text.splitlines() if line.strip()]
    job_count, machines = int(lines[0][0]), int(lines[0][1])
    jobs: list[list[Operation]] = []
    for row in lines[1: 1 + job_count]:
        numbers = [int(x) for x in row]
        operations: list[Operation] = []
        at = 1
        for _ in range(numbers[0]):
            count = numbers[at]
            pairs = numbers[at + 1: at + 1 + 2 * count]
            operations.append({pairs[k]: pairs[k + 1] for k in range(0, len(pairs), 2)})
            at += 1 + 2 * count
        if at != len(numbers):
            raise ValueError(f"job {len(jobs)}: {len(numbers) - at} numbers left over")
        jobs.append(operations)
    return machines, jobs


def fjsp_instance(text: str = MK08, jobs: int | None = None) -> Instance:
    """The job shop (its first `jobs` jobs, default all) as a graph and a cost table."""
    machines, all_jobs = parse_fjsp(text)
    chosen = all_jobs[:jobs] if jobs is not None else all_jobs
    agents = tuple(f"m{k}" for k in range(machines)) + ("inspector",)
    nodes: dict[str, Node] = {}
    arcs: dict[str, Hyperarc] = {}
    tasks: dict[str, TaskNode] = {}
    table: dict[str, dict[str, AgentTaskCost]] = {}
    line = 1

    def add_task(name: str, arc: str, times: dict[str, float]) -> None:
        nonlocal line
        line += 1
        where = span(line)
        tasks[name] = TaskNode(name, arc, where, ("place",))
        longest = max(times.values())
        table[name] = {a: (_finite(1.0, times[a]) if a in times else
                           AgentTaskCost.infinite(f"{a} cannot do this operation", longest))
                       for a in agents}

    parts = []
    for j, operations in enumerate(chosen):
        part, arc = f"J{j}", f"job{j}"
        stages = []
        for k, operation in enumerate(operations):
            name = f"j{j}_op{k}"
            add_task(name, arc, {f"m{m}": float(t) for m, t in operation.items()})
            stages.append(((name,),))
        arcs[arc] = Hyperarc(arc, "feed", part, (), tuple(stages), span(line))
        nodes[part] = Node(part, frozenset({part}), True, (arc,), span(line))
        parts.append(part)
    add_task("inspect", "ship", {"inspector": 1.0})
    arcs["ship"] = Hyperarc("ship", "join", "done", tuple(parts), ((("inspect",),),), span(line))
    nodes["done"] = Node("done", frozenset(parts), False, ("ship",), span(line))
    graph = AndOrGraph("done", nodes, arcs, tasks, [*parts, "done"])
    return Instance(graph, CostTable(costs=table), agents, Params(agents=len(agents)))
