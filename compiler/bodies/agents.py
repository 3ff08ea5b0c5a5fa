"""The agents' models, loaded: every agent's URDF (or the human model generated from its stature
and mass) read once, checked, and its TCPs and fatigue joints resolved.

A model that cannot be used becomes a diagnostic at the spec line that named it (the `urdf`, the
`body`, the `tcp` or the `capacity` field), never a traceback from placo.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from compiler.base.diagnostics import Collector
from compiler.bodies.human_model import ARM_JOINTS
from compiler.bodies.human_urdf import human_urdf
from compiler.bodies.kinematics import AgentModel
from compiler.bodies.urdf import ModelError, read_urdf
from compiler.language.spec import Agent, Spec


@lru_cache(maxsize=16)
def _human_text(height: float, mass: float) -> str:
    return human_urdf(height, mass)


def urdf_text(agent: Agent) -> tuple[str, str]:
    """(URDF text, how to name it in messages) for an agent."""
    if agent.urdf is not None:
        return read_urdf(agent.urdf), agent.urdf
    assert agent.body is not None
    source = f"human model ({agent.body.height:.2f} m, {agent.body.mass:g} kg)"
    return _human_text(agent.body.height, agent.body.mass), source


@dataclass
class LoadedAgent:
    agent: Agent
    model: AgentModel
    urdf: str
    source: str
    tcps: tuple[str, ...]


def load_agent_models(spec: Spec) -> dict[str, LoadedAgent]:
    """Every agent's model, or a SpecError pointing at the field that makes it unusable."""
    errors = Collector()
    loaded: dict[str, LoadedAgent] = {}
    for agent in spec.agents.values():
        where = agent.spans.get("urdf") or agent.spans.get("body") or agent.span
        try:
            text, source = urdf_text(agent)
            model = AgentModel(text, agent.kind, source)
        except ModelError as error:
            errors.error(where, f"agent '{agent.name}': {error.message}", error.hint or "")
            continue
        tcps = agent.tcp or model.default_tcp()
        bad_tcp = False
        for tcp in tcps:
            try:
                model.check_frame(tcp)
                model.chain(tcp)
            except ModelError as error:
                bad_tcp = True
                errors.error(
                    agent.spans.get("tcp", where),
                    f"agent '{agent.name}': {error.message}",
                    error.hint or "",
                )
        if bad_tcp:
            continue
        entry = LoadedAgent(agent, model, text, source, tuple(tcps))
        count = len(chain_joints(entry, tcps[0]))
        if len(agent.capacity) not in (1, count):
            errors.error(
                agent.spans.get("capacity", agent.span),
                f"agent '{agent.name}': capacity has {len(agent.capacity)} values, "
                f"its arm has {count} joints",
                "give one value for all joints, or one per joint from base to tool",
            )
            continue
        loaded[agent.name] = entry
    errors.raise_if_any()
    return loaded


def chain_joints(entry: LoadedAgent, tcp: str) -> tuple[str, ...]:
    """The joints whose fatigue enters V for this TCP: a robot's arm, a human's arm alone.

    For a human the chain from the waist to a hand also crosses the torso; the paper averages
    eq. (6) over the arm that holds the load only, so the torso joints are left out.
    """
    chain = entry.model.chain(tcp)
    names = tuple(j.name for j in chain.joints if not j.prismatic)
    if entry.agent.kind == "human":
        arm = set(ARM_JOINTS.get("left", ())) | set(ARM_JOINTS.get("right", ()))
        kept = tuple(n for n in names if n in arm)
        return kept or names
    return names
