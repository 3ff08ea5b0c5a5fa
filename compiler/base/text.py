"""Text from files, shown on a terminal as text and never as commands to it.

A name in a plan, a URDF's joint, a file name: any of them may hold an escape sequence (ESC [ ...,
an OSC title change, C1 controls) that a terminal would obey if printed raw. Two guards, at the
two edges: files whose text is ours to define (a spec, a plan, a run log, a URDF's names) refuse
control characters when they are read (`control_in`), and every message that quotes something
from outside is printed through `shown`, which writes each control character as an escape
(`\\x1b`), so what reaches the terminal is what the user can read.
"""

from __future__ import annotations

import re
from typing import Any

CONTROL = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f]")
"""C0 controls but tab and newline, DEL, and the C1 controls (U+0080-U+009F, which some
terminals read as ESC-sequences of their own)."""
_SHOWN = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]")
"""What `shown` escapes: the controls, and the bidirectional controls that reorder a line."""


def _escape(match: re.Match[str]) -> str:
    code = ord(match.group(0))
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def shown(text: str) -> str:
    """`text` with every control character written as an escape: safe to print."""
    return _SHOWN.sub(_escape, text)


def control_in(value: Any, where: str = "") -> str | None:
    """Where the first string of a JSON value holds a control character, in words (None: none
    does); tab and newline are text."""
    stack: list[tuple[Any, str]] = [(value, where)]
    while stack:
        item, at = stack.pop()
        if isinstance(item, str):
            found = CONTROL.search(item)
            if found:
                return f"a control character ({_escape(found)}) in the text at {at or 'the top'}"
        elif isinstance(item, dict):
            for key, inner in reversed(list(item.items())):
                path = f"{at}.{key}" if at else str(key)
                if isinstance(key, str) and CONTROL.search(key):
                    return f"a control character in a key at {shown(path)}"
                stack.append((inner, shown(path)))
        elif isinstance(item, list):
            stack.extend((inner, f"{at}[{k}]") for k, inner in reversed(list(enumerate(item))))
    return None
