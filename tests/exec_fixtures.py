"""Plan files for the execution and dashboard tests, built by hand so they need no compiler run.

`frame_plan()` is the paper's corner-joint frame with the costs of its Table II; `big_plan()` makes
a plan of any size (the 200-task benchmark). Both are plan-file JSON (plan.md) that validates as
`compiler.plan.Plan`, so the real solver can replan them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from compiler.execution.allocation import Allocation, Replan, ReplanRequest
from compiler.plan.model import Plan
from compiler.plan.read import plan_from_json

PANDA = [f"panda_joint{k}" for k in range(1, 8)]
RIGHT = [f"right_{j}" for j in ("shoulder_x", "shoulder_y", "shoulder_z", "elbow", "wrist_x",
                                 "wrist_y", "wrist_z")]


def _agent(name: str, kind: str, capacity: float, skills: list[str]) -> dict[str, Any]:
    joints, arm = (PANDA, "panda_hand_tcp") if kind == "robot" else (RIGHT, "right_hand")
    return {
        "name": name, "kind": kind, "type": "panda" if kind == "robot" else "worker",
        "urdf": "robots/panda.urdf" if kind == "robot" else None, "capacity": [capacity],
        "recovery": 1.0, "threshold": [0.0], "threshold_unit": "Nm",
        "weights": {"complexity": 1.0, "dexterity": 1.0, "effort": 1.0}, "skills": skills,
        "fatigue_joints": [{"name": j, "capacity": capacity, "threshold": 0.0, "arms": [arm]}
                           for j in joints],
    }


def _step(skill: str, duration: float, joints: list[str], torque: float, d: float | None,
          v: float = 0.0, pose: str | None = "bench") -> dict[str, Any]:
    reach = None if d is None else {"R": int(round(d * 100)), "N": 100, "D": d, "hand": None,
                                    "q": {j: 0.0 for j in joints}}
    tau = {j: (torque if k == 1 else torque / 4) for k, j in enumerate(joints)} if torque else {}
    return {"skill": skill, "pose": pose, "duration": duration, "load": 0.0, "force": 0.0,
            "reach": reach, "tau": tau, "V": v}


def _cost(total: float | None, steps: list[dict[str, Any]], reason: str | None = None,
          dexterity: float = 0.0, v: float = 0.0) -> dict[str, Any]:
    duration = sum(s["duration"] for s in steps)
    if total is None:
        return {"total": None, "complexity": None, "dexterity": None, "effort": None,
                "reason": reason or "skill not in the agent's skills", "duration": duration,
                "V": 0.0, "steps": steps}
    return {"total": total, "complexity": 0.0, "dexterity": dexterity,
            "effort": round(total - dexterity, 6), "reason": None, "duration": duration, "V": v,
            "steps": steps}


def _solver(cost: float) -> dict[str, Any]:
    return {"name": "cpsat", "status": "OPTIMAL", "bound": cost, "gap": 0.0, "wall_s": 0.01,
            "method": "test", "objective": ["cost", "makespan"],
            "levels": [{"name": "cost", "value": cost, "bound": cost, "gap": 0.0,
                        "optimal": True}],
            "reproducible": True, "workers": 8, "seed": 7, "time_resolution": 0.01,
            "cost_resolution": 1e-4, "fatigue": "independent", "iterations": 1,
            "converged": True}


def _task(name: str, arc: str, skills: list[str], line: int, placed: tuple[str, float, float]
          | None, costs: dict[str, Any]) -> dict[str, Any]:
    agent, start, end = placed if placed else (None, None, None)
    return {"name": name, "hyperarc": arc, "skills": skills,
            "source": {"file": "examples/aluminium_frame.asm", "line": line, "column": 7},
            "agent": agent, "start": start, "end": end, "pinned": False, "costs": costs}


def frame_plan(helper: bool = False) -> dict[str, Any]:
    """The corner-joint frame: cobot feeds and holds, the operator aligns and screws (Table II).

    With `helper`, a second worker who may do everything the operator does, at a higher cost:
    the one a replan turns to when the operator declines a task.
    """
    human_skills = ["align", "pickup", "transport", "place", "tool", "hold"]
    agents = [_agent("cobot", "robot", 100.0, ["pickup", "transport", "place", "hold"]),
              _agent("operator", "human", 50.0, human_skills)]
    if helper:
        agents.append(_agent("helper", "human", 50.0, human_skills))

    def robot(total: float, skills: list[tuple[str, float]], torque: float,
              d: float = 0.9) -> dict[str, Any]:
        steps = [_step(s, t, PANDA, torque, d if s != "transport" else None) for s, t in skills]
        return _cost(total, steps, dexterity=0.1)

    def human(total: float | None, skills: list[tuple[str, float]], torque: float = 0.0,
              reason: str | None = None) -> dict[str, Any]:
        steps = [_step(s, t, RIGHT, torque, 0.8) for s, t in skills]
        return _cost(total, steps, reason, dexterity=0.2)

    feed = [("pickup", 5.0), ("transport", 20.0), ("place", 5.0)]
    unreachable = "pose storage unreachable for {} (R = 0 of N = 100)"
    no_robot = "skill {} not in cobot's skills"

    def humans(total: float | None, skills: list[tuple[str, float]], torque: float = 0.0,
               reason: str | None = None) -> dict[str, Any]:
        out = {"operator": human(total, skills, torque, reason and reason.format("operator"))}
        if helper:
            out["helper"] = human(None if total is None else round(total + 0.5, 6), skills,
                                  torque, reason and reason.format("helper"))
        return out

    rows: list[tuple[str, str, list[str], tuple[str, float, float], dict[str, Any]]] = [
        ("feed_SP", "feed_SP", ["pickup", "transport", "place"], ("cobot", 0.0, 30.0),
         {"cobot": robot(1.360, feed, 0.8), **humans(None, feed, 1.9, unreachable)}),
        ("feed_CJ", "feed_CJ", ["pickup", "transport", "place"], ("cobot", 30.0, 60.0),
         {"cobot": robot(0.870, feed, 0.3), **humans(None, feed, 0.3, unreachable)}),
        ("feed_LP", "feed_LP", ["pickup", "transport", "place"], ("cobot", 60.0, 90.0),
         {"cobot": robot(0.842, feed, 1.6), **humans(None, feed, 4.2, unreachable)}),
        ("align_cj", "join_half", ["align"], ("operator", 60.0, 75.0),
         {"cobot": _cost(None, [_step("align", 15.0, PANDA, 0.0, 0.9)], no_robot.format("align")),
          **humans(1.708, [("align", 15.0)], 0.5)}),
        ("screw_cj", "join_half", ["tool"], ("operator", 75.0, 105.0),
         {"cobot": _cost(None, [_step("tool", 30.0, PANDA, 0.0, 0.9)], no_robot.format("tool")),
          **humans(0.799, [("tool", 30.0)])}),
        ("align_lp", "join_frame", ["align"], ("operator", 105.0, 120.0),
         {"cobot": _cost(None, [_step("align", 15.0, PANDA, 0.0, 0.9)], no_robot.format("align")),
          **humans(1.736, [("align", 15.0)], 1.0)}),
        ("hold_lp", "join_frame", ["hold"], ("cobot", 120.0, 180.0),
         {"cobot": robot(0.313, [("hold", 60.0)], 1.5), **humans(0.454, [("hold", 60.0)], 4.0)}),
        ("screw_lp", "join_frame", ["tool"], ("operator", 120.0, 150.0),
         {"cobot": _cost(None, [_step("tool", 30.0, PANDA, 0.0, 0.9)], no_robot.format("tool")),
          **humans(1.427, [("tool", 30.0)])}),
    ]
    tasks = [_task(n, arc, sk, 20 + k, placed, costs)
             for k, (n, arc, sk, placed, costs) in enumerate(rows)]
    hyperarcs = [
        {"name": f"feed_{p}", "kind": "feed", "makes": p, "from": [], "chosen": True,
         "tasks": [f"feed_{p}"], "stages": [[[f"feed_{p}"]]], "cost": c, "reason": None,
         "subtree_cost": c}
        for p, c in (("SP", 1.36), ("CJ", 0.87), ("LP", 0.842))
    ] + [
        {"name": "join_half", "kind": "join", "makes": "half", "from": ["SP", "CJ"],
         "chosen": True, "tasks": ["align_cj", "screw_cj"],
         "stages": [[["align_cj"]], [["screw_cj"]]], "cost": 2.507, "reason": None,
         "subtree_cost": 4.737},
        {"name": "join_frame", "kind": "join", "makes": "frame", "from": ["half", "LP"],
         "chosen": True, "tasks": ["align_lp", "hold_lp", "screw_lp"],
         "stages": [[["align_lp"]], [["hold_lp", "screw_lp"]]], "cost": 3.476, "reason": None,
         "subtree_cost": 9.055},
    ]
    nodes = [{"name": p, "parts": [p], "hyperarcs": [f"feed_{p}"]} for p in ("SP", "CJ", "LP")]
    nodes += [{"name": "half", "parts": ["CJ", "SP"], "hyperarcs": ["join_half"]},
              {"name": "frame", "parts": ["CJ", "LP", "SP"], "hyperarcs": ["join_frame"]}]
    return {
        "format": "rolecast-plan", "version": 1,
        "spec": {"path": "examples/aluminium_frame.asm", "sha256": "0" * 64},
        "agents": agents, "goal": "frame", "nodes": nodes, "hyperarcs": hyperarcs,
        "tasks": tasks, "objective": {"cost": 9.055, "makespan": 180.0},
        "solver": _solver(9.055),
    }


def big_plan(n_tasks: int = 200, robots: int = 3, workers: int = 2) -> dict[str, Any]:
    """A plan of about `n_tasks` tasks: parts fed by robots, joined pairwise by workers with a
    robot holding (a `together`), scheduled by a list schedule so the times are consistent."""
    names = [f"robot{k}" for k in range(robots)] + [f"worker{k}" for k in range(workers)]
    agents = [_agent(n, "robot" if n.startswith("robot") else "human", 100.0 if
                     n.startswith("robot") else 50.0, ["pickup", "transport", "place", "hold",
                                                       "align", "tool"]) for n in names]
    free = {n: 0.0 for n in names}
    end_of: dict[str, float] = {}
    tasks: list[dict[str, Any]] = []
    hyperarcs: list[dict[str, Any]] = []
    nodes: list[dict[str, Any]] = []

    def costs(kind: str, duration: float) -> dict[str, Any]:
        out = {}
        for k, n in enumerate(names):
            joints = PANDA if n.startswith("robot") else RIGHT
            step = _step(kind, duration, joints, 0.5 + 0.25 * (k % 3), 0.9)
            able = n.startswith("robot") if kind in ("feed", "hold") else not n.startswith(
                "robot")
            out[n] = _cost(round(0.3 + 0.05 * k, 6) if able else None, [step])
        return out

    def place(task: str, agent: str, ready: float, duration: float) -> tuple[str, float, float]:
        start = max(ready, free[agent])
        free[agent] = start + duration
        end_of[task] = start + duration
        return agent, start, start + duration

    parts = max(2, (n_tasks + 3) // 4)
    level = []
    for k in range(parts):
        part = f"P{k}"
        robot = names[k % robots]
        task = f"feed_{part}"
        placed = place(task, robot, 0.0, 10.0)
        tasks.append(_task(task, task, ["pickup"], k + 1, placed, costs("feed", 10.0)))
        hyperarcs.append({"name": task, "kind": "feed", "makes": part, "from": [],
                          "chosen": True, "tasks": [task], "stages": [[[task]]], "cost": 0.3,
                          "reason": None, "subtree_cost": 0.3})
        nodes.append({"name": part, "parts": [part], "hyperarcs": [task]})
        level.append((part, [task], frozenset([part])))
    count = 0
    while len(level) > 1:
        nxt = []
        for k in range(0, len(level) - 1, 2):
            (a, a_last, a_parts), (b, b_last, b_parts) = level[k], level[k + 1]
            count += 1
            node = f"S{count}"
            worker = names[robots + count % workers]
            robot = names[count % robots]
            align, hold, screw = f"align_{node}", f"hold_{node}", f"screw_{node}"
            ready = max(end_of[t] for t in a_last + b_last)
            tasks.append(_task(align, f"join_{node}", ["align"], 1000 + count,
                               place(align, worker, ready, 5.0), costs("align", 5.0)))
            together = max(end_of[align], free[robot], free[worker])
            tasks.append(_task(hold, f"join_{node}", ["hold"], 2000 + count,
                               place(hold, robot, together, 12.0), costs("hold", 12.0)))
            tasks.append(_task(screw, f"join_{node}", ["tool"], 3000 + count,
                               place(screw, worker, together, 8.0), costs("tool", 8.0)))
            hyperarcs.append({"name": f"join_{node}", "kind": "join", "makes": node,
                              "from": [a, b], "chosen": True, "tasks": [align, hold, screw],
                              "stages": [[[align]], [[hold, screw]]], "cost": 1.0,
                              "reason": None, "subtree_cost": 1.0})
            nodes.append({"name": node, "parts": sorted(a_parts | b_parts),
                          "hyperarcs": [f"join_{node}"]})
            nxt.append((node, [hold, screw], a_parts | b_parts))
        if len(level) % 2:
            nxt.append(level[-1])
        level = nxt
    makespan = max(end_of.values())
    by_name = {t["name"]: t for t in tasks}
    total = 0.0
    for arc in hyperarcs:
        own = sum(by_name[t]["costs"][by_name[t]["agent"]]["total"] for t in arc["tasks"])
        arc["cost"] = arc["subtree_cost"] = round(own, 9)
        total += own
    return {
        "format": "rolecast-plan", "version": 1,
        "spec": {"path": "bench/big.asm", "sha256": "1" * 64},
        "agents": agents, "goal": level[0][0], "nodes": nodes, "hyperarcs": hyperarcs,
        "tasks": tasks, "objective": {"cost": total, "makespan": makespan},
        "solver": _solver(total),
    }


def write(data: dict[str, Any], path: Path) -> Path:
    path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return path


def sequence_plan(steps: list[tuple[str, str, float]], kinds: dict[str, str],
                  torque: float = 1.0) -> dict[str, Any]:
    """One join of two parts already in place, its tasks one stage each: (task, agent, s)."""
    agents = [_agent(n, k, 100.0 if k == "robot" else 50.0, ["hold"]) for n, k in kinds.items()]
    clock = 0.0
    tasks = []
    for k, (name, agent, duration) in enumerate(steps):
        costs = {}
        for other, kind in kinds.items():
            joints = PANDA if kind == "robot" else RIGHT
            costs[other] = _cost(0.5 if other == agent else 0.9,
                                 [_step("hold", duration, joints, torque, 0.9)])
        tasks.append(_task(name, "join_G", ["hold"], 10 + k, (agent, clock, clock + duration),
                           costs))
        clock += duration
    return {
        "format": "rolecast-plan", "version": 1,
        "spec": {"path": "tests/sequence.asm", "sha256": "2" * 64},
        "agents": agents, "goal": "G",
        "nodes": [{"name": "A", "parts": ["A"], "hyperarcs": []},
                  {"name": "B", "parts": ["B"], "hyperarcs": []},
                  {"name": "G", "parts": ["A", "B"], "hyperarcs": ["join_G"]}],
        "hyperarcs": [{"name": "join_G", "kind": "join", "makes": "G", "from": ["A", "B"],
                       "chosen": True, "tasks": [s[0] for s in steps],
                       "stages": [[[s[0]]] for s in steps], "cost": 0.5 * len(steps),
                       "reason": None, "subtree_cost": 0.5 * len(steps)}],
        "tasks": tasks, "objective": {"cost": 0.5 * len(steps), "makespan": clock},
        "solver": _solver(0.5 * len(steps)),
    }


def as_plan(data: dict[str, Any]) -> Plan:
    """A fixture's JSON as the plan model, validated as a plan file is."""
    return plan_from_json(data, "fixture")


def fake_replan(plan: Plan, calls: list[ReplanRequest] | None = None) -> Replan:
    """Moves every task off a forbidden agent to the first agent that may do it; keeps the order."""
    given = Allocation.of_plan(plan)

    def replan(request: ReplanRequest) -> Allocation | None:
        if calls is not None:
            calls.append(request)
        placed: dict[str, tuple[str, float, float]] = {}
        for task, (agent, start, end) in given.tasks.items():
            if task in request.pinned:
                placed[task] = request.pinned[task]
                continue
            if (task, agent) in request.forbidden:
                able = [a for a, c in plan.task(task).costs.items()
                        if c.total is not None and (task, a) not in request.forbidden]
                if not able:
                    return None
                agent = able[0]
            begin = request.release_time + start
            placed[task] = (agent, begin, begin + end - start)
        return Allocation(given.chosen, placed, 1.0, max(e for _, _, e in placed.values()))

    return replan
