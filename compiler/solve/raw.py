"""What a search returns before it is put in the units of the spec: integer costs and ticks.

Every solver (compiler.solve.cpsat, compiler.solve.astar) answers with a `RawSolution`;
compiler.solve.api turns it into a `Solution` in seconds and true costs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from compiler.solve.schedule import Schedule


@dataclass
class Level:
    name: str
    """'cost' (integer steps) or 'makespan' (ticks)"""
    value: int
    bound: int | None
    optimal: bool


@dataclass
class RawSolution:
    chosen: list[str]
    schedule: Schedule
    status: str
    levels: list[Level]
    wall_s: float
    method: str
    reproducible: bool
    notes: list[str] = field(default_factory=list)
    """Why the answer is less than a proven, reproducible optimum, in words for the user."""
