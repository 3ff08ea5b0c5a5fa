"""A level of the objective, as the solver proves it and the plan file keeps it.

Defined here, below both, so that the solver's answer and the plan model share one definition
while a plan's verifier still loads nothing of the solver.
"""

from __future__ import annotations

from compiler.base.choices import Objective
from compiler.base.models import Model


class ObjectiveLevel(Model):
    """One level of the objective: its value, the bound proven on it, and whether it is optimal."""

    name: Objective
    value: float
    bound: float | None
    """Proven bound on this level given the levels before it (None: none proven)."""
    gap: float | None
    """(value - bound) / value; 0 when proven optimal."""
    optimal: bool
