"""The skills a task is made of, one small object each: the registry every stage reads.

The paper's Table I (after Huckaby and Christensen's taxonomy of assembly actions) names the
skills; what rolecast needs to know of each is here and nowhere else: how long it takes when a
use gives no `for`, whether its held load is its subject part, whether it may push with a
`force`, and whether it happens at one pose or along a path between the poses around it. The
language checks uses against it, the cost stage places the tool centre point by it, and the
pictures draw by it, each asking the skill rather than comparing its name with a word.

Adding a skill: one `Skill` in `SKILL_KINDS` (and a row in docs/language.md's table).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Skill:
    name: str
    duration_s: float
    """Nominal duration when a use has no `for`. The paper takes durations from the production
    requirements; these are round figures for a bench-top cell (docs/language.md), and every
    example that reproduces the paper states its own with `for`."""
    holds_subject: bool
    """Its held load is its first part (the part being moved, aligned, inserted or held)."""
    takes_force: bool
    """It may apply a `force` along the tool axis."""
    along_path: bool = False
    """It happens along the straight path from the pose before it to the pose after it (it has
    no pose of its own; its effort is summed over the path's points, and it has no D)."""


SKILL_KINDS: dict[str, Skill] = {s.name: s for s in (
    Skill("align", 15.0, holds_subject=True, takes_force=False),
    Skill("pickup", 5.0, holds_subject=True, takes_force=False),
    Skill("insert", 10.0, holds_subject=True, takes_force=True),
    Skill("slide", 10.0, holds_subject=True, takes_force=True),
    Skill("retract", 5.0, holds_subject=False, takes_force=False),
    Skill("transport", 10.0, holds_subject=True, takes_force=False, along_path=True),
    Skill("place", 5.0, holds_subject=True, takes_force=False),
    Skill("tool", 30.0, holds_subject=False, takes_force=True),
    Skill("drill", 20.0, holds_subject=False, takes_force=True),
    Skill("hold", 30.0, holds_subject=True, takes_force=False),
)}
"""In the order of the paper's Table I."""


def along_path(skill: str) -> bool:
    """A skill that moves along a path; False for a name that is no skill (the language has
    already reported it)."""
    kind = SKILL_KINDS.get(skill)
    return kind is not None and kind.along_path
