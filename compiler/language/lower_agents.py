"""Lowering agent types and agents: fields, skills, capacity, threshold, weights, payload.

An agent is its type's fields with its own on top (the agent's win); what neither gives takes
the default (compiler.base.defaults), and what a robot or a human must have is checked here.
"""

from __future__ import annotations

from typing import Any

from lark import Token, Tree

from compiler.base.choices import COST_TERMS, AgentKind
from compiler.base.defaults import (
    BODY_HEIGHT,
    BODY_MASS,
    HEIGHT_RANGE_M,
    HUMAN_LIFT_LIMIT,
    MASS_RANGE_KG,
)
from compiler.base.diagnostics import Span, did_you_mean
from compiler.language.imports import resolve_urdf
from compiler.language.lexer import AGENT_FIELDS
from compiler.language.parse import span_of
from compiler.language.spec import (
    SKILLS,
    Agent,
    AgentFields,
    AgentType,
    Body,
    Threshold,
    Weights,
)
from compiler.language.values import Lowering, string_of, tokens_of, trees_of, unit_of


class AgentLowering(Lowering):
    """`robot NAME { ... }`, `human NAME { ... }` and `agent NAME : TYPE { ... }`."""

    def agent_type(self, tree: Tree, file: str) -> AgentType:
        kind_token, name = tokens_of(tree.children)[:2]
        kind: AgentKind = "robot" if kind_token.type == "ROBOT" else "human"
        fields = self.agent_fields(trees_of(tree.children), file, kind, str(name))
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
            subtrees = trees_of(f.children)
            tokens = tokens_of(f.children)
            if f.data == "urdf":
                values["urdf"] = string_of(tokens[0])
            elif f.data == "body":
                if kind == "robot":
                    self.errors.error(span, "`body` is for humans; a robot's model is its urdf")
                values["body"] = self.body(subtrees, file)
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
                values["capacity"] = self.capacity(subtrees, file)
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

    def body(self, subtrees: list[Tree], file: str) -> Body:
        """`body 1.75 m 78 kg`: within the range the anthropometric tables cover."""
        height = self.quantity(subtrees[0], file, ("length",), "body height")
        mass = self.quantity(subtrees[1], file, ("mass",), "body mass")
        (low_h, high_h), (low_m, high_m) = HEIGHT_RANGE_M, MASS_RANGE_KG
        if height is not None and not low_h <= height <= high_h:
            self.errors.error(
                span_of(subtrees[0], file),
                f"body height must be between {low_h:.1f} m and {high_h:.1f} m",
            )
        if mass is not None and not low_m <= mass <= high_m:
            self.errors.error(
                span_of(subtrees[1], file),
                f"body mass must be between {low_m:g} kg and {high_m:g} kg",
            )
        return Body(height=height or BODY_HEIGHT, mass=mass or BODY_MASS)

    def capacity(self, subtrees: list[Tree], file: str) -> tuple[float, ...]:
        """C_i of eq. (5), one for all joints or one per joint; each positive."""
        capacity = [self.quantity(q, file, ("number",), "capacity") for q in subtrees]
        for q, value in zip(subtrees, capacity, strict=True):
            self.positive(value, span_of(q, file), "capacity")
        return tuple(c if c is not None else 1.0 for c in capacity)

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
        unit = unit_of(tree)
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
        allowed = COST_TERMS
        for weight in trees:
            name = tokens_of(weight.children)[0]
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
            quantity = trees_of(weight.children)[0]
            value = self.quantity(quantity, file, ("number",), f"weight {name}")
            self.positive(value, span_of(quantity, file), f"weight {name}", zero_ok=True)
            values[str(name)] = value if value is not None else 1.0
        return Weights(**values)

    def agent(self, tree: Tree, file: str, types: dict[str, AgentType]) -> Agent | None:
        name, type_name = tokens_of(tree.children)[:2]
        span = span_of(tree, file)
        type_span = span_of(type_name, file)
        if not self.names.check(str(type_name), type_span, ("agent type",), self.errors):
            return None
        agent_type = types.get(str(type_name))
        if agent_type is None:
            return None
        kind = agent_type.kind
        own = self.agent_fields(trees_of(tree.children), file, kind, str(name))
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
            merged["body"] = Body(height=BODY_HEIGHT, mass=BODY_MASS)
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
