"""The solver's answers that are not plans: no feasible plan (the spec's fault, said at its
lines) and a search that ran out of its budget (the A* reference's limit).

Light on purpose: the command line recognises them without loading OR-Tools.
"""

from __future__ import annotations

from compiler.base.diagnostics import Diagnostic, SpecError


class NoFeasiblePlan(SpecError):
    """No plan can make the goal: every explanation points at the spec line that causes it."""

    @property
    def explanations(self) -> list[Diagnostic]:
        return self.diagnostics



class SearchLimit(RuntimeError):
    """A* expanded its budget of states without reaching the goal (a limit, not a bug)."""
