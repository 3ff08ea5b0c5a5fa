"""One canonical layout for a spec file, keeping its comments.

The formatter works on one file's syntax tree, not on the lowered Spec, so imports stay imports
and numbers keep the digits and units the author wrote. The layout:

- two spaces of indentation per block; one declaration, field, feed, task or step per line;
  a block with a single field stays on one line (`part A { mass 1 kg }`), a join, `together` or
  `parallel` is always written out;
- settings written on one line stay on one line (`samples 100, step 60 deg`);
- a blank line between top-level declarations of different kinds and around every declaration
  that spans several lines, and between the feeds and the joins of an assembly; any other single
  blank line the author left between two items is kept, more than one becomes one;
- consecutive one-line declarations of one kind are aligned as a table: poses on `=` and on each
  coordinate (numbers right-aligned), parts on the label and `{`, agents on `:` and `{`, and the
  chains of consecutive feeds or tasks; a blank line ends the table;
- a comment on a line of its own stays before the code that followed it; a comment after code
  stays at the end of that code's line, three spaces after it, except that comments the author
  wrote in one column on neighbouring lines stay in that column (moved right only as far as the
  longest of their lines needs).

Formatting is idempotent, and formatting then parsing gives the same Spec (tested on every
shipped file).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lark import Token, Tree

from compiler.parse import comment_start, parse_text

INDENT = "  "
COMMENT_GAP = 3
"""Least number of spaces between code and a comment after it."""


@dataclass
class _Line:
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


@dataclass(frozen=True)
class _Comment:
    line: int
    alone: bool
    text: str
    column: int
    """0-based column of the `#`."""


@dataclass
class _Source:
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


def _setting(s: Tree) -> str:
    tokens, trees = _k(s.children), _t(s.children)
    if s.data == "radius":
        return f"reach radius {_quantity(trees[0])}"
    if s.data == "time_limit":
        return f"time limit {_quantity(trees[0])}"
    if s.data in ("samples", "step", "seed"):
        return f"{s.data} {_quantity(trees[0])}"
    if s.data == "objective_more":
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


class _Formatter:
    def __init__(self, source: _Source) -> None:
        self.source = source
        self.lines: list[_Line] = []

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
        self.lines.append(_Line(depth, text, start, end, forced_blank, group, cells, closing))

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
            self.block(0, item, "settings", _settings_lines(trees), inline_one=False)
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


def _settings_lines(trees: list[Tree]) -> list[tuple[str, int, int]]:
    """Settings by source line: those written on one line stay on one line.

    A bare name after `objective ...` continues the objective (`objective cost, makespan`), so it
    joins that line wherever it was written.
    """
    lines: list[tuple[str, int, int]] = []
    previous: str | None = None
    for setting in trees:
        text, start, end = _setting(setting), _start(setting), _end(setting)
        continues_objective = setting.data == "objective_more" and previous in (
            "objective",
            "objective_more",
        )
        if lines and (continues_objective or start == lines[-1][2]):
            lines[-1] = (f"{lines[-1][0]}, {text}", lines[-1][1], end)
        else:
            lines.append((text, start, end))
        if setting.data == "objective" or continues_objective:
            previous = setting.data
        else:
            previous = None
    return lines


def _multiline(lines: list[_Line], index: int) -> bool:
    return lines[index].text.endswith("{")


def format_text(text: str, file: str = "<spec>") -> str:
    """The canonical layout of one spec file (raises SpecError if it does not parse)."""
    tree = parse_text(text, file)
    comments = _comments(text)
    source = _Source(_lines(text), {c.line for c in comments})
    formatter = _Formatter(source)
    previous: str | None = None
    previous_multiline = False
    for item in _t(tree.children):
        kind = item.data
        first = len(formatter.lines)
        formatter.item(item)
        multiline = _multiline(formatter.lines, first)
        if previous is not None and (kind != previous or multiline or previous_multiline):
            formatter.lines[first].forced_blank = True
        previous, previous_multiline = kind, multiline
    _align(formatter.lines, source)
    return _with_comments(formatter.lines, comments, source)


def _align(lines: list[_Line], source: _Source) -> None:
    """Write runs of consecutive one-line items of one kind as tables."""
    run: list[_Line] = []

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


def _lines(text: str) -> list[str]:
    """Source lines as the parser counts them: only `\n` ends a line."""
    lines = [line.rstrip("\r") for line in text.split("\n")]
    return lines[:-1] if lines and lines[-1] == "" else lines


def _comments(text: str) -> list[_Comment]:
    """Every comment, found by a string-aware scan."""
    found = []
    for number, line in enumerate(_lines(text), start=1):
        index = comment_start(line)
        if index is not None:
            alone = not line[:index].strip()
            found.append(_Comment(number, alone, line[index:].rstrip(), index))
    return found


@dataclass
class _Out:
    text: str
    code: bool = True
    """False for a blank line or a comment on a line of its own."""
    comment: str | None = None
    column: int = 0


def _with_comments(lines: list[_Line], comments: list[_Comment], source: _Source) -> str:
    trailing: dict[int, list[_Comment]] = {}
    standalone: list[_Comment] = []
    for comment in comments:
        owner = None
        if not comment.alone:
            for index, line in enumerate(lines):
                if line.start <= comment.line <= line.end:
                    owner = index
        if owner is None:
            standalone.append(comment)
        else:
            trailing.setdefault(owner, []).append(comment)

    out: list[_Out] = []
    opened = True
    """True right after a `{` (or at the top of the file): no blank line there."""
    cursor = 0
    previous_end = 0
    for index, line in enumerate(lines):
        before: list[_Comment] = []
        while cursor < len(standalone) and standalone[cursor].line < line.start:
            before.append(standalone[cursor])
            cursor += 1
        depth = line.depth + 1 if line.closing else line.depth
        last = previous_end
        for position, comment in enumerate(before):
            blank = source.has_blank(last + 1, comment.line - 1)
            if position == 0 and line.forced_blank:
                blank = True
            if blank and not opened:
                out.append(_Out("", code=False))
            out.append(_Out(INDENT * depth + comment.text, code=False))
            opened = False
            last = comment.line
        blank = source.has_blank(last + 1, line.start - 1) or (line.forced_blank and not before)
        if blank and not opened and not line.closing:
            out.append(_Out("", code=False))
        rendered = _Out(INDENT * line.depth + line.text)
        if index in trailing:
            attached = trailing[index]
            rendered.comment = "  ".join(c.text for c in attached)
            rendered.column = attached[0].column
        out.append(rendered)
        opened = line.text.endswith("{")
        previous_end = max(previous_end, line.end)
    rest = standalone[cursor:]
    last = previous_end
    for comment in rest:
        if source.has_blank(last + 1, comment.line - 1) and out:
            out.append(_Out("", code=False))
        out.append(_Out(comment.text, code=False))
        last = comment.line
    _comment_columns(out)
    rendered_lines = [o.text if o.comment is None else _join(o) for o in out]
    return "\n".join(rendered_lines) + "\n"


def _join(line: _Out) -> str:
    assert line.comment is not None
    return line.text.ljust(line.column) + line.comment


def _comment_columns(out: list[_Out]) -> None:
    """Where each trailing comment goes.

    Comments that the author wrote in one column on neighbouring lines (no blank line, no other
    comment column between them) stay aligned: in that column, or further right when the code
    before one of them reaches it. Any other trailing comment goes COMMENT_GAP spaces after its
    code.
    """
    run: list[_Out] = []

    def flush() -> None:
        if len(run) == 1:
            run[0].column = len(run[0].text) + COMMENT_GAP
        elif run:
            column = max(run[0].column, max(len(o.text) for o in run) + COMMENT_GAP)
            for line in run:
                line.column = column
        run.clear()

    for line in out:
        if not line.code:
            flush()
        elif line.comment is not None:
            if run and line.column != run[0].column:
                flush()
            run.append(line)
    flush()
