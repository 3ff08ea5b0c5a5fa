"""The code lines of the canonical layout: one line per declaration, field, feed, task or step,
and runs of one-line items of one kind aligned as tables.

compiler.language.fmt puts the comments back around these lines; the rules of the layout are in
its docstring.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lark import Token, Tree

INDENT = "  "


@dataclass
class Line:
    depth: int
    text: str
    start: int
    """First source line of the code this line stands for."""
    end: int
    """Last source line of that code."""
    forced_blank: bool = False
    group: str | None = None
    """Lines of one kind that may be aligned with their neighbours as a table."""
    cells: tuple[str, ...] = ()
    closing: bool = False
    """A `}` that ends a block."""


@dataclass
class Source:
    lines: list[str]
    comment_lines: set[int] = field(default_factory=set)

    def blank(self, number: int) -> bool:
        return 1 <= number <= len(self.lines) and not self.lines[number - 1].strip()

    def has_blank(self, first: int, last: int) -> bool:
        """Is any of the source lines first..last (inclusive) blank?"""
        return any(self.blank(n) for n in range(max(first, 1), last + 1))

    def has_comment(self, first: int, last: int) -> bool:
        return any(first <= n <= last for n in self.comment_lines)


def _t(children: list[object]) -> list[Tree]:
    return [c for c in children if isinstance(c, Tree)]


def _k(children: list[object]) -> list[Token]:
    return [c for c in children if isinstance(c, Token)]


def _start(item: Tree | Token) -> int:
    if isinstance(item, Token):
        return item.line or 1
    return item.meta.line if not getattr(item.meta, "empty", True) else 1


def _end(item: Tree | Token) -> int:
    if isinstance(item, Token):
        return item.end_line or item.line or 1
    return item.meta.end_line if not getattr(item.meta, "empty", True) else 1


def _quantity(tree: Tree) -> str:
    number = str(tree.children[0])
    units = [c for c in tree.children if isinstance(c, Tree)]
    return f"{number} {units[0].children[0]}" if units else number


def _vec(tree: Tree) -> str:
    return "(" + ", ".join(_quantity(q) for q in _t(tree.children)) + ")"


def _orient(trees: list[Tree]) -> str:
    out = []
    for orient in trees:
        inner = _t(orient.children)[0]
        out.append(f"rpy {_vec(inner)}" if orient.data == "rpy" else f"yaw {_quantity(inner)}")
    return "".join(" " + o for o in out)


def _agent_field(f: Tree) -> str:
    trees, tokens = _t(f.children), _k(f.children)
    if f.data == "urdf":
        return f"urdf {tokens[0]}"
    if f.data == "body":
        return f"body height {_quantity(trees[0])}, mass {_quantity(trees[1])}"
    if f.data == "base":
        return f"base {_vec(trees[0])}{_orient(trees[1:])}"
    if f.data in ("tcp", "skills"):
        return f"{f.data} " + ", ".join(str(t) for t in tokens)
    if f.data == "capacity":
        values = [_quantity(q) for q in trees]
        bracketed = any(isinstance(c, Token) and str(c) == "[" for c in f.children)
        if len(values) == 1 and not bracketed:
            return f"capacity {values[0]}"
        return "capacity [" + ", ".join(values) + "]"
    if f.data in ("recovery", "threshold", "payload"):
        return f"{f.data} {_quantity(trees[0])}"
    weights = [f"{_k(w.children)[0]} {_quantity(_t(w.children)[0])}" for w in trees]
    return "weights { " + ", ".join(weights) + " }"


def _chain(tree: Tree) -> str:
    uses = []
    for use in _t(tree.children):
        words = [str(_k(use.children)[0])]
        for sub in _t(use.children):
            tokens = _k(sub.children)
            if sub.data in ("subject_part", "subject_label"):
                words.append(str(tokens[0]))
            elif sub.data == "relation":
                words.append(f"{_k(_t(sub.children)[0].children)[0]} {tokens[0]}")
            elif sub.data == "at":
                words.append(f"at {tokens[0]}")
            elif sub.data == "both_hands":
                words.append("both hands")
            else:
                keyword = {"for_": "for", "force": "force", "load": "load"}[sub.data]
                words.append(f"{keyword} {_quantity(_t(sub.children)[0])}")
        uses.append(" ".join(words))
    return ", ".join(uses)


_QUANTITY_SETTINGS = {"radius": "reach radius", "time_limit": "time limit", "samples": "samples",
                      "step": "step", "seed": "seed"}
"""The settings whose value is a quantity, by grammar rule, as they are written."""


def _setting(s: Tree) -> str:
    tokens, trees = _k(s.children), _t(s.children)
    written = _QUANTITY_SETTINGS.get(s.data)
    if written is not None:
        return f"{written} {_quantity(trees[0])}"
    if s.data in ("objective_more", "map_more"):
        return str(tokens[0])
    if s.data == "unknown_setting":
        return f"{tokens[0]} {_quantity(trees[0])}"
    return f"{s.data} {tokens[0]}"


_ALIGNED = {
    "pose": lambda cells, widths: (
        f"pose {cells[0].ljust(widths[0])} = ("
        + ", ".join(c.rjust(w) for c, w in zip(cells[1:4], widths[1:4], strict=True))
        + ")"
        + cells[4]
    ),
    "part": lambda cells, widths: (
        f"part {cells[0].ljust(widths[0])}"
        + (f" {cells[1].ljust(widths[1])}" if widths[1] else "")
        + f" {cells[2]}"
    ),
    "agent": lambda cells, widths: (
        f"agent {cells[0].ljust(widths[0])} : {cells[1].ljust(widths[1])} {cells[2]}"
    ),
    "head": lambda cells, widths: f"{cells[0].ljust(widths[0])} {cells[1]}",
}
"""How each kind of table row is written, given its cells and the widths of the columns."""


class Formatter:
    def __init__(self, source: Source) -> None:
        self.source = source
        self.lines: list[Line] = []

    def emit(
        self,
        depth: int,
        text: str,
        start: int,
        end: int,
        *,
        forced_blank: bool = False,
        group: str | None = None,
        cells: tuple[str, ...] = (),
        closing: bool = False,
    ) -> None:
        self.lines.append(Line(depth, text, start, end, forced_blank, group, cells, closing))

    def block(
        self,
        depth: int,
        item: Tree,
        head: str,
        body: list[tuple[str, int, int]],
        inline_one: bool = True,
        group: tuple[str, tuple[str, ...]] | None = None,
    ) -> None:
        """A `head { ... }` block: on one line when it has one entry and no comment inside."""
        start, end = _start(item), _end(item)
        if not body:
            self.emit(depth, f"{head} {{ }}", start, end)
            return
        if inline_one and len(body) == 1 and not self.source.has_comment(start + 1, end):
            kind, cells = group if group else (None, ())
            self.emit(
                depth,
                f"{head} {{ {body[0][0]} }}",
                start,
                end,
                group=kind,
                cells=cells + (f"{{ {body[0][0]} }}",) if kind else (),
            )
            return
        self.emit(depth, f"{head} {{", start, start)
        for text, first, last in body:
            self.emit(depth + 1, text, first, last)
        self.emit(depth, "}", end, end, closing=True)

    def item(self, item: Tree) -> None:
        """One top-level declaration."""
        tokens, trees = _k(item.children), _t(item.children)
        start, end = _start(item), _end(item)
        if item.data == "import_decl":
            self.emit(0, f"import {tokens[0]}", start, end)
        elif item.data == "pose_decl":
            vec = [_quantity(q) for q in _t(trees[0].children)]
            cells = (str(tokens[0]), *vec, _orient(trees[1:]))
            text = f"pose {tokens[0]} = {_vec(trees[0])}{_orient(trees[1:])}"
            self.emit(0, text, start, end, group="pose", cells=cells)
        elif item.data == "part_decl":
            label = str(tokens[1]) if len(tokens) > 1 else ""
            body = [(f"mass {_quantity(_t(f.children)[0])}", _start(f), _end(f)) for f in trees]
            head = f"part {tokens[0]}" + (f" {label}" if label else "")
            group = ("part", (str(tokens[0]), label))
            self.block(0, item, head, body, group=group)
        elif item.data in ("type_decl", "agent_decl"):
            body = [(_agent_field(f), _start(f), _end(f)) for f in trees]
            if item.data == "type_decl":
                head = f"{tokens[0]} {tokens[1]}"
                self.block(0, item, head, body, inline_one=False)
            else:
                head = f"agent {tokens[0]} : {tokens[1]}"
                group = ("agent", (str(tokens[0]), str(tokens[1])))
                self.block(0, item, head, body, group=group)
        elif item.data == "settings_decl":
            self.block(0, item, "settings", settings_lines(trees), inline_one=False)
        elif item.data == "assembly_decl":
            self.emit(0, f"assembly {tokens[0]} {{", start, start)
            previous = None
            for sub in trees:
                gap = previous is not None and previous != sub.data
                if sub.data == "feed":
                    part = str(_k(sub.children)[0])
                    chain = _chain(_t(sub.children)[0])
                    self.emit(
                        1,
                        f"feed {part}: {chain}",
                        _start(sub),
                        _end(sub),
                        forced_blank=gap,
                        group="head",
                        cells=(f"feed {part}:", chain),
                    )
                else:
                    self.join(sub, gap)
                previous = sub.data
            self.emit(0, "}", end, end, closing=True)

    def join(self, tree: Tree, forced_blank: bool) -> None:
        names = [str(t) for t in _k(tree.children)]
        head = f"join {', '.join(names[:-1])} -> {names[-1]} {{"
        start = _start(tree)
        self.emit(1, head, start, start, forced_blank=forced_blank)
        for step in _t(tree.children):
            self.step(step, 2)
        self.emit(1, "}", _end(tree), _end(tree), closing=True)

    def step(self, step: Tree, depth: int) -> None:
        start, end = _start(step), _end(step)
        if step.data == "task":
            names = _k(step.children)
            head = f"task {names[0]}:" if names else "task:"
            chain = _chain(_t(step.children)[0])
            self.emit(depth, f"{head} {chain}", start, end, group="head", cells=(head, chain))
            return
        self.emit(depth, f"{step.data} {{", start, start)
        for inner in _t(step.children):
            self.step(inner, depth + 1)
        self.emit(depth, "}", end, end, closing=True)


def settings_lines(trees: list[Tree]) -> list[tuple[str, int, int]]:
    """Settings by source line: those written on one line stay on one line.

    A bare name after `objective ...` continues the objective (`objective cost, makespan`), so it
    joins that line wherever it was written; a bare file name after `map ...` likewise.
    """
    lines: list[tuple[str, int, int]] = []
    previous: str | None = None
    for setting in trees:
        text, start, end = _setting(setting), _start(setting), _end(setting)
        continues_objective = (setting.data == "objective_more" and previous in (
            "objective",
            "objective_more",
        )) or (setting.data == "map_more" and previous in ("map", "map_more"))
        if lines and (continues_objective or start == lines[-1][2]):
            lines[-1] = (f"{lines[-1][0]}, {text}", lines[-1][1], end)
        else:
            lines.append((text, start, end))
        if setting.data in ("objective", "map") or continues_objective:
            previous = setting.data
        else:
            previous = None
    return lines


def spans_lines(lines: list[Line], index: int) -> bool:
    """Whether the item written from `lines[index]` on takes several lines (it opens a block)."""
    return lines[index].text.endswith("{")


def align(lines: list[Line], source: Source) -> None:
    """Write runs of consecutive one-line items of one kind as tables."""
    run: list[Line] = []

    def flush() -> None:
        if len(run) > 1:
            width = max(len(line.cells) for line in run)
            widths = [max(len(line.cells[i]) for line in run) for i in range(width)]
            for line in run:
                line.text = _ALIGNED[line.group or ""](line.cells, widths)
        run.clear()

    for index, line in enumerate(lines):
        joins = (
            run
            and line.group is not None
            and line.group == run[-1].group
            and line.depth == run[-1].depth
            and lines[index - 1] is run[-1]
            and not line.forced_blank
            and not source.has_blank(run[-1].end + 1, line.start - 1)
        )
        if not joins:
            flush()
        if line.group is not None:
            run.append(line)
    flush()


def source_lines(text: str) -> list[str]:
    """Source lines as the parser counts them: only `\n` ends a line."""
    lines = [line.rstrip("\r") for line in text.split("\n")]
    return lines[:-1] if lines and lines[-1] == "" else lines

