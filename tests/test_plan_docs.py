"""docs/plan.md and docs/shift.md are the references of the files other tools read: every key of
each model's JSON Schema is in its document, and no document names an object the model lacks."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from compiler.plan.read import plan_json_schema
from compiler.shift.model import shift_json_schema

ROOT = Path(__file__).resolve().parents[1]
FILES: list[tuple[str, str, Callable[[], dict[str, Any]]]] = [
    ("plan.md", "Plan", plan_json_schema), ("shift.md", "Shift", shift_json_schema)]


def _sections(doc: str) -> dict[str, str]:
    """The text under each heading that names a schema object `(Name)`, to the next heading."""
    parts = re.split(r"^#{2,3} .*$", doc, flags=re.M)
    headings = re.findall(r"^#{2,3} (.*)$", doc, flags=re.M)
    found: dict[str, str] = {}
    for heading, body in zip(headings, parts[1:], strict=True):
        named = re.search(r"\((\w+)\)\s*$", heading)
        if named:
            found[named.group(1)] = body
    return found


@pytest.mark.parametrize(("doc", "root", "schema_of"), FILES, ids=[f[0] for f in FILES])
def test_every_key_of_the_model_is_in_its_doc(doc: str, root: str,
                                              schema_of: Callable[[], dict[str, Any]]) -> None:
    schema = schema_of()
    objects = {root: schema, **schema["$defs"]}
    sections = _sections((ROOT / "docs" / doc).read_text(encoding="utf-8"))
    missing = []
    for name, definition in objects.items():
        body = sections.get(name)
        if body is None:
            missing.append(f"no section for {name}")
            continue
        missing.extend(f"{name}.{key}" for key in definition.get("properties", {})
                       if f"`{key}`" not in body)
    assert not missing, f"docs/{doc} lacks: " + ", ".join(missing)
    assert set(sections) <= set(objects), f"docs/{doc} names an object the model lacks"
