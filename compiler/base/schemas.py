"""The JSON Schemas of the files other tools read: an `$id` and the bounds of every number.

The models stay as they are (a plan's reader leaves a number out of range to `rolecast verify`,
which names the task that holds it); the schema a tool validates against says what a valid file
holds: D and V of eq. (2) and (6) in [0, 1], durations and times not negative, a capacity more
than zero. Without the bounds, a plan with D = 7, V = 3 or a negative duration passed any
validator.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

DIALECT = "https://json-schema.org/draft/2020-12/schema"

Bounds = Mapping[str, Mapping[str, Mapping[str, float]]]
"""definition -> property -> {"minimum": ..., "maximum": ..., "exclusiveMinimum": ...}"""

UNIT = {"minimum": 0.0, "maximum": 1.0}
NOT_NEGATIVE = {"minimum": 0.0}
POSITIVE = {"exclusiveMinimum": 0.0}


def finished(schema: dict[str, Any], *, id_: str, title: str, bounds: Bounds) -> dict[str, Any]:
    """The schema with its dialect, `$id`, title and the bounds on its numbers."""
    schema["$schema"] = DIALECT
    schema["$id"] = id_
    schema["title"] = title
    definitions = schema.get("$defs", {})
    for name, properties in bounds.items():
        where = schema if name == "" else definitions[name]
        for prop, bound in properties.items():
            _bound(where["properties"][prop], bound)
    return schema


def _bound(node: dict[str, Any], bound: Mapping[str, float]) -> None:
    """The bound on the numbers of a property: itself, its non-null branch, or its items (and
    a mapping's values)."""
    kind = node.get("type")
    if kind in ("number", "integer"):
        node.update(bound)
    elif kind == "array" and isinstance(node.get("items"), dict):
        _bound(node["items"], bound)
    elif kind == "object" and isinstance(node.get("additionalProperties"), dict):
        _bound(node["additionalProperties"], bound)
    for branch in node.get("anyOf", []):
        if branch.get("type") != "null":
            _bound(branch, bound)
