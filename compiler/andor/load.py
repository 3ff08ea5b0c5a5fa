"""A spec read, lowered and its AND/OR graph checked, in one pass: where every command starts.

The graph is built once, here, and handed on: a spec is not valid until its graph is, and no
later stage builds it again.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass

from compiler.andor.graph import AndOrGraph, build_graph
from compiler.language.lower import read_spec
from compiler.language.spec import Spec


@dataclass(frozen=True)
class Loaded:
    """A valid spec and its AND/OR graph (empty for a module)."""

    spec: Spec
    graph: AndOrGraph


def load(path: str | os.PathLike[str], include: Iterable[str | os.PathLike[str]] = ()) -> Loaded:
    """Parse, import, lower and check a spec and its graph; SpecError with every error found.

    `include`: folders besides the spec's own that its imports may come from (--include)."""
    spec, graph = read_spec(path, include, build_graph)
    return Loaded(spec, graph)


def load_spec(
    path: str | os.PathLike[str], include: Iterable[str | os.PathLike[str]] = ()
) -> Spec:
    """The valid spec of a file (its graph checked, then dropped); SpecError otherwise."""
    return load(path, include).spec
