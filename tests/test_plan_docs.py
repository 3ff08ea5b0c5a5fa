"""docs/plan.md is the plan file's reference: every key of the model's JSON Schema is there."""

from __future__ import annotations

import re
from pathlib import Path

from compiler.plan.read import plan_json_schema

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "plan.md").read_text(encoding="utf-8")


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


def test_every_key_of_the_plan_model_is_in_docs_plan_md() -> None:
    schema = plan_json_schema()
    objects = {"Plan": schema, **schema["$defs"]}
    sections = _sections()
    missing = []
    for name, definition in objects.items():
        body = sections.get(name)
        if body is None:
            missing.append(f"no section for {name}")
            continue
        missing.extend(f"{name}.{key}" for key in definition.get("properties", {})
                       if f"`{key}`" not in body)
    assert not missing, "docs/plan.md lacks: " + ", ".join(missing)


def test_the_docs_name_no_object_the_model_lacks() -> None:
    names = {"Plan", *plan_json_schema()["$defs"]}
    assert set(_sections()) <= names
