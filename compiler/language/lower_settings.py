"""Lowering the `settings` block: each setting's value, its unit and its bounds.

The grammar reads any bare word in a settings block as a possible objective (`objective cost,
makespan`), so a misspelt setting, a unit the language lacks and a second objective word are
told apart here, from what precedes the word and how it is laid out.
"""

from __future__ import annotations

import math
from typing import Any

from lark import Token, Tree

from compiler.base.choices import EFFORT_MODES, FATIGUE_MODES, OBJECTIVES, SOLVERS
from compiler.base.defaults import MAX_ATTEMPTS, MAX_SAMPLES, MAX_SEED, MIN_STEP
from compiler.base.diagnostics import Span, did_you_mean
from compiler.base.units import UNITS
from compiler.language.lexer import SETTING_NAMES
from compiler.language.parse import span_of
from compiler.language.spec import Settings
from compiler.language.values import Lowering, string_of, tokens_of, trees_of, unit_of


def _turns(step: float) -> int:
    """Attempts per point at this step (compiler.reach.sampling.turns, without importing numpy)."""
    return max(1, math.ceil(2.0 * math.pi / step - 1e-9))


class SettingsLowering(Lowering):
    """`settings { ... }`, in the main spec only."""

    def settings(self, tree: Tree, file: str) -> Settings:
        values: dict[str, Any] = {}
        spans: dict[str, Span] = {}
        objective: list[str] = []
        choices = {
            "solver": SOLVERS,
            "fatigue": FATIGUE_MODES,
            "effort": EFFORT_MODES,
            "objective": OBJECTIVES,
        }
        in_objective = False
        in_map = False
        maps: list[str] = []
        map_spans: list[Span] = []
        previous: Tree | None = None
        trees = trees_of(tree.children)
        skip: set[int] = set()
        for index, setting in enumerate(trees):
            if index in skip:
                previous = setting
                continue
            span = span_of(setting, file)
            tokens = tokens_of(setting.children)
            if setting.data == "map_more":
                if in_map:
                    self.map_file(tokens[0], file, maps, map_spans)
                else:
                    self.errors.error(span_of(tokens[0], file), "a file name here needs `map` "
                                      "before it", 'settings { map "panda.zarr" }')
                previous = setting
                continue
            in_map = setting.data == "map"
            if setting.data in ("objective_more", "unknown_setting"):
                following = trees[index + 1] if index + 1 < len(trees) else None
                valued = (
                    setting.data == "objective_more"
                    and not (in_objective and str(tokens[0]) in choices["objective"])
                    and following is not None
                    and following.data == "objective_more"
                    and self._only_spaces_between(setting, tokens_of(following.children)[0], file)
                )
                if valued:
                    # `solvr cpsat`: a misspelt setting and its value, not two objectives.
                    skip.add(index + 1)
                    in_objective = False
                    self.unknown_setting(tokens[0], file, None)
                elif setting.data == "objective_more" and in_objective:
                    self.objective_word(tokens[0], file, objective)
                else:
                    in_objective = False
                    self.unknown_setting(tokens[0], file, previous)
                previous = setting
                continue
            previous = setting
            in_objective = setting.data == "objective"
            key = setting.data
            if key in spans:
                self.errors.error(
                    span,
                    f"setting '{key.replace('_', ' ')}' is given twice",
                    notes=[(spans[key], "first given here")],
                )
                continue
            spans[key] = span
            if key == "objective":
                self.objective_word(tokens[0], file, objective)
                continue
            if key == "map":
                self.map_file(tokens[0], file, maps, map_spans)
                continue
            if key in choices:
                word = str(tokens[0])
                if word not in choices[key]:
                    self.errors.error(
                        span_of(tokens[0], file),
                        f"unknown {key} '{word}'",
                        did_you_mean(word, choices[key]) or f"{key}: " + " or ".join(choices[key]),
                    )
                    continue
                values[key] = word
                continue
            quantity = trees_of(setting.children)[0]
            qspan = span_of(quantity, file)
            if key == "radius":
                value = self.quantity(quantity, file, ("length",), "reach radius")
                self.positive(value, qspan, "reach radius")
                values["reach_radius"] = value
            elif key == "step":
                value = self.quantity(quantity, file, ("angle",), "step")
                self.positive(value, qspan, "step")
                if value is not None and 0 < value < MIN_STEP * (1 - 1e-12):
                    self.errors.error(
                        qspan, "step must be at least 1 deg",
                        f"a step of {math.degrees(value):g} deg tries "
                        f"{_turns(value):,} turns at every point; 1 deg is 360",
                    )
                    value = None
                values["step"] = value
            elif key == "time_limit":
                value = self.quantity(quantity, file, ("time",), "time limit")
                self.positive(value, qspan, "time limit")
                values["time_limit"] = value
            else:
                value = self.quantity(quantity, file, ("number",), key)
                least = 1 if key == "samples" else 0
                if value is not None and (value != int(value) or value < least):
                    self.errors.error(qspan, f"{key} must be a whole number of at least {least}")
                    value = None
                if key == "samples" and value is not None and value > MAX_SAMPLES:
                    self.errors.error(qspan, f"samples must be at most {MAX_SAMPLES:,}")
                    value = None
                if key == "seed" and value is not None and value > MAX_SEED:
                    self.errors.error(
                        qspan, f"seed must be at most {MAX_SEED:,}",
                        "the solver (CP-SAT) takes a 32-bit seed",
                    )
                    value = None
                values[key] = int(value) if value is not None else None
        if objective:
            values["objective"] = tuple(objective)
        if maps:
            values["maps"] = tuple(maps)
            values["map_spans"] = tuple(map_spans)
        clean = {k: v for k, v in values.items() if v is not None}
        settings = Settings(**clean, spans=spans)
        attempts = settings.samples * _turns(settings.step)
        if attempts > MAX_ATTEMPTS and ("samples" in clean or "step" in clean):
            where = spans["step"] if "step" in clean else spans["samples"]
            self.errors.error(
                where,
                f"samples {settings.samples:,} with a step of {math.degrees(settings.step):g} "
                f"deg make {attempts:,} IK attempts per reachability index; at most "
                f"{MAX_ATTEMPTS:,}",
                "fewer samples or a larger step (each index would take minutes and gigabytes)",
            )
        return settings

    def map_file(self, token: Token, file: str, maps: list[str], spans: list[Span]) -> None:
        """One file of `map "a.zarr", "b.zarr"`: a path relative to the spec's folder, read
        (and checked against the agents' models) by the reachability stage."""
        name = string_of(token)
        span = span_of(token, file)
        if not name:
            self.errors.error(span, "a map needs a file name")
            return
        if name in maps:
            self.errors.error(span, f"map '{name}' is given twice",
                              notes=[(spans[maps.index(name)], "first given here")])
            return
        maps.append(name)
        spans.append(span)

    def objective_word(self, token: Token, file: str, objective: list[str]) -> None:
        word = str(token)
        allowed = OBJECTIVES
        if word not in allowed:
            self.errors.error(
                span_of(token, file),
                f"unknown objective '{word}'",
                did_you_mean(word, allowed) or "objective: cost, makespan (either order)",
            )
        elif word in objective:
            self.errors.error(span_of(token, file), f"objective '{word}' is given twice")
        else:
            objective.append(word)

    def unknown_setting(self, token: Token, file: str, previous: Tree | None) -> None:
        """A word where a setting starts: a misspelt setting, or a unit the language lacks."""
        word = str(token)
        span = span_of(token, file)
        if previous is not None and self._unitless_number_before(previous, token, file):
            self.errors.error(
                span, f"unknown unit '{word}'", "the units are " + " ".join(UNITS)
            )
            return
        self.errors.error(
            span,
            f"unknown setting '{word}'",
            did_you_mean(word, SETTING_NAMES) or "settings: " + ", ".join(SETTING_NAMES),
        )

    def _unitless_number_before(self, previous: Tree, token: Token, file: str) -> bool:
        """True when `previous` ends in a number without unit, and only spaces lead to `token`."""
        last = previous.children[-1] if previous.children else None
        if not isinstance(last, Tree) or last.data != "quantity" or unit_of(last) is not None:
            return False
        return self._only_spaces_between(previous, token, file)

    def _only_spaces_between(self, previous: Tree, token: Token, file: str) -> bool:
        """True when only spaces (no comma, no line break) separate `previous` from `token`."""
        end = getattr(previous.meta, "end_pos", None)
        start = token.start_pos
        text = self.texts.get(file, "")
        if end is None or start is None or not 0 <= end <= start <= len(text):
            return False
        return text[end:start].strip(" \t") == ""
