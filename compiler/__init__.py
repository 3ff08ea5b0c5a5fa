"""rolecast's compiler: .asm spec -> AND/OR graph -> cost table (eq. 7) -> allocation plan.

The stages are packages in pipeline order (docs/architecture.md); this module is the small,
stable front of them: `load_spec` gives a validated Spec (raising SpecError with every
diagnostic), `load` the spec with its AND/OR graph, `analyse` everything the cost stage knows,
`compile_spec` the whole pipeline, `read_plan` a plan file as the one `Plan` model. The names
are loaded on first use, so `rolecast --help` and the dashboard do not pay for the parser, the
models or the solver before they need them.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from compiler.base.version import __version__

_EXPORTS = {
    "AndOrGraph": "compiler.andor.graph",
    "build_graph": "compiler.andor.graph",
    "Diagnostic": "compiler.base.diagnostics",
    "SpecError": "compiler.base.diagnostics",
    "load": "compiler.andor.load",
    "load_spec": "compiler.andor.load",
    "Analysis": "compiler.cost.analysis",
    "analyse": "compiler.cost.analysis",
    "compile_spec": "compiler.pipeline",
    "Plan": "compiler.plan.model",
    "PlanFileError": "compiler.plan.model",
    "read_plan": "compiler.plan.read",
    "write_plan": "compiler.plan.read",
}

if TYPE_CHECKING:
    from compiler.andor.graph import AndOrGraph, build_graph
    from compiler.andor.load import load, load_spec
    from compiler.base.diagnostics import Diagnostic, SpecError
    from compiler.cost.analysis import Analysis, analyse
    from compiler.pipeline import compile_spec
    from compiler.plan.model import Plan, PlanFileError
    from compiler.plan.read import read_plan, write_plan


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'compiler' has no attribute {name!r}")


__all__ = [
    "Analysis", "AndOrGraph", "Diagnostic", "Plan", "PlanFileError", "SpecError", "__version__",
    "analyse", "build_graph", "compile_spec", "load", "load_spec", "read_plan", "write_plan",
]
