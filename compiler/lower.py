"""Syntax trees to a validated `Spec`: imports, names, units and every semantic check.

Lowering never stops at the first mistake: each check records a diagnostic and carries on with a
placeholder, so a user fixing a spec sees all of its errors in one run. The AND/OR checks that need
the whole graph (coverage, disjoint children, cycles) run in `graph.build_graph`, which
`load_spec` calls before it returns.
"""

from __future__ import annotations

import hashlib
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lark import Token, Tree

from compiler.base.defaults import HUMAN_LIFT_LIMIT
from compiler.base.diagnostics import Collector, Diagnostic, SpecError, did_you_mean
from compiler.base.resources import robots_dir, specs_dir
from compiler.base.safe_read import SPEC_LIMIT, ReadError, read_bytes
from compiler.base.units import UNITS, convert, expected_words
from compiler.graph import build_graph
from compiler.parse import AGENT_FIELDS, SETTING_NAMES, bidi_warnings, parse_bytes, span_of
from compiler.spec import (
    FORCE_SKILLS,
    SKILLS,
    Agent,
    AgentFields,
    AgentKind,
    AgentType,
    Assembly,
    Body,
    Feed,
    Join,
    ParallelStep,
    Part,
    Placement,
    Pose,
    Settings,
    SkillUse,
    Span,
    Spec,
    SpecWarning,
    Step,
    Task,
    TaskStep,
    Threshold,
    TogetherStep,
    Weights,
)

KINDS = ("pose", "part", "agent type", "agent", "subassembly", "task")

MAX_SAMPLES = 10_000
"""Points N of eq. (2) on one sphere: 10,000 take a human index (both hands) about 6 s and
300 MB, the Panda's 2.5 s (measured; 100,000 ran for many minutes an index)."""
MIN_STEP = math.radians(1.0)
"""The finest turn about the tool's z axis: 360 attempts a point (0.01 deg made 36,000, and a
MemoryError)."""
MAX_ATTEMPTS = 60_000
"""samples x turns per index: 10,000 points at the default 60 deg, or 1,000 at 6 deg (a human
index: about 6 s and 320 MB each, measured)."""
MAX_SEED = 2**31 - 1
"""CP-SAT's random_seed is a 32-bit integer; the sampling seed is hashed and takes any."""


def _turns(step: float) -> int:
    """Attempts per point at this step (compiler.dexterity.turns, without importing numpy)."""
    return max(1, math.ceil(2.0 * math.pi / step - 1e-9))


@dataclass
class _Module:
    path: Path
    display: str
    data: bytes
    tree: Tree


@dataclass
class _Names:
    """Every declared name by kind, with its first span, to tell 'unknown' from 'wrong kind'."""

    by_kind: dict[str, dict[str, Span]] = field(default_factory=lambda: {k: {} for k in KINDS})

    def declare(self, kind: str, name: str, span: Span, errors: Collector) -> bool:
        table = self.by_kind[kind]
        if name in table:
            errors.error(
                span,
                f"{kind} '{name}' is declared twice",
                f"rename one of them; {kind} names must be unique",
                notes=[(table[name], "first declared here")],
            )
            return False
        table[name] = span
        return True

    def kind_of(self, name: str) -> str | None:
        for kind, table in self.by_kind.items():
            if name in table:
                return kind
        return None

    def check(self, name: str, span: Span, kinds: tuple[str, ...], errors: Collector) -> bool:
        if any(name in self.by_kind[k] for k in kinds):
            return True
        wanted = " or ".join(kinds)
        other = self.kind_of(name)
        if other is not None:
            errors.error(
                span, f"'{name}' is {_article(other)} {other}, not {_article(wanted)} {wanted}"
            )
        else:
            candidates: list[str] = []
            for kind in kinds:
                candidates.extend(self.by_kind[kind])
            errors.error(span, f"unknown {wanted} '{name}'", did_you_mean(name, candidates))
        return False


def _article(word: str) -> str:
    return "an" if word[0] in "aeiou" else "a"


def _display(path: Path) -> str:
    try:
        return os.path.relpath(path)
    except ValueError:
        return str(path)


def _near_or_absolute(path: Path) -> str:
    """Relative to the working directory when below it, else absolute (no `../../..`)."""
    shown = _display(path)
    return str(path) if shown == ".." or shown.startswith(("../", "..\\")) else shown


def _string(token: Token) -> str:
    body = str(token)[1:-1]
    return body.replace('\\"', '"').replace("\\\\", "\\")


def _resolve_import(name: str, importer: Path) -> list[Path]:
    """Candidate files for `import "name"`, in the order they are tried."""
    plain = "/" not in name and "\\" not in name and not name.endswith(".asm")
    relative = importer.parent / (name if name.endswith(".asm") else name + ".asm")
    if plain:
        return [specs_dir() / f"{name}.asm", relative]
    return [importer.parent / name if name.endswith(".asm") else relative]


def real_path(path: str | os.PathLike[str]) -> Path:
    """The path with every symbolic link resolved; a loop is left for the open to report.

    (`Path.resolve` raises RuntimeError on a loop in Python 3.11; `os.path.realpath` does not.)
    """
    return Path(os.path.realpath(path))


def _within(path: Path, root: Path) -> bool:
    return path == root or root in path.parents


def import_roots(main: Path, include: Iterable[str | os.PathLike[str]] = ()) -> tuple[Path, ...]:
    """The folders a spec may import from: its own (and below), the shipped specs, --include."""
    roots = [real_path(main).parent, real_path(specs_dir())]
    roots.extend(real_path(folder) for folder in include)
    return tuple(dict.fromkeys(roots))


def resolve_urdf(name: str, file: str) -> Path:
    """`urdf "name"`: robots/name.urdf of the project, else a path relative to the spec file."""
    plain = "/" not in name and "\\" not in name and not name.endswith(".urdf")
    if plain:
        shipped = robots_dir() / f"{name}.urdf"
        if shipped.exists():
            return shipped
    return real_path(real_path(file).parent / name)


class _Loader:
    def __init__(self, errors: Collector, roots: tuple[Path, ...]) -> None:
        self.errors = errors
        self.roots = roots
        self.modules: list[_Module] = []
        self.texts: dict[str, str] = {}
        """Every file read, by its display name: the excerpts of diagnostics come from here."""
        self._loaded: set[Path] = set()

    def load(self, path: Path, display: str, stack: tuple[Path, ...], at: Span | None,
             name: str = "", data: bytes | None = None) -> None:
        """Read, parse and follow the imports of one file (`at`: the import naming it; `data`:
        its bytes when they come from standard input)."""
        resolved = real_path(path)
        if at is not None and not any(_within(resolved, root) for root in self.roots):
            self.refuse(name, resolved, at)  # checked on the very path that would be read
            return
        if resolved in stack:
            assert at is not None
            cycle = stack[stack.index(resolved) :] + (resolved,)
            chain = " -> ".join(_display(p) for p in cycle)
            self.errors.error(at, f"import cycle: {chain}", "remove one of the imports")
            return
        if resolved in self._loaded:
            return
        try:
            if data is None:
                data = read_bytes(resolved, limit=SPEC_LIMIT, what="a spec")
        except ReadError as exc:
            if at is None:
                raise
            self.errors.error(at, f"cannot read '{display}': {exc.reason}")
            return
        self._loaded.add(resolved)
        text = data.decode("utf-8", errors="replace")
        self.texts[display] = text
        self.errors.diagnostics.extend(bidi_warnings(text, display))
        try:
            tree = parse_bytes(data, display)
        except SpecError as err:
            self.errors.diagnostics.extend(err.diagnostics)
            return
        for item in tree.children:
            if isinstance(item, Tree) and item.data == "import_decl":
                token = item.children[0]
                assert isinstance(token, Token)
                name = _string(token)
                span = span_of(token, display)
                candidates = _resolve_import(name, resolved)
                found = next((c for c in candidates if os.path.lexists(c)), None)
                if found is None:
                    tried = ", ".join(_display(c) for c in candidates)
                    self.errors.error(span, f"cannot find module '{name}'", f"looked for {tried}")
                    continue
                self.load(found, _display(found), stack + (resolved,), span, name)
        self.modules.append(_Module(resolved, display, data, tree))

    def refuse(self, name: str, resolved: Path, span: Span) -> None:
        """An import outside the allowed folders: said without reading a byte of the file."""
        where = _near_or_absolute(resolved)
        folders = ", ".join(_near_or_absolute(root) for root in self.roots)
        self.errors.error(
            span,
            f"cannot import '{name}': {where} is outside the folders this spec may import from",
            f"a spec imports from its own folder and below, the shipped specs and the folders "
            f"given with --include ({folders})",
        )


class _Lowerer:
    def __init__(self, errors: Collector, modules: list[_Module]) -> None:
        self.errors = errors
        self.modules = modules
        self.names = _Names()
        self.texts = {m.display: m.data.decode("utf-8", errors="replace") for m in modules}

    # -- small helpers -------------------------------------------------------------------------

    def quantity(self, tree: Tree, file: str, expected: tuple[str, ...], what: str) -> float | None:
        number = tree.children[0]
        assert isinstance(number, Token)
        unit = _unit(tree)
        span = span_of(tree, file)
        value = float(number)
        if not math.isfinite(value) or abs(value) > 1e12:
            self.errors.error(span, f"the number {number} is too large for {what}")
            return None
        result = convert(value, unit, expected)
        if result is None:
            assert unit is not None
            dimension = UNITS[unit][0]
            self.errors.error(
                span,
                f"{what} expects {expected_words(expected)}, "
                f"found '{unit}' ({_article(dimension)} {dimension})",
            )
            return None
        return result

    def positive(self, value: float | None, span: Span, what: str, zero_ok: bool = False) -> None:
        if value is None:
            return
        if value < 0 or (value == 0 and not zero_ok):
            bound = "zero or more" if zero_ok else "more than zero"
            self.errors.error(span, f"{what} must be {bound}")

    def vec(self, tree: Tree, file: str, what: str) -> tuple[float, float, float]:
        values = [self.quantity(q, file, ("length",), what) for q in _trees(tree.children)]
        x, y, z = (v if v is not None else 0.0 for v in values)
        return (x, y, z)

    def placement(self, vec: Tree, orientations: list[Tree], file: str, what: str) -> Placement:
        position = self.vec(vec, file, what)
        rpy = (0.0, 0.0, 0.0)
        seen: dict[str, Span] = {}
        for orient in orientations:
            span = span_of(orient, file)
            if orient.data in seen or (seen and orient.data != next(iter(seen))):
                self.errors.error(
                    span,
                    f"{what} has its orientation given twice",
                    "give either `rpy (r, p, y)` or `yaw a`, once",
                )
                continue
            seen[orient.data] = span
            if orient.data == "rpy":
                angles = [
                    self.quantity(q, file, ("angle",), "rpy")
                    for q in _trees(_trees(orient.children)[0].children)
                ]
                r, p, y = (a if a is not None else 0.0 for a in angles)
                rpy = (r, p, y)
            else:
                yaw = self.quantity(_trees(orient.children)[0], file, ("angle",), "yaw")
                rpy = (0.0, 0.0, yaw or 0.0)
        return Placement(position=position, rpy=rpy, span=span_of(vec, file))

    # -- declarations --------------------------------------------------------------------------

    def declare_all(self) -> None:
        for module in self.modules:
            for item in _trees(module.tree.children):
                name_token = _first_name(item)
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
            for item in _trees(module.tree.children):
                if item.data != "assembly_decl":
                    continue
                for join in _trees(item.children):
                    if join.data == "join":
                        makes = _tokens(join.children)[-1]
                        table = self.names.by_kind["subassembly"]
                        if str(makes) not in table and str(makes) not in self.names.by_kind["part"]:
                            table[str(makes)] = span_of(makes, module.display)

    def lower(self) -> Spec:
        self.declare_all()
        poses: dict[str, Pose] = {}
        parts: dict[str, Part] = {}
        types: dict[str, AgentType] = {}
        agent_trees: list[tuple[Tree, str]] = []
        assemblies: list[tuple[Tree, str]] = []
        settings_trees: list[tuple[Tree, str]] = []
        main = self.modules[-1]
        for module in self.modules:
            file = module.display
            for item in _trees(module.tree.children):
                if item.data == "pose_decl":
                    pose = self.pose(item, file)
                    poses.setdefault(pose.name, pose)
                elif item.data == "part_decl":
                    part = self.part(item, file)
                    if part is not None:
                        parts.setdefault(part.name, part)
                elif item.data == "type_decl":
                    agent_type = self.agent_type(item, file)
                    types.setdefault(agent_type.name, agent_type)
                elif item.data == "agent_decl":
                    agent_trees.append((item, file))
                elif item.data == "assembly_decl":
                    assemblies.append((item, file))
                elif item.data == "settings_decl":
                    if module is not main:
                        self.errors.error(
                            span_of(item, file),
                            "settings belong in the main spec, not in an imported module",
                        )
                    settings_trees.append((item, file))
        agents: dict[str, Agent] = {}
        for tree, file in agent_trees:
            agent = self.agent(tree, file, types)
            if agent is not None:
                agents.setdefault(agent.name, agent)
        main_span = Span(file=main.display, line=1, column=1, end_line=1, end_column=2)
        # A file without an assembly is a module (agent types, a shared cell): it is checked on
        # its own terms and has an empty AND/OR graph. An assembly needs a team.
        if assemblies and not agent_trees:
            tree, file = assemblies[0]
            self.errors.error(
                span_of(_tokens(tree.children)[0], file),
                f"no agent is declared to do the assembly '{_tokens(tree.children)[0]}'",
                "add `agent NAME : TYPE { base (x, y, z) }`, or import a cell that has agents",
            )
        for tree, file in assemblies[1:]:
            self.errors.error(
                span_of(tree, file),
                "a spec has exactly one assembly",
                notes=[(span_of(assemblies[0][0], assemblies[0][1]), "the first assembly is here")],
            )
        for tree, file in settings_trees[1:]:
            self.errors.error(span_of(tree, file), "settings are given twice")
        settings = self.settings(*settings_trees[0]) if settings_trees else Settings()
        assembly = (
            self.assembly(*assemblies[0])
            if assemblies
            else Assembly(name="", feeds=(), joins=(), span=main_span)
        )
        self.errors.raise_if_any()
        digest = hashlib.sha256()
        for module in reversed(self.modules):
            digest.update(module.data)
        return Spec(
            path=main.display,
            sha256=digest.hexdigest(),
            files=tuple(m.display for m in reversed(self.modules)),
            poses=poses,
            parts=parts,
            types=types,
            agents=agents,
            assembly=assembly,
            settings=settings,
            warnings=tuple(
                SpecWarning(span=d.span, message=d.message, hints=d.hints)
                for d in sorted(self.errors.warnings, key=Diagnostic.sort_key)
            ),
        )

    def pose(self, tree: Tree, file: str) -> Pose:
        name = _tokens(tree.children)[0]
        vec, *orients = _trees(tree.children)
        placement = self.placement(vec, orients, file, f"pose '{name}'")
        return Pose(
            name=str(name), placement=placement, oriented=bool(orients), span=span_of(tree, file)
        )

    def part(self, tree: Tree, file: str) -> Part | None:
        tokens = _tokens(tree.children)
        name = tokens[0]
        label = _string(tokens[1]) if len(tokens) > 1 else None
        masses = [f for f in _trees(tree.children) if f.data == "part_field"]
        span = span_of(tree, file)
        if not masses:
            self.errors.error(
                span_of(name, file), f"part '{name}' has no mass", "add `{ mass 1.2 kg }`"
            )
            return None
        for extra in masses[1:]:
            self.errors.error(span_of(extra, file), f"part '{name}' has its mass given twice")
        quantity = _trees(masses[0].children)[0]
        mass = self.quantity(quantity, file, ("mass",), "mass")
        self.positive(mass, span_of(quantity, file), "a part's mass")
        return Part(name=str(name), label=label, mass=mass or 0.0, span=span)

    def agent_type(self, tree: Tree, file: str) -> AgentType:
        kind_token, name = _tokens(tree.children)[:2]
        kind: AgentKind = "robot" if kind_token.type == "ROBOT" else "human"
        fields = self.agent_fields(_trees(tree.children), file, kind, str(name))
        return AgentType(name=str(name), kind=kind, fields=fields, span=span_of(tree, file))

    def agent_fields(
        self, trees: list[Tree], file: str, kind: str | None, owner: str
    ) -> AgentFields:
        values: dict[str, Any] = {}
        spans: dict[str, Span] = {}
        for f in trees:
            span = span_of(f, file)
            if f.data in spans:
                self.errors.error(
                    span,
                    f"field '{f.data}' is given twice for '{owner}'",
                    notes=[(spans[f.data], "first given here")],
                )
                continue
            spans[f.data] = span
            subtrees = _trees(f.children)
            tokens = _tokens(f.children)
            if f.data == "urdf":
                values["urdf"] = _string(tokens[0])
            elif f.data == "body":
                if kind == "robot":
                    self.errors.error(span, "`body` is for humans; a robot's model is its urdf")
                height = self.quantity(subtrees[0], file, ("length",), "body height")
                mass = self.quantity(subtrees[1], file, ("mass",), "body mass")
                if height is not None and not 1.0 <= height <= 2.3:
                    self.errors.error(
                        span_of(subtrees[0], file), "body height must be between 1.0 m and 2.3 m"
                    )
                if mass is not None and not 30.0 <= mass <= 200.0:
                    self.errors.error(
                        span_of(subtrees[1], file), "body mass must be between 30 kg and 200 kg"
                    )
                values["body"] = Body(height=height or 1.75, mass=mass or 75.0)
            elif f.data == "base":
                values["base"] = self.placement(subtrees[0], subtrees[1:], file, "base")
                spans["base"] = span
            elif f.data == "tcp":
                values["tcp"] = tuple(str(t) for t in tokens)
                if len(tokens) > 2:
                    self.errors.error(span, "tcp takes one frame, or two (left and right hand)")
            elif f.data == "skills":
                values["skills"] = self.skills(tokens, file)
            elif f.data == "capacity":
                capacity = [self.quantity(q, file, ("number",), "capacity") for q in subtrees]
                for q, value in zip(subtrees, capacity, strict=True):
                    self.positive(value, span_of(q, file), "capacity")
                values["capacity"] = tuple(c if c is not None else 1.0 for c in capacity)
            elif f.data == "recovery":
                recovery = self.quantity(subtrees[0], file, ("number", "torque"), "recovery")
                self.positive(recovery, span, "recovery", zero_ok=True)
                values["recovery"] = recovery if recovery is not None else 1.0
            elif f.data == "threshold":
                values["threshold"] = self.threshold(subtrees[0], file)
            elif f.data == "weights":
                values["weights"] = self.weights(subtrees, file)
            elif f.data == "payload":
                payload = self.quantity(subtrees[0], file, ("mass",), "payload")
                self.positive(payload, span_of(subtrees[0], file), "payload")
                values["payload"] = payload
        return AgentFields(**values, spans=spans)

    def skills(self, tokens: list[Token], file: str) -> tuple[str, ...]:
        names = [str(t) for t in tokens]
        if names == ["all"]:
            return SKILLS
        found: list[str] = []
        for token in tokens:
            name = str(token)
            if name == "all":
                self.errors.error(span_of(token, file), "`all` stands alone: `skills all`")
            elif name not in SKILLS:
                self.errors.error(
                    span_of(token, file),
                    f"unknown skill '{name}'",
                    did_you_mean(name, SKILLS) or "skills: " + ", ".join(SKILLS),
                )
            elif name in found:
                self.errors.error(span_of(token, file), f"skill '{name}' is listed twice")
            else:
                found.append(name)
        return tuple(found)

    def threshold(self, tree: Tree, file: str) -> Threshold:
        unit = _unit(tree)
        value = self.quantity(tree, file, ("torque", "ratio"), "threshold")
        span = span_of(tree, file)
        self.positive(value, span, "threshold", zero_ok=True)
        if unit == "%":
            if value is not None and value > 1.0:
                self.errors.error(span, "a threshold in % must be at most 100 %")
            return Threshold(value=value or 0.0, unit="%")
        return Threshold(value=value or 0.0, unit="Nm")

    def weights(self, trees: list[Tree], file: str) -> Weights:
        values: dict[str, float] = {}
        allowed = ("complexity", "dexterity", "effort")
        for weight in trees:
            name = _tokens(weight.children)[0]
            span = span_of(name, file)
            if str(name) not in allowed:
                self.errors.error(
                    span,
                    f"unknown weight '{name}'",
                    did_you_mean(str(name), allowed) or "weights: " + ", ".join(allowed),
                )
                continue
            if str(name) in values:
                self.errors.error(span, f"weight '{name}' is given twice")
                continue
            quantity = _trees(weight.children)[0]
            value = self.quantity(quantity, file, ("number",), f"weight {name}")
            self.positive(value, span_of(quantity, file), f"weight {name}", zero_ok=True)
            values[str(name)] = value if value is not None else 1.0
        return Weights(**values)

    def agent(self, tree: Tree, file: str, types: dict[str, AgentType]) -> Agent | None:
        name, type_name = _tokens(tree.children)[:2]
        span = span_of(tree, file)
        type_span = span_of(type_name, file)
        if not self.names.check(str(type_name), type_span, ("agent type",), self.errors):
            return None
        agent_type = types.get(str(type_name))
        if agent_type is None:
            return None
        kind = agent_type.kind
        own = self.agent_fields(_trees(tree.children), file, kind, str(name))
        base_fields = agent_type.fields
        merged: dict[str, Any] = {}
        spans: dict[str, Span] = dict(base_fields.spans)
        spans.update(own.spans)
        for key in AGENT_FIELDS:
            value = getattr(own, key)
            merged[key] = value if value is not None else getattr(base_fields, key)
        missing = []
        if merged["base"] is None:
            missing.append(("base", "add `base (x, y, z)` to the agent"))
        if merged["skills"] is None:
            missing.append(("skills", "add `skills pickup, place` (or `skills all`)"))
        if merged["capacity"] is None:
            missing.append(("capacity", "add `capacity 100` (endurance, eq. 4)"))
        if kind == "robot" and merged["urdf"] is None:
            missing.append(("urdf", 'add `urdf "panda"` to the agent or its type'))
        for field_name, hint in missing:
            self.errors.error(span_of(name, file), f"agent '{name}' has no {field_name}", hint)
        if missing:
            return None
        urdf_path: str | None = None
        if merged["urdf"] is not None:
            urdf_file = spans["urdf"].file
            urdf_path = str(resolve_urdf(merged["urdf"], urdf_file))
        if kind == "human" and merged["body"] is None and merged["urdf"] is None:
            merged["body"] = Body(height=1.75, mass=75.0)
        return Agent(
            name=str(name),
            type=str(type_name),
            kind=kind,
            urdf=urdf_path,
            body=merged["body"],
            base=merged["base"],
            tcp=merged["tcp"] or (),
            skills=merged["skills"],
            capacity=merged["capacity"],
            recovery=merged["recovery"] if merged["recovery"] is not None else 1.0,
            threshold=merged["threshold"] or Threshold(value=0.0, unit="Nm"),
            weights=merged["weights"] or Weights(),
            payload=merged["payload"] if merged["payload"] is not None or kind == "robot"
            else HUMAN_LIFT_LIMIT,
            spans=spans,
            span=span,
        )

    # -- the assembly --------------------------------------------------------------------------

    def assembly(self, tree: Tree, file: str) -> Assembly:
        name = _tokens(tree.children)[0]
        if str(name) in self.names.by_kind["part"]:
            self.errors.error(
                span_of(name, file), f"'{name}' is a part: the goal must be a subassembly"
            )
        feeds: list[Feed] = []
        joins: list[Join] = []
        feed_count: dict[str, int] = {}
        task_names: dict[str, Span] = {}
        for item in _trees(tree.children):
            if item.data == "feed":
                part = _tokens(item.children)[0]
                part_span = span_of(part, file)
                self.names.check(str(part), part_span, ("part",), self.errors)
                feed_count[str(part)] = feed_count.get(str(part), 0) + 1
                n = feed_count[str(part)]
                task_name = f"feed_{part}" if n == 1 else f"feed_{part}_{n}"
                chain = self.chain(_trees(item.children)[0], file)
                task = Task(name=task_name, chain=chain, named=False, span=span_of(item, file))
                self.task_name(task, task_names)
                feeds.append(
                    Feed(part=str(part), task=task, span=span_of(item, file), part_span=part_span)
                )
            else:
                joins.append(self.join(item, file, task_names))
        return Assembly(
            name=str(name), feeds=tuple(feeds), joins=tuple(joins), span=span_of(name, file)
        )

    def task_name(self, task: Task, seen: dict[str, Span]) -> None:
        if task.name in seen:
            self.errors.error(
                task.span,
                f"task '{task.name}' is declared twice",
                "task names must be unique",
                notes=[(seen[task.name], "first declared here")],
            )
        else:
            seen[task.name] = task.span

    def join(self, tree: Tree, file: str, task_names: dict[str, Span]) -> Join:
        names = _tokens(tree.children)
        children, makes = names[:-1], names[-1]
        steps: list[Step] = []
        for step in _trees(tree.children):
            steps.append(self.step(step, file, task_names))
        if not steps:
            self.errors.error(
                span_of(makes, file),
                f"the join that makes '{makes}' has no steps",
                "add a task: `task NAME: SKILL ...`",
            )
        return Join(
            children=tuple(str(c) for c in children),
            makes=str(makes),
            steps=tuple(steps),
            span=span_of(tree, file),
            child_spans=tuple(span_of(c, file) for c in children),
            makes_span=span_of(makes, file),
        )

    def step(self, tree: Tree, file: str, task_names: dict[str, Span]) -> Step:
        span = span_of(tree, file)
        if tree.data == "task":
            return TaskStep(task=self.task(tree, file, task_names), span=span)
        if tree.data == "together":
            tasks = tuple(self.task(t, file, task_names) for t in _trees(tree.children))
            if len(tasks) < 2:
                self.errors.error(
                    span,
                    f"together needs at least two tasks, found {len(tasks)}",
                    "tasks in a together run at once on different agents",
                )
            return TogetherStep(tasks=tasks, span=span)
        items: list[TaskStep | TogetherStep] = []
        for item in _trees(tree.children):
            inner = self.step(item, file, task_names)
            assert isinstance(inner, TaskStep | TogetherStep)
            items.append(inner)
        if not items:
            self.errors.error(span, "parallel needs at least one task")
        return ParallelStep(items=tuple(items), span=span)

    def task(self, tree: Tree, file: str, task_names: dict[str, Span]) -> Task:
        tokens = _tokens(tree.children)
        span = span_of(tree, file)
        named = bool(tokens)
        name = str(tokens[0]) if tokens else f"task_{span.line}"
        task = Task(
            name=name,
            chain=self.chain(_trees(tree.children)[0], file),
            named=named,
            span=span_of(tokens[0], file) if tokens else span,
        )
        self.task_name(task, task_names)
        return task

    def chain(self, tree: Tree, file: str) -> tuple[SkillUse, ...]:
        return tuple(self.skill_use(use, file) for use in _trees(tree.children))

    def skill_use(self, tree: Tree, file: str) -> SkillUse:
        skill = _tokens(tree.children)[0]
        span = span_of(tree, file)
        skill_name = str(skill)
        if skill_name not in SKILLS:
            self.errors.error(
                span_of(skill, file),
                f"unknown skill '{skill_name}'",
                did_you_mean(skill_name, SKILLS) or "skills: " + ", ".join(SKILLS),
            )
        values: dict[str, Any] = {}
        spans: dict[str, Span] = {}
        node_kinds = ("part", "subassembly")
        for sub in _trees(tree.children):
            sub_span = span_of(sub, file)
            key = {
                "subject_part": "part",
                "subject_label": "label",
                "relation": "other",
                "at": "pose",
                "for_": "duration",
                "force": "force",
                "load": "load",
                "both_hands": "both_hands",
            }[sub.data]
            if key in spans or (key == "label" and "part" in spans):
                self.errors.error(
                    sub_span,
                    f"{skill_name} has its {sub.data.rstrip('_').replace('both_', 'both ')} "
                    "given twice",
                )
                continue
            spans[key] = sub_span
            tokens = _tokens(sub.children)
            if sub.data == "subject_part":
                values["part"] = str(tokens[0])
                self.names.check(str(tokens[0]), sub_span, node_kinds, self.errors)
            elif sub.data == "subject_label":
                values["label"] = _string(tokens[0])
            elif sub.data == "relation":
                values["relation"] = str(_tokens(_trees(sub.children)[0].children)[0])
                values["other"] = str(tokens[0])
                self.names.check(str(tokens[0]), span_of(tokens[0], file), node_kinds, self.errors)
            elif sub.data == "both_hands":
                values["both_hands"] = True
            elif sub.data == "at":
                values["pose"] = str(tokens[0])
                self.names.check(str(tokens[0]), span_of(tokens[0], file), ("pose",), self.errors)
                if skill_name == "transport":
                    self.errors.error(
                        sub_span,
                        "transport has no pose of its own",
                        "its path runs from the previous pose to the next",
                    )
            else:
                quantity = _trees(sub.children)[0]
                dimension, what = {
                    "for_": ("time", "duration"),
                    "force": ("force", "force"),
                    "load": ("mass", "load"),
                }[sub.data]
                value = self.quantity(quantity, file, (dimension,), what)
                self.positive(value, span_of(quantity, file), what, zero_ok=sub.data != "for_")
                values[key] = value
                if sub.data == "force" and skill_name in SKILLS and skill_name not in FORCE_SKILLS:
                    self.errors.error(
                        sub_span,
                        f"{skill_name} applies no force",
                        "force goes with " + ", ".join(sorted(FORCE_SKILLS)),
                    )
        return SkillUse(skill=skill_name, span=span, spans=spans, **values)

    # -- settings ------------------------------------------------------------------------------

    def settings(self, tree: Tree, file: str) -> Settings:
        values: dict[str, Any] = {}
        spans: dict[str, Span] = {}
        objective: list[str] = []
        choices = {
            "solver": ("cpsat", "astar"),
            "fatigue": ("independent", "accumulated"),
            "effort": ("external", "body"),
            "objective": ("cost", "makespan"),
        }
        in_objective = False
        previous: Tree | None = None
        trees = _trees(tree.children)
        skip: set[int] = set()
        for index, setting in enumerate(trees):
            if index in skip:
                previous = setting
                continue
            span = span_of(setting, file)
            tokens = _tokens(setting.children)
            if setting.data in ("objective_more", "unknown_setting"):
                following = trees[index + 1] if index + 1 < len(trees) else None
                valued = (
                    setting.data == "objective_more"
                    and not (in_objective and str(tokens[0]) in choices["objective"])
                    and following is not None
                    and following.data == "objective_more"
                    and self._only_spaces_between(setting, _tokens(following.children)[0], file)
                )
                if valued:
                    # `solvr cpsat`: a misspelt setting and its value, not two objectives.
                    skip.add(index + 1)
                    in_objective = False
                    self.unknown_setting(tokens[0], file, None)
                elif setting.data == "objective_more" and in_objective:
                    self.objective_word(tokens[0], file, objective)
                else:
                    in_objective = False
                    self.unknown_setting(tokens[0], file, previous)
                previous = setting
                continue
            previous = setting
            in_objective = setting.data == "objective"
            key = setting.data
            if key in spans:
                self.errors.error(
                    span,
                    f"setting '{key.replace('_', ' ')}' is given twice",
                    notes=[(spans[key], "first given here")],
                )
                continue
            spans[key] = span
            if key == "objective":
                self.objective_word(tokens[0], file, objective)
                continue
            if key in choices:
                word = str(tokens[0])
                if word not in choices[key]:
                    self.errors.error(
                        span_of(tokens[0], file),
                        f"unknown {key} '{word}'",
                        did_you_mean(word, choices[key]) or f"{key}: " + " or ".join(choices[key]),
                    )
                    continue
                values[key] = word
                continue
            quantity = _trees(setting.children)[0]
            qspan = span_of(quantity, file)
            if key == "radius":
                value = self.quantity(quantity, file, ("length",), "reach radius")
                self.positive(value, qspan, "reach radius")
                values["reach_radius"] = value
            elif key == "step":
                value = self.quantity(quantity, file, ("angle",), "step")
                self.positive(value, qspan, "step")
                if value is not None and 0 < value < MIN_STEP * (1 - 1e-12):
                    self.errors.error(
                        qspan, "step must be at least 1 deg",
                        f"a step of {math.degrees(value):g} deg tries "
                        f"{_turns(value):,} turns at every point; 1 deg is 360",
                    )
                    value = None
                values["step"] = value
            elif key == "time_limit":
                value = self.quantity(quantity, file, ("time",), "time limit")
                self.positive(value, qspan, "time limit")
                values["time_limit"] = value
            else:
                value = self.quantity(quantity, file, ("number",), key)
                least = 1 if key == "samples" else 0
                if value is not None and (value != int(value) or value < least):
                    self.errors.error(qspan, f"{key} must be a whole number of at least {least}")
                    value = None
                if key == "samples" and value is not None and value > MAX_SAMPLES:
                    self.errors.error(qspan, f"samples must be at most {MAX_SAMPLES:,}")
                    value = None
                if key == "seed" and value is not None and value > MAX_SEED:
                    self.errors.error(
                        qspan, f"seed must be at most {MAX_SEED:,}",
                        "the solver (CP-SAT) takes a 32-bit seed",
                    )
                    value = None
                values[key] = int(value) if value is not None else None
        if objective:
            values["objective"] = tuple(objective)
        clean = {k: v for k, v in values.items() if v is not None}
        settings = Settings(**clean, spans=spans)
        attempts = settings.samples * _turns(settings.step)
        if attempts > MAX_ATTEMPTS and ("samples" in clean or "step" in clean):
            where = spans["step"] if "step" in clean else spans["samples"]
            self.errors.error(
                where,
                f"samples {settings.samples:,} with a step of {math.degrees(settings.step):g} "
                f"deg make {attempts:,} IK attempts per reachability index; at most "
                f"{MAX_ATTEMPTS:,}",
                "fewer samples or a larger step (each index would take minutes and gigabytes)",
            )
        return settings

    def objective_word(self, token: Token, file: str, objective: list[str]) -> None:
        word = str(token)
        allowed = ("cost", "makespan")
        if word not in allowed:
            self.errors.error(
                span_of(token, file),
                f"unknown objective '{word}'",
                did_you_mean(word, allowed) or "objective: cost, makespan (either order)",
            )
        elif word in objective:
            self.errors.error(span_of(token, file), f"objective '{word}' is given twice")
        else:
            objective.append(word)

    def unknown_setting(self, token: Token, file: str, previous: Tree | None) -> None:
        """A word where a setting starts: a misspelt setting, or a unit the language lacks."""
        word = str(token)
        span = span_of(token, file)
        if previous is not None and self._unitless_number_before(previous, token, file):
            self.errors.error(
                span, f"unknown unit '{word}'", "the units are " + " ".join(UNITS)
            )
            return
        self.errors.error(
            span,
            f"unknown setting '{word}'",
            did_you_mean(word, SETTING_NAMES) or "settings: " + ", ".join(SETTING_NAMES),
        )

    def _unitless_number_before(self, previous: Tree, token: Token, file: str) -> bool:
        """True when `previous` ends in a number without unit, and only spaces lead to `token`."""
        last = previous.children[-1] if previous.children else None
        if not isinstance(last, Tree) or last.data != "quantity" or _unit(last) is not None:
            return False
        return self._only_spaces_between(previous, token, file)

    def _only_spaces_between(self, previous: Tree, token: Token, file: str) -> bool:
        """True when only spaces (no comma, no line break) separate `previous` from `token`."""
        end = getattr(previous.meta, "end_pos", None)
        start = token.start_pos
        text = self.texts.get(file, "")
        if end is None or start is None or not 0 <= end <= start <= len(text):
            return False
        return text[end:start].strip(" \t") == ""


def _trees(children: Iterable[object]) -> list[Tree]:
    return [c for c in children if isinstance(c, Tree)]


def _tokens(children: Iterable[object]) -> list[Token]:
    return [c for c in children if isinstance(c, Token)]


def _unit(quantity: Tree) -> str | None:
    units = [c for c in quantity.children if isinstance(c, Tree) and c.data == "unit"]
    return str(units[0].children[0]) if units else None


def _first_name(tree: Tree) -> Token | None:
    for child in tree.children:
        if isinstance(child, Token) and child.type == "NAME":
            return child
    return None


def lower_modules(modules: list[_Module], errors: Collector) -> Spec:
    return _Lowerer(errors, modules).lower()


STDIN = "-"
"""The spec path that means standard input (read once; imports are found from the cwd)."""
STDIN_NAME = "<stdin>"
"""How diagnostics name standard input: `<stdin>:L:C: error: ...`."""
_stdin: list[bytes] = []


def stdin_bytes() -> bytes:
    """Standard input, read on first use and kept: every stage that loads `-` sees one text."""
    if not _stdin:
        import sys

        _stdin.append(sys.stdin.buffer.read(SPEC_LIMIT + 1))
    return _stdin[0]


def load_spec(
    path: str | os.PathLike[str], include: Iterable[str | os.PathLike[str]] = ()
) -> Spec:
    """Parse, import, lower and check a spec file; raise SpecError with every error found.

    `-` is standard input, named `<stdin>` in diagnostics and in the plan; its imports are found
    from the current folder. Imports are read only from the spec's folder and below, the shipped
    specs, and the folders in `include` (the command line's --include), after every symbolic
    link is resolved.
    """
    errors = Collector()
    display = os.fspath(path)
    data = None
    if display == STDIN:
        display, data = STDIN_NAME, stdin_bytes()
        if len(data) > SPEC_LIMIT:
            span = Span(file=display, line=1, column=1, end_line=1, end_column=2)
            raise SpecError([Diagnostic(span, f"cannot read the spec: more than {SPEC_LIMIT} "
                                        "bytes")])
    loader = _Loader(errors, import_roots(Path(display), include))
    try:
        loader.load(Path(display), display, (), None, data=data)
    except ReadError as exc:
        if exc.reason == "no such file":
            raise FileNotFoundError(f"{display}: no such file") from None
        span = Span(file=display, line=1, column=1, end_line=1, end_column=2)
        raise SpecError([Diagnostic(span, f"cannot read the spec: {exc.reason}")]) from None
    try:
        if not loader.modules:
            raise SpecError(errors.diagnostics)
        errors.raise_if_any()
        spec = lower_modules(loader.modules, errors)
        build_graph(spec)
    except SpecError as error:
        combined = SpecError([*error.diagnostics, *errors.warnings])
        combined.sources.update(loader.texts)
        raise combined from None
    return spec
