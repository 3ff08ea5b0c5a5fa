"""Accumulated fatigue: each agent's tasks priced in the order the plan gives them, V carried from
task to task and recovering while the agent waits (eq. 4 with no load).

The solver calls this through its `recost` callback with the plan it found, until the plan is its
answer to the costs that describe it (compiler.solve.api).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from compiler.bodies import fatigue
from compiler.cost.builder import CostBuilder
from compiler.cost.chains import payload_exceeded
from compiler.cost.effort import end_state
from compiler.cost.hands import pick_hand
from compiler.cost.table import CostTable


def recost(
    builder: CostBuilder, table: CostTable,
    sequences: Mapping[str, Sequence[tuple[str, float, float]]],
) -> CostTable:
    """Accumulated fatigue: each agent's tasks in order, V carried over with rest in between.

    `sequences[agent]` lists (task, start, end), the times of the schedule: between the end
    of one task and the start of the next the agent's joints recover (eq. 4 with no load).
    A task's effort term becomes |log(1 - V)| with V reached from the fatigue the agent
    brought to it, and its hand is chosen again from that fatigue (a tired right arm may
    leave the next task to the left). Tasks not in any sequence keep their independent
    costs.
    """
    costs = {t: dict(by_agent) for t, by_agent in table.costs.items()}
    for agent_name, sequence in sequences.items():
        agent = builder.spec.agents[agent_name]
        params = builder.parameters[agent_name]
        v = np.zeros(len(params.joints))
        clock = 0.0
        for task, start, _ in sorted(sequence, key=lambda s: (s[1], s[2], s[0])):
            v = fatigue.rest(v, start - clock, params.capacity, params.recovery)
            clock = start
            old = costs[task][agent_name]
            options = builder.options.get((task, agent_name))
            if options is None or old.complexity is None:
                continue
            if payload_exceeded(builder.graph.tasks[task].task, agent, builder.spec, builder.graph):
                continue  # infinite whatever the fatigue: the load is over the payload
            scored = [builder.score(agent, o, v) for o in options]
            chosen = pick_hand([s.total for s in scored])
            option, score = options[chosen], scored[chosen]
            if option.effort is None or option.dexterity is None:
                continue
            v = end_state(option.effort, params, v)
            clock = start + option.effort.profile.duration
            update: dict[str, object] = {
                "V": score.v_steps[-1] if score.v_steps else 0.0,
                "steps": [s.model_copy(update={"V": vs})
                          for s, vs in zip(option.steps, score.v_steps, strict=True)],
                "dexterity": option.dexterity, "hand": builder.hand_of(agent, option),
                "tcps": list(option.tcps),
                "hands": builder.hand_totals(agent, old.complexity, options, scored),
            }
            if score.total is None:
                update.update({"total": None, "effort": None,
                               "reason": f"{agent_name}'s accumulated fatigue reaches V = 1"})
            else:
                update.update({
                    "total": agent.weights.complexity * old.complexity + score.total,
                    "effort": score.effort, "reason": None})
            costs[task][agent_name] = old.model_copy(update=update)
    return CostTable(costs=costs)
