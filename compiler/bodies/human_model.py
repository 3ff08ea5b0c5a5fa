"""The 31-DOF human worker of section III.B, written as a URDF scaled to a stature and a mass.

The paper treats the worker "in the same way as the model of a floating-base humanoid robot": a
kinematic tree whose link lengths and joint limits come from anthropometric tables. Every number
used here comes from `compiler.bodies.anthropometry`, which names its source; this module only turns
those fractions of stature H and body mass M into links, joints and frames.

Degrees of freedom (31 revolute joints)
---------------------------------------
legs 2 x 6, arms 2 x 7, torso 3, neck 2. With x forward, y to the left and z up, every link
frame but the palm TCPs is parallel to the world in the neutral pose (standing upright, arms
hanging, palms facing the thighs, feet flat), and each joint's positive direction is the
anatomical motion its name ends with. Axes are given for the left side; the right side is its
mirror image (x and z components negated), so the same angle is the same anatomical motion on
both sides.

==========================  ===========  ==========================================
joint                       axis (left)  positive direction
==========================  ===========  ==========================================
{side}_hip_flexion          (0, -1, 0)   flexion (thigh forward)
{side}_hip_abduction        (1, 0, 0)    abduction (thigh outward)
{side}_hip_rotation         (0, 0, -1)   internal rotation
{side}_knee_flexion         (0, 1, 0)    flexion (shank backward)
{side}_ankle_flexion        (0, -1, 0)   dorsiflexion (toes up)
{side}_ankle_inversion      (-1, 0, 0)   inversion (sole turned inward)
{side}_shoulder_flexion     (0, -1, 0)   flexion (arm forward)
{side}_shoulder_abduction   (1, 0, 0)    abduction (arm outward)
{side}_shoulder_rotation    (0, 0, -1)   internal rotation
{side}_elbow_flexion        (0, -1, 0)   flexion (forearm forward)
{side}_forearm_pronation    (0, 0, -1)   pronation (palm turned backward)
{side}_wrist_flexion        (-1, 0, 0)   flexion (hand toward the palm)
{side}_wrist_deviation      (0, -1, 0)   radial deviation (hand toward the thumb)
torso_flexion               (0, 1, 0)    flexion (trunk forward)
torso_lateral               (-1, 0, 0)   lateral flexion to the left
torso_rotation              (0, 0, 1)    rotation to the left
neck_flexion                (0, 1, 0)    flexion (head forward)
neck_rotation               (0, 0, 1)    rotation to the left
==========================  ===========  ==========================================

The hip, shoulder and torso are Euler sequences (flexion, then ab/adduction or lateral bend,
then axial rotation), the order joint-coordinate systems use for these joints; the forearm turns
about its own long axis, so pronation changes the palm's direction but not the wrist's position.
The torso joints sit at the omphalion (de Leva's split between lower and middle trunk), the neck
joints at C7, the shoulders at the glenohumeral centres.

Frames (fixed-joint links)
--------------------------
- `pelvis` (root): on the floor midway between the ankles, so that with the floating base at the
  identity the model stands on z = 0 at the origin. It carries the lower trunk's mass.
- `waist`: on the pelvis at the hip-centre height, the frame the IK holds still (III.B).
- `left_foot` / `right_foot`: soles, on the floor 0.039 H below the ankle joints, level.
- `left_hand` / `right_hand`: palm tool centre points, 0.4 x Winter's hand length beyond the
  wrist centre along the hand. Their z axis is the palm normal, pointing out of the palm, so a
  reachability target whose z axis points at the object (eq. 2: z along the radius, towards the
  sphere's centre) is a palm facing the object, as in a grasp; x points to the thumb side
  (forward in the neutral pose) and y = z x x.
- `head_top`: the vertex, so stature is the height of `head_top` above the soles.

Dimensions: de Leva's joint-centre segment lengths as fractions of his reference stature (thigh,
shank, upper arm, forearm, hand, trunk subsegments, vertex-C7), Winter's ankle height, hip and
shoulder widths; the shoulder joint centre is placed de Leva's upper-arm length above Winter's
elbow height (Winter's 0.818 H "shoulder" is the acromion, above the joint centre). Masses are de
Leva's male percentages of M, centres of mass lie along the segments at de Leva's fractions, and
the diagonal inertias are m (r L)^2 from his radii of gyration. The male tables are used for
everyone: the generator takes stature and mass only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from compiler.base.defaults import HEIGHT_RANGE_M, MASS_RANGE_KG
from compiler.bodies.anthropometry import (
    DE_LEVA_MALE,
    HEEL_BEHIND_ANKLE,
    JOINT_RANGE,
    JOINT_SPEED_RAD_S,
    JOINT_STRENGTH,
    PALM_TCP_FRACTION,
    STRENGTH_MASS_KG,
    WINTER_FRACTIONS,
    length_fraction,
)

SIDES = ("left", "right")

LEG = ("hip_flexion", "hip_abduction", "hip_rotation", "knee_flexion", "ankle_flexion",
       "ankle_inversion")
ARM = ("shoulder_flexion", "shoulder_abduction", "shoulder_rotation", "elbow_flexion",
       "forearm_pronation", "wrist_flexion", "wrist_deviation")

LEG_JOINTS: dict[str, tuple[str, ...]] = {s: tuple(f"{s}_{j}" for j in LEG) for s in SIDES}
"""Each leg's joints, hip to ankle."""

ARM_JOINTS: dict[str, tuple[str, ...]] = {s: tuple(f"{s}_{j}" for j in ARM) for s in SIDES}
"""Each arm's joints, shoulder to wrist: the joints whose fatigue enters V for the loaded arm."""

TORSO_JOINTS: tuple[str, ...] = ("torso_flexion", "torso_lateral", "torso_rotation")
NECK_JOINTS: tuple[str, ...] = ("neck_flexion", "neck_rotation")

JOINT_NAMES: tuple[str, ...] = (
    *LEG_JOINTS["left"], *LEG_JOINTS["right"], *TORSO_JOINTS, *ARM_JOINTS["left"],
    *NECK_JOINTS, *ARM_JOINTS["right"],
)
"""All 31 joints, in the order of the URDF and of pinocchio's and placo's configuration vector
(the URDF parser visits a link's children in name order: left arm, neck, right arm)."""

FRAMES: tuple[str, ...] = ("waist", "left_foot", "right_foot", "left_hand", "right_hand",
                           "head_top")

Vector = tuple[float, float, float]

_LEFT_AXIS: dict[str, Vector] = {
    "hip_flexion": (0.0, -1.0, 0.0),
    "hip_abduction": (1.0, 0.0, 0.0),
    "hip_rotation": (0.0, 0.0, -1.0),
    "knee_flexion": (0.0, 1.0, 0.0),
    "ankle_flexion": (0.0, -1.0, 0.0),
    "ankle_inversion": (-1.0, 0.0, 0.0),
    "shoulder_flexion": (0.0, -1.0, 0.0),
    "shoulder_abduction": (1.0, 0.0, 0.0),
    "shoulder_rotation": (0.0, 0.0, -1.0),
    "elbow_flexion": (0.0, -1.0, 0.0),
    "forearm_pronation": (0.0, 0.0, -1.0),
    "wrist_flexion": (-1.0, 0.0, 0.0),
    "wrist_deviation": (0.0, -1.0, 0.0),
}
_MIDLINE_AXIS: dict[str, Vector] = {
    "torso_flexion": (0.0, 1.0, 0.0),
    "torso_lateral": (-1.0, 0.0, 0.0),
    "torso_rotation": (0.0, 0.0, 1.0),
    "neck_flexion": (0.0, 1.0, 0.0),
    "neck_rotation": (0.0, 0.0, 1.0),
}


def joint_axis(joint: str) -> Vector:
    """The axis of a model joint, by its full name (`left_elbow_flexion`, `torso_rotation`)."""
    if joint in _MIDLINE_AXIS:
        return _MIDLINE_AXIS[joint]
    side, generic = joint.split("_", 1)
    x, y, z = _LEFT_AXIS[generic]
    # A mirror image turns an axial vector into minus its reflection: same motion, both sides.
    return (x, y, z) if side == "left" else (-x, y, -z)


def arm_role(joint: str) -> str:
    """A joint's name without its side (`left_elbow_flexion` -> `elbow_flexion`): the key of the
    side-independent tables, and what one capacity per arm joint is matched by, whichever arm
    the joint is on (a robot's joints have no side and stay as they are)."""
    for side in SIDES:
        if joint.startswith(side + "_"):
            return joint[len(side) + 1:]
    return joint


@dataclass(frozen=True)
class Body:
    """A link that carries mass: centre of mass and diagonal inertia in the link frame."""

    mass: float
    com: Vector
    inertia: Vector


@dataclass(frozen=True)
class Joint:
    """A URDF joint; its child link is massless unless `body_links` gives it a Body."""

    name: str
    parent: str
    child: str
    xyz: Vector
    rpy: Vector = (0.0, 0.0, 0.0)
    axis: Vector | None = None
    """None for a fixed joint."""


@dataclass(frozen=True)
class Dimensions:
    """Heights (above the soles) and widths of the neutral pose, in metres, for one stature."""

    height: float
    ankle: float
    knee: float
    hip: float
    omphalion: float
    xiphoid: float
    suprasternale: float
    shoulder: float
    c7: float
    hip_half_width: float
    shoulder_half_width: float
    upper_arm: float
    forearm: float
    palm_tcp: float
    foot: float

    @staticmethod
    def of(height: float) -> Dimensions:
        h = height
        ankle = WINTER_FRACTIONS["ankle height"] * h
        knee = ankle + length_fraction("shank") * h
        hip = knee + length_fraction("thigh") * h
        omphalion = hip + length_fraction("lower_trunk") * h
        xiphoid = omphalion + length_fraction("mid_trunk") * h
        upper_arm = length_fraction("upper_arm") * h
        return Dimensions(
            height=h, ankle=ankle, knee=knee, hip=hip, omphalion=omphalion, xiphoid=xiphoid,
            suprasternale=xiphoid + length_fraction("upper_trunk") * h,
            shoulder=WINTER_FRACTIONS["elbow height"] * h + upper_arm,
            c7=h - length_fraction("head_c7") * h,
            hip_half_width=0.5 * WINTER_FRACTIONS["hip width"] * h,
            shoulder_half_width=0.5 * WINTER_FRACTIONS["shoulder width"] * h,
            upper_arm=upper_arm,
            forearm=length_fraction("forearm") * h,
            palm_tcp=PALM_TCP_FRACTION * WINTER_FRACTIONS["hand"] * h,
            foot=length_fraction("foot") * h,
        )


def check_body(height: float, mass: float) -> None:
    """Raise ValueError unless stature and mass are finite and within the accepted ranges."""
    lo_h, hi_h = HEIGHT_RANGE_M
    lo_m, hi_m = MASS_RANGE_KG
    if not (math.isfinite(height) and lo_h <= height <= hi_h):
        raise ValueError(f"height must be between {lo_h:g} and {hi_h:g} m, got {height:g}")
    if not (math.isfinite(mass) and lo_m <= mass <= hi_m):
        raise ValueError(f"mass must be between {lo_m:g} and {hi_m:g} kg, got {mass:g}")


# -- inertial parameters ------------------------------------------------------------------------
_TOTAL_PCT = DE_LEVA_MALE["head"].mass_pct + sum(
    DE_LEVA_MALE[s].mass_pct for s in ("upper_trunk", "mid_trunk", "lower_trunk")
) + 2 * sum(
    DE_LEVA_MALE[s].mass_pct for s in ("upper_arm", "forearm", "hand", "thigh", "shank", "foot")
)
"""100.00 for de Leva's male table; dividing by it makes the link masses sum to M exactly."""


def _mass(segment: str, body_mass: float) -> float:
    return body_mass * DE_LEVA_MALE[segment].mass_pct / _TOTAL_PCT


def _radii(segment: str, height: float) -> tuple[float, float, float]:
    """(sagittal, transverse, longitudinal) radii of gyration in metres at this stature."""
    seg = DE_LEVA_MALE[segment]
    length = length_fraction(segment) * height
    return (seg.r_sag_pct / 100 * length, seg.r_trans_pct / 100 * length,
            seg.r_lon_pct / 100 * length)


def _long_body(segment: str, height: float, body_mass: float, com_z: float,
               palm_normal_y: bool = False) -> Body:
    """A segment hanging or standing along z, its centre of mass on the axis at `com_z`.

    In the neutral pose the forearm and hand are turned a quarter turn from the anatomical
    position (palms face the thighs, not forward), so their sagittal radius belongs to y.
    """
    m = _mass(segment, body_mass)
    sag, trans, lon = _radii(segment, height)
    rx, ry = (trans, sag) if palm_normal_y else (sag, trans)
    return Body(m, (0.0, 0.0, com_z), (m * rx * rx, m * ry * ry, m * lon * lon))


def _torso(dim: Dimensions, body_mass: float) -> Body:
    """Upper and middle trunk as one rigid body above the lumbar joints (parallel-axis sum)."""
    parts = []
    for segment, top in (("upper_trunk", dim.suprasternale), ("mid_trunk", dim.xiphoid)):
        seg = DE_LEVA_MALE[segment]
        length = length_fraction(segment) * dim.height
        z = top - seg.com_pct / 100 * length - dim.omphalion
        parts.append(_long_body(segment, dim.height, body_mass, z))
    m = sum(p.mass for p in parts)
    z_c = sum(p.mass * p.com[2] for p in parts) / m
    ixx = sum(p.inertia[0] + p.mass * (p.com[2] - z_c) ** 2 for p in parts)
    iyy = sum(p.inertia[1] + p.mass * (p.com[2] - z_c) ** 2 for p in parts)
    izz = sum(p.inertia[2] for p in parts)
    return Body(m, (0.0, 0.0, z_c), (ixx, iyy, izz))


def _foot(dim: Dimensions, body_mass: float) -> Body:
    """The foot lies along x: its longitudinal radius belongs to x, its sagittal one to z."""
    m = _mass("foot", body_mass)
    sag, trans, lon = _radii("foot", dim.height)
    x = (DE_LEVA_MALE["foot"].com_pct / 100 - HEEL_BEHIND_ANKLE) * dim.foot
    return Body(m, (x, 0.0, -0.5 * dim.ankle), (m * lon * lon, m * trans * trans, m * sag * sag))


def _com_below(segment: str, height: float) -> float:
    """Centre of mass of a segment that hangs from its proximal joint (negative z)."""
    return -DE_LEVA_MALE[segment].com_pct / 100 * length_fraction(segment) * height


def body_links(dim: Dimensions, body_mass: float) -> dict[str, Body]:
    h = dim.height
    lower = DE_LEVA_MALE["lower_trunk"]
    length_low = length_fraction("lower_trunk") * h
    head_len = length_fraction("head_c7") * h
    bodies = {
        "pelvis": _long_body("lower_trunk", h, body_mass,
                             dim.omphalion - lower.com_pct / 100 * length_low),
        "torso": _torso(dim, body_mass),
        "head": _long_body("head", h, body_mass,
                           (1 - DE_LEVA_MALE["head_c7"].com_pct / 100) * head_len),
    }
    for side in SIDES:
        bodies[f"{side}_thigh"] = _long_body("thigh", h, body_mass, _com_below("thigh", h))
        bodies[f"{side}_shank"] = _long_body("shank", h, body_mass, _com_below("shank", h))
        bodies[f"{side}_foot_segment"] = _foot(dim, body_mass)
        bodies[f"{side}_upper_arm"] = _long_body("upper_arm", h, body_mass,
                                                 _com_below("upper_arm", h))
        bodies[f"{side}_forearm"] = _long_body("forearm", h, body_mass,
                                               _com_below("forearm", h), palm_normal_y=True)
        bodies[f"{side}_hand_segment"] = _long_body("hand", h, body_mass, _com_below("hand", h),
                                                    palm_normal_y=True)
    return bodies


# -- kinematic tree -----------------------------------------------------------------------------
def _chain(parent: str, joints: Sequence[str], body: str, xyz: Vector) -> list[Joint]:
    """Joints that meet at one point: the first is placed at `xyz`, massless links between."""
    out = []
    for i, name in enumerate(joints):
        child = body if i == len(joints) - 1 else f"{name}_link"
        out.append(Joint(name, parent, child, xyz if i == 0 else (0.0, 0.0, 0.0),
                         axis=joint_axis(name)))
        parent = child
    return out


def _leg(dim: Dimensions, side: str) -> list[Joint]:
    sign = 1.0 if side == "left" else -1.0
    leg = LEG_JOINTS[side]
    return [
        *_chain("pelvis", leg[:3], f"{side}_thigh", (0.0, sign * dim.hip_half_width, dim.hip)),
        *_chain(f"{side}_thigh", leg[3:4], f"{side}_shank", (0.0, 0.0, dim.knee - dim.hip)),
        *_chain(f"{side}_shank", leg[4:], f"{side}_foot_segment",
                (0.0, 0.0, dim.ankle - dim.knee)),
        Joint(f"{side}_foot_joint", f"{side}_foot_segment", f"{side}_foot",
              (0.0, 0.0, -dim.ankle)),
    ]


def _arm(dim: Dimensions, side: str) -> list[Joint]:
    sign = 1.0 if side == "left" else -1.0
    arm = ARM_JOINTS[side]
    return [
        *_chain("torso", arm[:3], f"{side}_upper_arm",
                (0.0, sign * dim.shoulder_half_width, dim.shoulder - dim.omphalion)),
        *_chain(f"{side}_upper_arm", arm[3:5], f"{side}_forearm", (0.0, 0.0, -dim.upper_arm)),
        *_chain(f"{side}_forearm", arm[5:], f"{side}_hand_segment", (0.0, 0.0, -dim.forearm)),
        # z = palm normal (medial in the neutral pose), x = thumb side (forward): a quarter turn
        # about x, one way or the other because the palms face each other.
        Joint(f"{side}_hand_joint", f"{side}_hand_segment", f"{side}_hand",
              (0.0, 0.0, -dim.palm_tcp), (sign * math.pi / 2, 0.0, 0.0)),
    ]


def _neck(dim: Dimensions) -> list[Joint]:
    return [
        *_chain("torso", NECK_JOINTS, "head", (0.0, 0.0, dim.c7 - dim.omphalion)),
        Joint("head_top_joint", "head", "head_top", (0.0, 0.0, dim.height - dim.c7)),
    ]


def joint_tree(dim: Dimensions) -> list[Joint]:
    """Every joint, in JOINT_NAMES order (the order the URDF parsers number them in)."""
    return [
        Joint("waist_joint", "pelvis", "waist", (0.0, 0.0, dim.hip)),
        *_leg(dim, "left"),
        *_leg(dim, "right"),
        *_chain("pelvis", TORSO_JOINTS, "torso", (0.0, 0.0, dim.omphalion)),
        *_arm(dim, "left"),
        *_neck(dim),
        *_arm(dim, "right"),
    ]


def joint_limits(joint: str, body_mass: float) -> tuple[float, float, float, float]:
    """(lower, upper, effort, velocity) of a revolute joint, from the cited tables.

    The effort limit is the weaker direction's peak isometric moment, the moment the joint can
    hold either way, scaled linearly with body mass.
    """
    generic = arm_role(joint)
    rom = JOINT_RANGE[generic]
    strength = JOINT_STRENGTH[generic]
    effort = min(strength.positive_nm, strength.negative_nm) * body_mass / STRENGTH_MASS_KG
    speed = JOINT_SPEED_RAD_S[generic.split("_")[0]]
    return (-math.radians(rom.negative_deg), math.radians(rom.positive_deg), effort, speed)
