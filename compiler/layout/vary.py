"""The candidate base placements of `rolecast layout --vary AGENT.base x=A:B:STEP ...`.

A candidate moves one agent's base: `x`, `y`, `z` in m in the world frame, `yaw` in deg about
the world's z axis (the language's own units for a base); what is not varied keeps the spec's
value. The candidates are the grid of every combination, in the order the coordinates are
given, each range from A to B inclusive.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from compiler.language.spec import Spec

COORDINATES = ("x", "y", "z", "yaw")
MAX_CANDIDATES = 10_000
"""More placements than this is a mistake in a range, not a layout search."""


class VaryError(ValueError):
    """A --vary that cannot be read, in words."""


@dataclass(frozen=True)
class Axis:
    """One varied coordinate and its values (m, or deg for yaw)."""

    name: str
    values: tuple[float, ...]


@dataclass(frozen=True)
class Vary:
    agent: str
    axes: tuple[Axis, ...]
    own: tuple[tuple[str, float], ...] = ()
    """The spec's own value of each varied coordinate (m, or deg for yaw): where the agent
    stands now, which the heat map marks."""

    def candidates(self) -> list[dict[str, float]]:
        """Every combination of the axes' values, as {coordinate: value}."""
        names = [a.name for a in self.axes]
        return [dict(zip(names, combo, strict=True))
                for combo in itertools.product(*(a.values for a in self.axes))]


def parse_vary(words: list[str], spec: Spec) -> Vary:
    """`AGENT.base x=0.8:1.4:0.05 [y=...] [z=...] [yaw=...]`, checked against the spec."""
    if not words:
        raise VaryError("--vary needs AGENT.base and at least one range, e.g. "
                        "--vary operator.base x=0.8:1.4:0.05")
    head, *ranges = words
    agent, _, field = head.partition(".")
    if field != "base" or not agent:
        raise VaryError(f"--vary {head}: expected AGENT.base (only an agent's base is varied)")
    if agent not in spec.agents:
        raise VaryError(f"--vary {head}: no agent '{agent}' in the spec (its agents: "
                        f"{', '.join(spec.agents)})")
    if not ranges:
        raise VaryError(f"--vary {head}: give at least one range, e.g. x=0.8:1.4:0.05")
    axes: list[Axis] = []
    for text in ranges:
        axis = _axis(text)
        if any(a.name == axis.name for a in axes):
            raise VaryError(f"--vary: {axis.name} is given twice")
        axes.append(axis)
    own = tuple((a.name, round(spec_value(spec, agent, a.name), 9) + 0.0) for a in axes)
    vary = Vary(agent, tuple(axes), own)
    count = math.prod(len(a.values) for a in axes)
    if count > MAX_CANDIDATES:
        raise VaryError(f"--vary: {count} placements; at most {MAX_CANDIDATES:,} (a coarser "
                        "step?)")
    return vary


def _axis(text: str) -> Axis:
    name, equals, span = text.partition("=")
    if not equals or name not in COORDINATES:
        raise VaryError(f"--vary {text}: expected COORDINATE=FROM:TO:STEP with COORDINATE one "
                        f"of {', '.join(COORDINATES)}")
    parts = span.split(":")
    try:
        numbers = [float(p) for p in parts]
    except ValueError:
        numbers = []
    if len(numbers) not in (1, 3) or not all(math.isfinite(v) for v in numbers):
        raise VaryError(f"--vary {text}: expected FROM:TO:STEP (or one value)")
    if len(numbers) == 1:
        return Axis(name, (numbers[0],))
    low, high, step = numbers
    if step <= 0 or high < low:
        raise VaryError(f"--vary {text}: needs FROM <= TO and a STEP more than zero")
    spread = (high - low) / step
    if not math.isfinite(spread) or spread + 1 > MAX_CANDIDATES:
        # Counted before a value is made: 0:1e9:1 would build a billion of them first.
        raise VaryError(f"--vary {text}: more than {MAX_CANDIDATES:,} values (a coarser step?)")
    count = int(math.floor(spread + 1e-9)) + 1
    return Axis(name, tuple(round(low + k * step, 9) + 0.0 for k in range(count)))


def placed(spec: Spec, agent: str, where: dict[str, float]) -> Spec:
    """The spec with the agent's base moved to a candidate placement."""
    entry = spec.agents[agent]
    x, y, z = entry.base.position
    roll, pitch, yaw = entry.base.rpy
    position = (where.get("x", x), where.get("y", y), where.get("z", z))
    rpy = (roll, pitch, math.radians(where["yaw"]) if "yaw" in where else yaw)
    base = entry.base.model_copy(update={"position": position, "rpy": rpy})
    agents = dict(spec.agents)
    agents[agent] = entry.model_copy(update={"base": base})
    return spec.model_copy(update={"agents": agents})


def spec_value(spec: Spec, agent: str, name: str) -> float:
    """The spec's own value of a coordinate (m, or deg for yaw)."""
    base = spec.agents[agent].base
    if name == "yaw":
        return math.degrees(base.rpy[2])
    return float(base.position[COORDINATES.index(name)])
