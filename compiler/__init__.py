"""rolecast's compiler: .asm spec -> AND/OR graph -> cost table (eq. 7) -> allocation plan.

The public API is small on purpose: `load_spec` gives a validated Spec (raising SpecError with
every diagnostic), `build_graph` its AND/OR graph. Later stages import from their own modules.
The names are loaded on first use, so `rolecast --help` and the dashboard do not pay for the
parser and the spec models before they need them.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_EXPORTS = {
    "AndOrGraph": "compiler.andor.graph",
    "build_graph": "compiler.andor.graph",
    "Diagnostic": "compiler.base.diagnostics",
    "SpecError": "compiler.base.diagnostics",
    "load_spec": "compiler.andor.load",
}

if TYPE_CHECKING:
    from compiler.andor.graph import AndOrGraph, build_graph
    from compiler.andor.load import load_spec
    from compiler.base.diagnostics import Diagnostic, SpecError


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'compiler' has no attribute {name!r}")


__all__ = ["AndOrGraph", "Diagnostic", "SpecError", "build_graph", "load_spec", "__version__"]
