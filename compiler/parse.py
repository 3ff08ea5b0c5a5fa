"""Text to syntax tree: the only module that knows lark exists.

Lark's exceptions are turned into `Diagnostic`s here, with the expected tokens named in words, so
no lark type escapes. After a syntax error the parser resynchronises at the next line that starts a
top-level declaration, so one run reports every independent syntax error of a file.

Two details of the contextual lexer are corrected here. A keyword is only a keyword where it can
appear, so in a place where no name is allowed `parts` would lex as `part` followed by `s`: a
callback turns a keyword that runs on into more letters back into the whole word, and the parser
then reports `found 'parts'`. And LALR merges the lookaheads of similar states, so the raw set of
expected tokens at an error can name tokens that are not allowed there; the set reported is the one
the parser really accepts at that point.
"""

from __future__ import annotations

import re
import threading
import unicodedata
from collections.abc import Iterable
from functools import lru_cache

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken
from lark.lexer import PatternStr

from compiler import parse_tables
from compiler.base.diagnostics import Diagnostic, SpecError, did_you_mean
from compiler.base.units import UNITS
from compiler.spec import Span

TOP_LEVEL = ("import", "pose", "part", "robot", "human", "agent", "assembly", "settings")
AGENT_FIELDS = (
    "urdf",
    "body",
    "base",
    "tcp",
    "skills",
    "capacity",
    "recovery",
    "threshold",
    "weights",
    "payload",
)
SETTING_NAMES = (
    "reach radius",
    "samples",
    "step",
    "seed",
    "objective",
    "solver",
    "fatigue",
    "effort",
    "time limit",
)
"""Every setting, as a user writes its name."""
SETTING_WORDS = tuple(dict.fromkeys(word for name in SETTING_NAMES for word in name.split()))
MODIFIERS = ("with", "into", "onto", "at", "for", "force", "load", "both")
UNIT_WORDS = tuple(UNITS)

_RESYNC = re.compile(r"^(?:" + "|".join(TOP_LEVEL) + r")\b", re.MULTILINE)
_WORD = re.compile(r"[A-Za-z0-9_]+")

_WORDS = {
    "NAME": "a name",
    "STRING": "a string",
    "NUMBER": "a number",
    "$END": "the end of the file",
}

_GROUPS: tuple[tuple[tuple[str, ...], str], ...] = (
    (TOP_LEVEL, "a declaration (" + ", ".join(TOP_LEVEL) + ")"),
    (AGENT_FIELDS, "a field (" + ", ".join(AGENT_FIELDS) + ")"),
    (SETTING_WORDS, "a setting"),
    (MODIFIERS, "a modifier (" + ", ".join(MODIFIERS) + ")"),
    (UNIT_WORDS, "a unit"),
)
"""Keyword sets named as one thing when every one of them is expected."""


class _Source(threading.local):
    text: str = ""


_SOURCE = _Source()
"""The text being parsed, for the lexer callback that looks one character past a keyword."""


def _whole_word(token: Token) -> Token:
    """A keyword that runs on into more letters is the start of a longer word, not a keyword."""
    text, end = _SOURCE.text, token.end_pos
    if end is None or token.start_pos is None or end >= len(text) or not _WORD.match(text[end]):
        return token
    match = _WORD.match(text, token.start_pos)
    assert match is not None
    word = match.group(0)
    return Token(
        "NAME",
        word,
        start_pos=token.start_pos,
        line=token.line,
        column=token.column,
        end_line=token.line,
        end_column=(token.column or 1) + len(word),
        end_pos=token.start_pos + len(word),
    )


@lru_cache(maxsize=1)
def _parser() -> Lark:
    """The parser, its tables built ahead of time (compiler/parse_tables.py says why)."""
    return parse_tables.load(lambda: _whole_word)


def span_of(item: Tree | Token, file: str) -> Span:
    """The source span of a tree or token (lark's columns are already 1-based)."""
    if isinstance(item, Token):
        return Span(
            file=file,
            line=item.line or 1,
            column=item.column or 1,
            end_line=item.end_line or item.line or 1,
            end_column=item.end_column or (item.column or 1) + len(item),
        )
    meta = item.meta
    if getattr(meta, "empty", True):
        return Span(file=file, line=1, column=1, end_line=1, end_column=2)
    return Span(
        file=file,
        line=meta.line,
        column=meta.column,
        end_line=meta.end_line,
        end_column=meta.end_column,
    )


def _literal(terminal: str) -> str | None:
    """The text of a keyword or punctuation terminal, None for a pattern (NAME, NUMBER...)."""
    try:
        pattern = _parser().get_terminal(terminal).pattern
    except KeyError:
        return None
    return pattern.value if isinstance(pattern, PatternStr) else None


def _describe(terminal: str) -> str:
    if terminal in _WORDS:
        return _WORDS[terminal]
    literal = _literal(terminal)
    return f"'{literal}'" if literal is not None else terminal.lower()


def expected_words(expected: Iterable[str]) -> str:
    """The expected terminals in words: `a name, ',' or '}'`, never lark's token names."""
    terminals = set(expected)
    literals = {_literal(t): t for t in terminals}
    words: list[str] = []
    groups: list[str] = []
    for members, label in _GROUPS:
        if all(m in literals for m in members):
            groups.append(label)
            terminals -= {literals[m] for m in members}
    for terminal in terminals:
        words.append(_describe(terminal))

    def order(word: str) -> tuple[int, str]:
        if word == "the end of the file":
            return (4, word)
        if word.startswith("a "):
            return (0, word)
        if word[1:2].isalpha():
            return (1, word)
        return (3, word)

    items = sorted(set(words), key=order)
    items = [w for w in items if order(w)[0] == 0] + groups + [w for w in items if order(w)[0] > 0]
    if not items:
        return "nothing more"
    if len(items) == 1:
        return items[0]
    return ", ".join(items[:-1]) + " or " + items[-1]


def _found(token: Token) -> str:
    if token.type == "$END":
        return "the end of the file"
    text = str(token)
    return f"'{text}'" if len(text) <= 30 else f"'{text[:27]}...'"


def _line_col_to_offset(text: str, line: int, column: int) -> int:
    offset = 0
    for _ in range(line - 1):
        nl = text.find("\n", offset)
        if nl < 0:
            return len(text)
        offset = nl + 1
    return offset + column - 1


def _last_token(err: UnexpectedInput) -> Token | None:
    parser = getattr(err, "interactive_parser", None)
    state = getattr(getattr(parser, "lexer_thread", None), "state", None)
    last = getattr(state, "last_token", None)
    return last if isinstance(last, Token) else None


_NUMBER_AT_END = re.compile(r"(?<![\w.])[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?$")


def _code_before(text: str, pos: int) -> str:
    """The code before offset `pos`, without comments or trailing blanks."""
    return "\n".join(_strip_comment(line) for line in text[:pos].split("\n")).rstrip()


def comment_start(line: str) -> int | None:
    """Where the comment of a source line starts (a `#` outside any string), if it has one."""
    in_string = escaped = False
    for index, char in enumerate(line):
        if in_string:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                in_string = False
        elif char == '"':
            in_string = True
        elif char == "#":
            return index
    return None


def _strip_comment(line: str) -> str:
    start = comment_start(line)
    return line if start is None else line[:start]


def _after_number(err: UnexpectedInput, text: str) -> bool:
    """True when the offending token comes right after a number (a unit could follow it)."""
    pos = err.pos_in_stream
    token = getattr(err, "token", None)
    if not isinstance(pos, int) or pos < 0 or (isinstance(token, Token) and token.type == "$END"):
        pos = len(text)
    return bool(_NUMBER_AT_END.search(_code_before(text, pos)))


def _unit_terminals() -> set[str]:
    return {t.name for t in _parser().terminals if _literal(t.name) in UNIT_WORDS}


def _accepted(err: UnexpectedInput, text: str) -> set[str]:
    """What the parser accepts at the error (exact, unlike LALR's merged lookahead set)."""
    accepts: set[str] = set()
    parser = getattr(err, "interactive_parser", None)
    if parser is not None:
        try:
            accepts = set(parser.accepts())
        except Exception:  # noqa: BLE001 - fall back to lark's own (wider) set
            accepts = set()
    if not accepts:
        if isinstance(err, UnexpectedCharacters):
            accepts = set(err.allowed or ())
        else:
            accepts = set(getattr(err, "expected", ()) or ())
    if _after_number(err, text):
        # The parser may already have reduced `quantity: NUMBER` on this lookahead; a unit could
        # still have followed the number.
        accepts |= _unit_terminals()
    return accepts


def _unclosed_brace(text: str, end: int) -> int | None:
    """Offset of the innermost `{` still open at `end`, skipping strings and comments."""
    stack: list[int] = []
    index = 0
    while index < min(end, len(text)):
        char = text[index]
        if char == "#":
            newline = text.find("\n", index)
            index = len(text) if newline < 0 else newline
            continue
        if char == '"':
            index += 1
            while index < len(text) and text[index] not in '"\n':
                index += 2 if text[index] == "\\" else 1
        elif char == "{":
            stack.append(index)
        elif char == "}" and stack:
            stack.pop()
        index += 1
    return stack[-1] if stack else None


def _position(value: object, default: int) -> int:
    return value if isinstance(value, int) and value > 0 else default


def _span(file: str, line: int, column: int, width: int = 1) -> Span:
    return Span(file=file, line=line, column=column, end_line=line, end_column=column + width)


def _syntax_diagnostic(err: UnexpectedInput, file: str, text: str, base_line: int) -> Diagnostic:
    line = _position(err.line, text.count("\n") + 1)
    column = _position(err.column, 1)
    expected = _accepted(err, text)
    if isinstance(err, UnexpectedCharacters):
        pos = err.pos_in_stream if err.pos_in_stream is not None else -1
        char = text[pos] if 0 <= pos < len(text) else ""
        span = _span(file, line + base_line, column)
        if char == '"':
            return Diagnostic(
                span, "unterminated string", ('close the string with " on the same line',)
            )
        if char == "'":
            hints: tuple[str, ...] = ('strings are written in double quotes: "like this"',)
        elif char.isdigit() or char.isnumeric():
            hints = (f"numbers are written with the digits 0-9; {char!r} is "
                     f"{unicodedata.name(char, 'a digit of another script')}",)
        else:
            hints = (f"expected {expected_words(expected)}",) if expected else ()
        return Diagnostic(span, f"unexpected character {char!r}", hints)
    if isinstance(err, UnexpectedToken):
        token = err.token
        if token.type == "$END":
            return _end_of_file(err, file, text, base_line, expected)
        width = max(len(str(token)), 1)
        message = f"expected {expected_words(expected)}, found {_found(token)}"
        span = _span(file, line + base_line, column, width)
        notes = _brace_note(token, expected, file, text, base_line)
        before = _code_before(text, token.start_pos or 0)
        hints = _hints(token, expected, before)
        return Diagnostic(span, message, hints, notes)
    if isinstance(err, UnexpectedEOF):
        return _end_of_file(err, file, text, base_line, set(err.expected))
    return Diagnostic(_span(file, line + base_line, column), "syntax error")


def _end_of_file(
    err: UnexpectedInput, file: str, text: str, base_line: int, expected: set[str]
) -> Diagnostic:
    """At the end of the file: point just after the last token, and at an unclosed `{`."""
    last = _last_token(err)
    if last is not None and last.end_line and last.end_column:
        span = _span(file, last.end_line + base_line, last.end_column)
    else:
        span = _span(file, text.count("\n") + 1 + base_line, 1)
    eof = Token("$END", "")
    notes = _brace_note(eof, expected, file, text, base_line)
    return Diagnostic(
        span, f"unexpected end of file: expected {expected_words(expected)}", (), notes
    )


def _brace_note(
    token: Token, expected: set[str], file: str, text: str, base_line: int
) -> tuple[tuple[Span, str], ...]:
    """When a `}` could close the block and a new declaration (or the end) comes instead."""
    if "}" not in {_literal(t) for t in expected}:
        return ()
    if token.type != "$END" and not (str(token) in TOP_LEVEL and token.column == 1):
        return ()
    end = len(text) if token.type == "$END" else (token.start_pos or 0)
    brace = _unclosed_brace(text, end)
    if brace is None:
        return ()
    line = text.count("\n", 0, brace) + 1
    column = brace - (text.rfind("\n", 0, brace) + 1) + 1
    return ((_span(file, line + base_line, column), "this '{' is never closed"),)


def _hints(token: Token, expected: set[str], before: str) -> tuple[str, ...]:
    """Hints for an unexpected token, from what was expected and the code just before it."""
    literals = {_literal(t) for t in expected}
    word = str(token)
    if token.type == "NAME" and _NUMBER_AT_END.search(before):
        return (f"'{word}' is not a unit; the units are " + " ".join(UNITS),)
    if token.type == "NAME" and expected == {"STRING"}:
        return (f'a string is written in double quotes: "{word}"',)
    if word == ":" and re.search(r",\s*task(\s+\w+)?$", before):
        return ("a ',' continues the chain: remove the ',' before 'task'",)
    keywords = [w for w in literals if w and _WORD.fullmatch(w)]
    close = did_you_mean(word, keywords) if _WORD.fullmatch(word) else ""
    if close:
        return (close,)
    if token.type in ("NAME", "NUMBER", "STRING") and "," in literals:
        if token.type not in expected:
            return ("separate the items of a list with ','",)
    return ()


def _decode(data: bytes, file: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[: exc.start]
        line = before.count(b"\n") + 1
        column = len(before[before.rfind(b"\n") + 1 :].decode("utf-8", errors="replace")) + 1
        raise SpecError(
            [
                Diagnostic(
                    _span(file, line, column),
                    "the file is not valid UTF-8",
                    ("save the spec as UTF-8 text",),
                )
            ]
        ) from None


decode = _decode


BIDI_CONTROLS = re.compile("[\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]")
"""The characters that reorder how a line is displayed (Unicode's bidirectional controls)."""


def bidi_warnings(text: str, file: str) -> list[Diagnostic]:
    """A warning at every bidirectional control: the Trojan Source pattern.

    Outside comments and strings the grammar refuses them anyway; inside, they can make a line
    display in another order than it is read, so that code looks like a comment or a comment
    hides code. One pass over the text.
    """
    found: list[Diagnostic] = []
    if not BIDI_CONTROLS.search(text):
        return found
    for number, source in enumerate(text.split("\n"), 1):
        for match in BIDI_CONTROLS.finditer(source):
            if len(found) == MAX_BIDI_WARNINGS:
                found.append(Diagnostic(
                    _span(file, number, match.start() + 1),
                    "more bidirectional control characters follow; only the first "
                    f"{MAX_BIDI_WARNINGS} are reported", severity="warning"))
                return found
            comment = comment_start(source)
            where = "comment" if comment is not None and match.start() > comment else "string"
            char = match.group(0)
            name = unicodedata.name(char, "bidirectional control")
            found.append(Diagnostic(
                _span(file, number, match.start() + 1),
                f"a bidirectional control character (U+{ord(char):04X} {name}) in a {where}",
                ("it can make the line display in another order than rolecast reads it (the "
                 "Trojan Source attack): remove it",),
                severity="warning",
            ))
    return found


MAX_BIDI_WARNINGS = 100


def _parse_chunk(chunk: str) -> Tree:
    _SOURCE.text = chunk
    try:
        return _parser().parse(chunk)
    finally:
        _SOURCE.text = ""


def parse_text(text: str, file: str) -> Tree:
    """Parse a whole spec; raise SpecError with every syntax error found."""
    if "\x00" in text:
        index = text.index("\x00")
        line = text.count("\n", 0, index) + 1
        column = index - (text.rfind("\n", 0, index) + 1) + 1
        message = "the file contains a NUL byte: is it a text file?"
        raise SpecError([Diagnostic(_span(file, line, column), message)])
    diagnostics: list[Diagnostic] = []
    chunk, base_line = text, 0
    first_tree: Tree | None = None
    while True:
        try:
            tree = _parse_chunk(chunk)
        except UnexpectedInput as err:
            diagnostics.append(_syntax_diagnostic(err, file, chunk, base_line))
            line = _position(err.line, chunk.count("\n") + 1)
            # Start again at the next declaration: at the failing token itself when it is one
            # (a `}` forgotten before it), else on a later line.
            token = getattr(err, "token", None)
            at_keyword = (
                isinstance(token, Token) and str(token) in TOP_LEVEL and token.column == 1
            )
            offset = _line_col_to_offset(chunk, line if at_keyword and line > 1 else line + 1, 1)
            match = _RESYNC.search(chunk, offset)
            if match is None or match.start() == 0:
                break
            base_line += chunk.count("\n", 0, match.start())
            chunk = chunk[match.start() :]
            continue
        if first_tree is None and not diagnostics:
            first_tree = tree
        break
    if diagnostics:
        raise SpecError(diagnostics)
    assert first_tree is not None
    return first_tree


def parse_bytes(data: bytes, file: str) -> Tree:
    return parse_text(_decode(data, file), file)
