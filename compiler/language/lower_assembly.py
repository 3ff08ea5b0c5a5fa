"""Lowering the assembly: feeds, joins, their steps (task, together, parallel) and skill chains.

Every task gets a name (`feed_P` for a feed, `task_LINE` for an unnamed task), and every name,
part and pose a chain mentions is checked against the symbol table.
"""

from __future__ import annotations

from typing import Any

from lark import Tree

from compiler.base.diagnostics import Span, did_you_mean
from compiler.language.parse import span_of
from compiler.language.skills import along_path
from compiler.language.spec import (
    FORCE_SKILLS,
    SKILLS,
    Assembly,
    Feed,
    Join,
    ParallelStep,
    SkillUse,
    Step,
    Task,
    TaskStep,
    TogetherStep,
)
from compiler.language.values import Lowering, string_of, tokens_of, trees_of

MODIFIER_FIELDS = {
    "subject_part": "part",
    "subject_label": "label",
    "relation": "other",
    "at": "pose",
    "for_": "duration",
    "force": "force",
    "load": "load",
    "both_hands": "both_hands",
}
"""The SkillUse field each modifier of a skill use sets (keyed by the grammar's rule)."""

MODIFIER_QUANTITIES = {
    "for_": ("time", "duration"),
    "force": ("force", "force"),
    "load": ("mass", "load"),
}
"""The modifiers whose value is a quantity: its dimension and its name in messages."""


class AssemblyLowering(Lowering):
    """`assembly NAME { feed ... join ... }`."""

    def assembly(self, tree: Tree, file: str) -> Assembly:
        name = tokens_of(tree.children)[0]
        if str(name) in self.names.by_kind["part"]:
            self.errors.error(
                span_of(name, file), f"'{name}' is a part: the goal must be a subassembly"
            )
        feeds: list[Feed] = []
        joins: list[Join] = []
        feed_count: dict[str, int] = {}
        task_names: dict[str, Span] = {}
        for item in trees_of(tree.children):
            if item.data == "feed":
                part = tokens_of(item.children)[0]
                part_span = span_of(part, file)
                self.names.check(str(part), part_span, ("part",), self.errors)
                feed_count[str(part)] = feed_count.get(str(part), 0) + 1
                n = feed_count[str(part)]
                task_name = f"feed_{part}" if n == 1 else f"feed_{part}_{n}"
                chain = self.chain(trees_of(item.children)[0], file)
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
        names = tokens_of(tree.children)
        children, makes = names[:-1], names[-1]
        steps: list[Step] = []
        for step in trees_of(tree.children):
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
            tasks = tuple(self.task(t, file, task_names) for t in trees_of(tree.children))
            if len(tasks) < 2:
                self.errors.error(
                    span,
                    f"together needs at least two tasks, found {len(tasks)}",
                    "tasks in a together run at once on different agents",
                )
            return TogetherStep(tasks=tasks, span=span)
        items: list[TaskStep | TogetherStep] = []
        for item in trees_of(tree.children):
            inner = self.step(item, file, task_names)
            assert isinstance(inner, TaskStep | TogetherStep)
            items.append(inner)
        if not items:
            self.errors.error(span, "parallel needs at least one task")
        return ParallelStep(items=tuple(items), span=span)

    def task(self, tree: Tree, file: str, task_names: dict[str, Span]) -> Task:
        tokens = tokens_of(tree.children)
        span = span_of(tree, file)
        named = bool(tokens)
        name = str(tokens[0]) if tokens else f"task_{span.line}"
        task = Task(
            name=name,
            chain=self.chain(trees_of(tree.children)[0], file),
            named=named,
            span=span_of(tokens[0], file) if tokens else span,
        )
        self.task_name(task, task_names)
        return task

    def chain(self, tree: Tree, file: str) -> tuple[SkillUse, ...]:
        return tuple(self.skill_use(use, file) for use in trees_of(tree.children))

    def skill_use(self, tree: Tree, file: str) -> SkillUse:
        skill = tokens_of(tree.children)[0]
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
        for sub in trees_of(tree.children):
            sub_span = span_of(sub, file)
            key = MODIFIER_FIELDS[sub.data]
            if key in spans or (key == "label" and "part" in spans):
                self.errors.error(
                    sub_span,
                    f"{skill_name} has its {sub.data.rstrip('_').replace('both_', 'both ')} "
                    "given twice",
                )
                continue
            spans[key] = sub_span
            if sub.data in MODIFIER_QUANTITIES:
                values[key] = self._modifier_quantity(skill_name, sub, file)
            else:
                self._modifier_word(skill_name, sub, file, values)
        return SkillUse(skill=skill_name, span=span, spans=spans, **values)

    def _modifier_word(self, skill_name: str, sub: Tree, file: str,
                       values: dict[str, Any]) -> None:
        """The subject, the relation to another node, `both hands` or the pose of a use."""
        sub_span = span_of(sub, file)
        tokens = tokens_of(sub.children)
        node_kinds = ("part", "subassembly")
        if sub.data == "subject_part":
            values["part"] = str(tokens[0])
            self.names.check(str(tokens[0]), sub_span, node_kinds, self.errors)
        elif sub.data == "subject_label":
            values["label"] = string_of(tokens[0])
        elif sub.data == "relation":
            values["relation"] = str(tokens_of(trees_of(sub.children)[0].children)[0])
            values["other"] = str(tokens[0])
            self.names.check(str(tokens[0]), span_of(tokens[0], file), node_kinds, self.errors)
        elif sub.data == "both_hands":
            values["both_hands"] = True
        else:  # at
            values["pose"] = str(tokens[0])
            self.names.check(str(tokens[0]), span_of(tokens[0], file), ("pose",), self.errors)
            if along_path(skill_name):
                self.errors.error(
                    sub_span,
                    f"{skill_name} has no pose of its own",
                    "its path runs from the previous pose to the next",
                )

    def _modifier_quantity(self, skill_name: str, sub: Tree, file: str) -> float | None:
        """`for`, `force` or `load`: the value in SI units, None after an error at it."""
        quantity = trees_of(sub.children)[0]
        dimension, what = MODIFIER_QUANTITIES[sub.data]
        value = self.quantity(quantity, file, (dimension,), what)
        self.positive(value, span_of(quantity, file), what, zero_ok=sub.data != "for_")
        if sub.data == "force" and skill_name in SKILLS and skill_name not in FORCE_SKILLS:
            self.errors.error(
                span_of(sub, file),
                f"{skill_name} applies no force",
                "force goes with " + ", ".join(sorted(FORCE_SKILLS)),
            )
        return value
