"""Syntax trees to a validated `Spec`: the driver that runs every construct's lowering in order.

Lowering never stops at the first mistake: each check records a diagnostic and carries on with a
placeholder, so a user fixing a spec sees all of its errors in one run. The constructs have a
module each (lower_agents, lower_assembly, lower_settings; values for what they share); this one
declares every name first, then lowers the declarations of every module in import order. The
AND/OR checks that need the whole graph (coverage, disjoint children, cycles) come after, in
compiler.andor, through `read_spec`'s `check`.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

from lark import Tree

from compiler.base.diagnostics import Collector, Diagnostic, Span, SpecError
from compiler.base.safe_read import SPEC_LIMIT, ReadError
from compiler.language.imports import STDIN, STDIN_NAME, Loader, Module, import_roots, stdin_bytes
from compiler.language.lower_agents import AgentLowering
from compiler.language.lower_assembly import AssemblyLowering
from compiler.language.lower_settings import SettingsLowering
from compiler.language.names import Names
from compiler.language.parse import span_of
from compiler.language.spec import (
    Agent,
    AgentType,
    Assembly,
    Part,
    Pose,
    Settings,
    Spec,
    SpecWarning,
)
from compiler.language.values import Lowering, first_name, string_of, tokens_of, trees_of

T = TypeVar("T")


@dataclass
class _Declarations:
    """What the modules declare, gathered in one pass."""

    poses: dict[str, Pose] = field(default_factory=dict)
    parts: dict[str, Part] = field(default_factory=dict)
    types: dict[str, AgentType] = field(default_factory=dict)
    agent_trees: list[tuple[Tree, str]] = field(default_factory=list)
    assemblies: list[tuple[Tree, str]] = field(default_factory=list)
    settings_trees: list[tuple[Tree, str]] = field(default_factory=list)


class SpecLowering(Lowering):
    """The modules of one spec (the main spec last) to one `Spec`."""

    def __init__(self, errors: Collector, modules: list[Module]) -> None:
        texts = {m.display: m.data.decode("utf-8", errors="replace") for m in modules}
        super().__init__(errors, Names(), texts)
        self.modules = modules
        self.agent_lowering = AgentLowering(errors, self.names, texts)
        self.assembly_lowering = AssemblyLowering(errors, self.names, texts)
        self.settings_lowering = SettingsLowering(errors, self.names, texts)

    def declare_all(self) -> None:
        for module in self.modules:
            for item in trees_of(module.tree.children):
                name_token = first_name(item)
                if name_token is None:
                    continue
                kind = {
                    "pose_decl": "pose",
                    "part_decl": "part",
                    "type_decl": "agent type",
                    "agent_decl": "agent",
                }.get(item.data)
                if kind is not None:
                    self.names.declare(
                        kind, str(name_token), span_of(name_token, module.display), self.errors
                    )
        for module in self.modules:
            for item in trees_of(module.tree.children):
                if item.data != "assembly_decl":
                    continue
                for join in trees_of(item.children):
                    if join.data == "join":
                        makes = tokens_of(join.children)[-1]
                        table = self.names.by_kind["subassembly"]
                        if str(makes) not in table and str(makes) not in self.names.by_kind["part"]:
                            table[str(makes)] = span_of(makes, module.display)

    def lower(self) -> Spec:
        self.declare_all()
        found = self._declarations()
        agents: dict[str, Agent] = {}
        for tree, file in found.agent_trees:
            agent = self.agent_lowering.agent(tree, file, found.types)
            if agent is not None:
                agents.setdefault(agent.name, agent)
        main = self.modules[-1]
        self._check_one_each(found)
        settings = (self.settings_lowering.settings(*found.settings_trees[0])
                    if found.settings_trees else Settings())
        assembly = (
            self.assembly_lowering.assembly(*found.assemblies[0])
            if found.assemblies
            else Assembly(name="", feeds=(), joins=(), span=Span.start_of(main.display))
        )
        self.errors.raise_if_any()
        digest = hashlib.sha256()
        for module in reversed(self.modules):
            digest.update(module.data)
        return Spec(
            path=main.display,
            sha256=digest.hexdigest(),
            files=tuple(m.display for m in reversed(self.modules)),
            poses=found.poses, parts=found.parts, types=found.types, agents=agents,
            assembly=assembly, settings=settings,
            warnings=tuple(
                SpecWarning(span=d.span, message=d.message, hints=d.hints)
                for d in sorted(self.errors.warnings, key=Diagnostic.sort_key)
            ),
        )

    def _declarations(self) -> _Declarations:
        """Every declaration of every module, the first of each name kept (a second is an
        error the declaration pass already reported); agents, assemblies and settings are
        lowered once every type is known."""
        found = _Declarations()
        main = self.modules[-1]
        for module in self.modules:
            file = module.display
            for item in trees_of(module.tree.children):
                if item.data == "pose_decl":
                    pose = self.pose(item, file)
                    found.poses.setdefault(pose.name, pose)
                elif item.data == "part_decl":
                    part = self.part(item, file)
                    if part is not None:
                        found.parts.setdefault(part.name, part)
                elif item.data == "type_decl":
                    agent_type = self.agent_lowering.agent_type(item, file)
                    found.types.setdefault(agent_type.name, agent_type)
                elif item.data == "agent_decl":
                    found.agent_trees.append((item, file))
                elif item.data == "assembly_decl":
                    found.assemblies.append((item, file))
                elif item.data == "settings_decl":
                    if module is not main:
                        self.errors.error(
                            span_of(item, file),
                            "settings belong in the main spec, not in an imported module",
                        )
                    found.settings_trees.append((item, file))
        return found

    def _check_one_each(self, found: _Declarations) -> None:
        """One assembly, with a team; one settings block.

        A file without an assembly is a module (agent types, a shared cell): it is checked on
        its own terms and has an empty AND/OR graph. An assembly needs a team."""
        assemblies = found.assemblies
        if assemblies and not found.agent_trees:
            tree, file = assemblies[0]
            self.errors.error(
                span_of(tokens_of(tree.children)[0], file),
                f"no agent is declared to do the assembly '{tokens_of(tree.children)[0]}'",
                "add `agent NAME : TYPE { base (x, y, z) }`, or import a cell that has agents",
            )
        for tree, file in assemblies[1:]:
            self.errors.error(
                span_of(tree, file),
                "a spec has exactly one assembly",
                notes=[(span_of(assemblies[0][0], assemblies[0][1]), "the first assembly is here")],
            )
        for tree, file in found.settings_trees[1:]:
            self.errors.error(span_of(tree, file), "settings are given twice")

    def pose(self, tree: Tree, file: str) -> Pose:
        name = tokens_of(tree.children)[0]
        vec, *orients = trees_of(tree.children)
        placement = self.placement(vec, orients, file, f"pose '{name}'")
        return Pose(
            name=str(name), placement=placement, oriented=bool(orients), span=span_of(tree, file)
        )

    def part(self, tree: Tree, file: str) -> Part | None:
        tokens = tokens_of(tree.children)
        name = tokens[0]
        label = string_of(tokens[1]) if len(tokens) > 1 else None
        masses = [f for f in trees_of(tree.children) if f.data == "part_field"]
        span = span_of(tree, file)
        if not masses:
            self.errors.error(
                span_of(name, file), f"part '{name}' has no mass", "add `{ mass 1.2 kg }`"
            )
            return None
        for extra in masses[1:]:
            self.errors.error(span_of(extra, file), f"part '{name}' has its mass given twice")
        quantity = trees_of(masses[0].children)[0]
        mass = self.quantity(quantity, file, ("mass",), "mass")
        self.positive(mass, span_of(quantity, file), "a part's mass")
        return Part(name=str(name), label=label, mass=mass or 0.0, span=span)


def read_spec(
    path: str | os.PathLike[str],
    include: Iterable[str | os.PathLike[str]],
    check: Callable[[Spec], T],
) -> tuple[Spec, T]:
    """Parse, import and lower a spec file, then `check` it (the AND/OR graph's checks); raise
    SpecError with every error found, the spec's warnings beside them.

    `-` is standard input, named `<stdin>` in diagnostics and in the plan; its imports are found
    from the current folder. Imports are read only from the spec's folder and below, the shipped
    specs, and the folders in `include` (the command line's --include), after every symbolic
    link is resolved. Most callers want compiler.andor.load.load_spec, which checks the graph.
    """
    errors = Collector()
    display = os.fspath(path)
    data = None
    if display == STDIN:
        display, data = STDIN_NAME, stdin_bytes()
        if len(data) > SPEC_LIMIT:
            raise SpecError([Diagnostic(Span.start_of(display), "cannot read the spec: more "
                                        f"than {SPEC_LIMIT} bytes")])
    loader = Loader(errors, import_roots(Path(display), include))
    try:
        loader.load(Path(display), display, (), None, data=data)
    except ReadError as exc:
        if exc.reason == "no such file":
            raise FileNotFoundError(f"{display}: no such file") from None
        raise SpecError([Diagnostic(Span.start_of(display),
                                    f"cannot read the spec: {exc.reason}")]) from None
    try:
        if not loader.modules:
            raise SpecError(errors.diagnostics)
        errors.raise_if_any()
        spec = SpecLowering(errors, loader.modules).lower()
        checked = check(spec)
    except SpecError as error:
        combined = SpecError([*error.diagnostics, *errors.warnings])
        combined.sources.update(loader.texts)
        raise combined from None
    return spec, checked
