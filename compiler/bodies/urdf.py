"""Reading a URDF for the agents' models: the kinematic tree and the limits, nothing else.

Reachability (eq. 2) and effort (eqs. 4-6) only need the kinematic tree and the joint limits, so
the geometry is dropped before anything parses the file: example-robot-data's URDFs fail to load
in placo on `package://` meshes even with `Flags.ignore_collisions` (measured), and a user's URDF
may name meshes that are not on this machine. What urdfdom would refuse with a terse message
(malformed XML, xacro, a tree that is not one, a joint without limits) is said here in words.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

from compiler.base.text import CONTROL, shown

MOVABLE = ("revolute", "continuous", "prismatic")
"""URDF joint types the reachability index can move; `fixed` joints are folded into their links."""

UNSUPPORTED = ("floating", "planar")

CONTINUOUS_RANGE = 2.0 * math.pi
"""A continuous joint becomes revolute on [-2 pi, 2 pi]: every angle twice over, so an IK step
never meets a limit that the real joint does not have, and q stays one number per joint."""


class ModelError(Exception):
    """A URDF that cannot serve as an agent model; the lead turns it into a spec diagnostic."""

    def __init__(self, message: str, hint: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.hint = hint

    def __str__(self) -> str:
        return self.message if self.hint is None else f"{self.message} ({self.hint})"


def read_urdf(path: str | Path) -> str:
    """The text of a URDF file, with a ModelError instead of an OSError.

    Read as every input is (compiler.base.safe_read): a regular file of bounded size, so a FIFO,
    a device or a loop of symbolic links is an error that says so, never a hang."""
    from compiler.base.safe_read import URDF_LIMIT, ReadError, read_text

    file = Path(path)
    if not os.path.lexists(file):
        where = file.parent if str(file.parent) not in ("", ".") else Path.cwd()
        near = sorted(p.name for p in where.glob("*.urdf")) if where.is_dir() else []
        hint = f"URDF files there: {', '.join(near)}" if near else "check the path in `urdf`"
        raise ModelError(f"URDF file not found: {file}", hint)
    try:
        return read_text(file, limit=URDF_LIMIT, what="a URDF")
    except ReadError as error:
        raise ModelError(f"cannot read URDF file {file}: {error.reason}") from None


def _revolute_or_checked(joint: ET.Element, source: str) -> bool:
    """A continuous joint made revolute over CONTINUOUS_RANGE; a joint we cannot use refused.
    True for a joint that moves."""
    name, kind = joint.get("name", "?"), joint.get("type", "")
    if kind in UNSUPPORTED:
        raise ModelError(
            f"{source}: joint '{name}' is of type '{kind}'",
            "rolecast handles revolute, continuous, prismatic and fixed joints",
        )
    if kind == "continuous":
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit", effort="0", velocity="0")
        limit.set("lower", repr(-CONTINUOUS_RANGE))
        limit.set("upper", repr(CONTINUOUS_RANGE))
    elif kind in ("revolute", "prismatic") and joint.find("limit") is None:
        raise ModelError(
            f"{source}: {kind} joint '{name}' has no <limit>",
            'add <limit lower="..." upper="..." effort="..." velocity="..."/>',
        )
    if kind in MOVABLE:
        _check_motion(joint, name, kind, source)
    return kind in MOVABLE


def clean_urdf(text: str, source: str = "URDF") -> str:
    """The URDF with no geometry, its continuous joints made revolute, checked for what we need.

    Malformed XML, a root that is not `<robot>`, unexpanded xacro, unsupported joint types and a
    tree with no movable joint are reported here, with the line where possible, instead of as the
    terse errors urdfdom prints.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        line, column = error.position
        raise ModelError(
            f"{source} is not well-formed XML: {_parse_reason(error)} at line {line}, "
            f"column {column + 1}",
            "a URDF is an XML file whose root element is <robot>",
        ) from None
    if root.tag != "robot":
        raise ModelError(f"{source} is not a URDF: its root element is <{root.tag}>, not <robot>")
    for element in root.iter():
        for attribute, value in element.attrib.items():
            if CONTROL.search(value):  # a joint's name is quoted in messages: never a command
                raise ModelError(f"{source}: the {attribute} of a <{element.tag}> holds a "
                                 f"control character ({shown(value)!r})")
    if any(element.tag.startswith("{") or ":" in element.tag for element in root.iter()):
        raise ModelError(
            f"{source} contains xacro or other namespaced elements",
            "expand it first: `xacro model.urdf.xacro > model.urdf`",
        )
    for link in root.iter("link"):
        for child in [c for c in link if c.tag in ("visual", "collision")]:
            link.remove(child)
    _check_tree(root, source)
    movable = sum(_revolute_or_checked(joint, source) for joint in root.iter("joint"))
    if movable == 0:
        raise ModelError(
            f"{source}: robot '{root.get('name', '?')}' has no movable joints",
            "reachability needs at least one revolute, continuous or prismatic joint",
        )
    return ET.tostring(root, encoding="unicode")


def _check_motion(joint: ET.Element, name: str, kind: str, source: str) -> None:
    """What pinocchio takes without a word and turns into NaN or an empty range: an axis of
    zero length (its unit vector is 0/0) and a lower limit above the upper one."""
    axis = joint.find("axis")
    if axis is not None and axis.get("xyz") is not None:
        values = [float(v) for v in str(axis.get("xyz")).split()]
        if len(values) != 3 or not all(math.isfinite(v) for v in values) or not any(values):
            raise ModelError(f"{source}: joint '{name}': <axis xyz=\"{axis.get('xyz')}\"> is "
                             "not a direction", "give three numbers, not all zero, e.g. 0 0 1")
    limit = joint.find("limit")
    if limit is not None and kind != "continuous":
        lower, upper = float(limit.get("lower", "0")), float(limit.get("upper", "0"))
        if lower > upper:
            raise ModelError(f"{source}: joint '{name}': its lower limit {lower:g} is above its "
                             f"upper limit {upper:g}")


def _check_tree(root: ET.Element, source: str) -> None:
    """What urdfdom would refuse with a bare "not a valid URDF model" (and a line on stderr)."""
    links = [link.get("name", "") for link in root.findall("link")]
    parents: dict[str, str] = {}
    for joint in root.findall("joint"):
        name = joint.get("name", "?")
        for role in ("parent", "child"):
            element = joint.find(role)
            link = element.get("link") if element is not None else None
            if link not in links:
                raise ModelError(
                    f"{source}: joint '{name}' names {role} link '{link}', which is not defined"
                    if link else f"{source}: joint '{name}' has no <{role} link=...>",
                    f"links: {', '.join(links)}" if links else None,
                )
        child = joint.find("child").get("link", "")  # type: ignore[union-attr]
        if child in parents:
            raise ModelError(f"{source}: link '{child}' is the child of two joints, "
                             f"'{parents[child]}' and '{name}'")
        parents[child] = name
        for element in joint.iter():
            for attribute in ("xyz", "rpy", "lower", "upper", "effort", "velocity"):
                text = element.get(attribute)
                if text is None:
                    continue
                try:
                    [float(v) for v in text.split()]
                except ValueError:
                    raise ModelError(f"{source}: joint '{name}': <{element.tag} "
                                     f"{attribute}=\"{text}\"> is not a number") from None
    roots = [link for link in links if link not in parents]
    if len(roots) != 1:
        raise ModelError(
            f"{source}: a URDF has one root link, this one has {len(roots)}"
            + (f": {', '.join(roots)}" if roots else ""),
            "every link but the root must be the child of exactly one joint",
        )


def _parse_reason(error: ET.ParseError) -> str:
    reason = str(error)
    return reason.split(":", 1)[0] if ":" in reason else reason
