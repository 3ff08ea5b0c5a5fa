"""docs/shift.md is the shift file's reference: every key of its JSON Schema is there."""

from __future__ import annotations

import re
from pathlib import Path

from compiler.shift.model import shift_json_schema

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "shift.md").read_text(encoding="utf-8")


def _sections() -> dict[str, str]:
    """The text under each heading that names a schema object `(Name)`, to the next heading."""
    parts = re.split(r"^#{2,3} .*$", DOC, flags=re.M)
    headings = re.findall(r"^#{2,3} (.*)$", DOC, flags=re.M)
    found: dict[str, str] = {}
    for heading, body in zip(headings, parts[1:], strict=True):
        named = re.search(r"\((\w+)\)\s*$", heading)
        if named:
            found[named.group(1)] = body
    return found


def test_every_key_of_the_shift_file_is_in_docs_shift_md() -> None:
    schema = shift_json_schema()
    objects = {"Shift": schema, **schema["$defs"]}
    sections = _sections()
    missing = []
    for name, definition in objects.items():
        body = sections.get(name)
        if body is None:
            missing.append(f"no section for {name}")
            continue
        missing.extend(f"{name}.{key}" for key in definition.get("properties", {})
                       if f"`{key}`" not in body)
    assert not missing, "docs/shift.md lacks: " + ", ".join(missing)
    assert set(sections) <= set(objects), "docs/shift.md names an object the file lacks"
