"""Kinematic models of the agents: any URDF loaded once for placo and pinocchio, in the agent frame.

An `AgentModel` is expressed in the agent's own frame: a robot's base link is the origin, a human
stands with the point between the soles at the origin, x forward, z up. The reachability stage
works in that frame only (a pose is mapped into it first, as in section III.B of the paper);
`AgentModel.place` puts the model at its base pose in the world for the effort stage. The URDF
is cleaned first (compiler.bodies.urdf: no geometry, continuous joints made revolute).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import placo

from compiler.base.choices import AgentKind
from compiler.bodies.urdf import ModelError, clean_urdf
from compiler.language.spec import Placement

HUMAN_FRAMES = {"left_foot", "right_foot", "waist"}
"""Frames a human model must have: the soles and the waist are held where they stand (III.B)."""

HUMAN_HANDS = ("right_hand", "left_hand")
"""A human's default TCPs, the right hand first (who wins a tie: compiler.cost.hands.pick_hand)."""

TCP_NAMES = ("tcp", "tool0", "flange", "ee_link", "eef", "end_effector", "tool_link", "tool",
             "gripper", "hand")
"""Names a robot's tool frame conventionally has (a link's whole name or its last words, as in
`panda_hand_tcp`, `link_eef`, `arm_tool_link`), in order of preference, tried before the flange:
the tool centre point, then the flange (UR's `tool0`), the end effector, the gripper, the hand."""


def hand_of(kind: AgentKind, tcp: str) -> str | None:
    """A human's TCP as a hand ('left', 'right', or the frame's name when it is neither); None
    for a robot."""
    if kind != "human":
        return None
    return "left" if "left" in tcp else "right" if "right" in tcp else tcp


def _ends_with_word(name: str, word: str) -> bool:
    """`name` is `word` or ends with `_word`: `right_gripper` has the word gripper,
    `r_gripper_r_finger` does not."""
    return name == word or name.endswith("_" + word)


def _is_right(name: str) -> bool:
    """A right arm's link (`right_...`, `r_...`, `..._right...`): preferred, as a human's right
    hand is."""
    lowered = name.lower()
    return lowered.startswith(("right", "r_")) or "_right" in lowered


def rotation(rpy: tuple[float, float, float]) -> np.ndarray:
    """R = Rz(y) Ry(p) Rx(r), the convention of compiler/language/spec.py."""
    return np.asarray(pin.rpy.rpyToMatrix(*rpy))


def transform(placement: Placement) -> np.ndarray:
    """The 4x4 homogeneous transform of a spec placement."""
    matrix = np.eye(4)
    matrix[:3, :3] = rotation(placement.rpy)
    matrix[:3, 3] = placement.position
    return matrix


@dataclass(frozen=True)
class ChainJoint:
    """One joint the IK may move, as the batched pre-check in compiler/bodies/ik.py consumes it."""

    name: str
    q_index: int
    prismatic: bool
    axis: np.ndarray
    """Unit axis in the joint's own frame."""
    before: np.ndarray
    """4x4 constant transform from the previous free joint (or the chain's root) to this joint."""
    lower: float
    upper: float


@dataclass(frozen=True)
class Chain:
    """The free joints between the agent's frame and one TCP, with everything else held at rest."""

    tcp: str
    joints: tuple[ChainJoint, ...]
    after: np.ndarray
    """4x4 constant transform from the last free joint to the TCP."""
    root_origin: np.ndarray
    """Where the first free joint sits in the agent frame, with the rest held at rest."""
    reach: float
    """An upper bound on the distance from root_origin to the TCP (prismatic travel included)."""

    @property
    def lower(self) -> np.ndarray:
        return np.array([j.lower for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        return np.array([j.upper for j in self.joints])

    @property
    def q_indices(self) -> np.ndarray:
        return np.array([j.q_index for j in self.joints], dtype=int)


class AgentModel:
    """An agent's URDF loaded into placo (whose pinocchio model we also use), in the agent frame.

    A robot has a fixed base at the origin. A human is a floating-base model standing on the floor;
    with the soles and the waist held (section III.B), the joints that support them (the legs) and
    the base cannot move, so the IK masks them (compiler/bodies/ik.py) and checks by forward
    kinematics that the soles and the waist are where they stood."""

    def __init__(self, urdf: str, kind: AgentKind, source: str = "URDF") -> None:
        self.kind: AgentKind = kind
        self.source = source
        self.urdf = clean_urdf(urdf, source)
        try:
            self.robot = placo.RobotWrapper("", placo.Flags.ignore_collisions, self.urdf)
        except Exception as error:  # placo raises RuntimeError or worse on a bad tree
            raise ModelError(f"{source}: placo cannot load the model: {error}") from None
        self.model: pin.Model = self.robot.model
        self.data: pin.Data = self.model.createData()
        self.frames: tuple[str, ...] = tuple(
            f.name for f in self.model.frames if f.name not in ("universe", "root_joint")
        )
        self.joint_names: tuple[str, ...] = tuple(self.robot.joint_names())
        self.lower = self.model.lowerPositionLimit.copy()
        self.upper = self.model.upperPositionLimit.copy()
        self.masked: tuple[str, ...] = ()
        if kind == "human":
            missing = sorted(HUMAN_FRAMES - set(self.frames))
            if missing:
                raise ModelError(
                    f"{source}: a human model needs the frames {', '.join(missing)}",
                    "soles `left_foot`/`right_foot` and `waist` are held while the hands reach",
                )
            self.masked = self._support_joints(("left_foot", "right_foot", "waist"))
        self.rest = self._rest_configuration()
        self.fbase = self._standing_base() if kind == "human" else np.eye(4)
        self.rest[:7] = _se3_to_q(self.fbase)
        self.supports: dict[str, np.ndarray] = {}
        if kind == "human":
            self.supports = {name: self.frame_pose(self.rest, name) for name in
                             ("left_foot", "right_foot", "waist")}

    # -- frames and configurations -------------------------------------------------------------

    def check_frame(self, name: str) -> None:
        """Raise a ModelError naming the frames that exist when `name` is not one of them."""
        if name in self.frames:
            return
        links = [f.name for f in self.model.frames if f.type == pin.FrameType.BODY]
        close = difflib.get_close_matches(name, links, n=3) or difflib.get_close_matches(
            name, self.frames, n=3)
        hint = f"did you mean {' or '.join(repr(c) for c in close)}? " if close else ""
        raise ModelError(
            f"{self.source}: no frame '{name}' in the model",
            f"{hint}frames (links): {', '.join(links)}",
        )

    def default_tcp(self) -> tuple[str, ...]:
        """The TCP when the spec names none (the rule docs/language.md states).

        A human: both hands. A robot: the link with a tool-frame name (TCP_NAMES, in that order
        of preference; of several links with one name, the one most joints move, then a right
        arm's, then the first in the URDF); else the end of the arm's flange, where the arm ends
        before it branches into fingers. Links only: a fixed joint's frame shares its child
        link's name ending (Kinova's `..._joint_end_effector`) and must not make a tie.
        """
        if self.kind == "human":
            return tuple(h for h in HUMAN_HANDS if h in self.frames)
        links = [f for f in self.model.frames if f.type == pin.FrameType.BODY]
        depth = {f.name: len(self.model.supports[f.parentJoint]) for f in links}
        for wanted in TCP_NAMES:
            named = [f.name for f in links if _ends_with_word(f.name, wanted)]
            if named:
                return (min(named, key=lambda n: (-depth[n], not _is_right(n),
                                                  named.index(n))),)
        return (self._flange(links, depth),)

    def _flange(self, links: list[pin.Frame], depth: dict[str, int]) -> str:
        """The wrist is the last joint before the deepest links part ways (a right arm's, when
        there are two); its link, followed along fixed joints while the tree does not branch
        (a hand's fingers, a camera beside the flange end the walk)."""
        deepest = max(depth.values())
        ends = [f for f in links if depth[f.name] == deepest]
        ends = [f for f in ends if _is_right(f.name)] or ends
        paths = [list(self.model.supports[f.parentJoint]) for f in ends]
        common = 0
        while all(len(p) > common and p[common] == paths[0][common] for p in paths):
            common += 1
        wrist = paths[0][common - 1]
        on_wrist = {f.name for f in links if f.parentJoint == wrist}
        if not on_wrist:
            return ends[-1].name
        frames = self.model.frames
        children: dict[str, list[str]] = {}
        top: list[str] = []
        for frame in links:  # a link's parent link, through a fixed joint or a movable one
            parent = str(frames[frames[frame.parentFrame].parentFrame].name)
            children.setdefault(parent, []).append(frame.name)
            if frame.name in on_wrist and parent not in on_wrist:
                top.append(frame.name)
        link = top[0]
        while len(children.get(link, [])) == 1 and children[link][0] in on_wrist:
            link = children[link][0]
        return link

    def frame_pose(self, q: np.ndarray, name: str) -> np.ndarray:
        """4x4 pose of a frame in the agent frame at configuration q (pinocchio FK)."""
        fid = self.model.getFrameId(name)
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.asarray(self.data.oMf[fid].homogeneous).copy()

    def q_dict(self, q: np.ndarray) -> dict[str, float]:
        """Every joint of the URDF by name (rad or m); the floating base is not a joint."""
        return {name: float(q[self.model.idx_qs[self.model.getJointId(name)]])
                for name in self.joint_names}

    def q_vector(self, joints: Mapping[str, float]) -> np.ndarray:
        """A full configuration: these joint values, the rest pose (and standing base) elsewhere."""
        q = self.rest.copy()
        for name, value in joints.items():
            q[self.model.idx_qs[self.model.getJointId(name)]] = value
        return q

    def within_limits(self, q: np.ndarray, slack: float = 1e-9) -> bool:
        joints = slice(7, None)
        return bool(np.all(q[joints] >= self.lower[joints] - slack)
                    and np.all(q[joints] <= self.upper[joints] + slack))

    def place(self, joints: Mapping[str, float], base: Placement | None = None) -> None:
        """Set placo's robot to these joint values at its base pose in the world (for effort).

        The floating base goes to T_world_base @ T_base_fbase, so gravity and any world-frame force
        act on the agent as it stands in the cell; the joint values are the ones the reachability
        stage found in the agent frame, which the base pose does not change.
        """
        q = self.q_vector(joints)
        world = transform(base) if base is not None else np.eye(4)
        q[:7] = _se3_to_q(world @ self.fbase)
        self.robot.state.q = q
        self.robot.update_kinematics()

    # -- chains ----------------------------------------------------------------------------------

    def chain(self, tcp: str) -> Chain:
        """The joints that move `tcp`, minus masked ones, as constant transforms and axes."""
        self.check_frame(tcp)
        frame = self.model.frames[self.model.getFrameId(tcp)]
        support = [j for j in self.model.supports[frame.parentJoint] if j > 1]
        placed = _se3(self.fbase)
        pending = placed
        joints: list[ChainJoint] = []
        origin: np.ndarray | None = None
        reach = 0.0
        for jid in support:
            name = self.model.names[jid]
            pending = pending * self.model.jointPlacements[jid]
            if name in self.masked:
                pending = pending * _joint_motion(self.model, jid, self.rest)
                continue
            prismatic, axis = _joint_axis(self.model, jid, self.source)
            idx = self.model.idx_qs[jid]
            if origin is None:
                origin = np.asarray(pending.translation).copy()
            else:
                reach += float(np.linalg.norm(pending.translation))
            if prismatic:
                reach += max(abs(self.lower[idx]), abs(self.upper[idx]))
            joints.append(ChainJoint(name, idx, prismatic, axis, np.asarray(pending.homogeneous),
                                     float(self.lower[idx]), float(self.upper[idx])))
            pending = pin.SE3.Identity()
        if not joints:
            raise ModelError(
                f"{self.source}: no movable joint moves frame '{tcp}'",
                "pick a frame on a link downstream of a revolute or prismatic joint",
            )
        after = pending * frame.placement
        reach += float(np.linalg.norm(after.translation))
        assert origin is not None
        return Chain(tcp, tuple(joints), np.asarray(after.homogeneous), origin, reach)

    # -- internals -------------------------------------------------------------------------------

    def _support_joints(self, frames: tuple[str, ...]) -> tuple[str, ...]:
        names: list[str] = []
        for frame in frames:
            parent = self.model.frames[self.model.getFrameId(frame)].parentJoint
            for jid in self.model.supports[parent]:
                if jid > 1 and self.model.names[jid] not in names:
                    names.append(self.model.names[jid])
        return tuple(names)

    def _rest_configuration(self) -> np.ndarray:
        """The one seed every IK attempt starts from (warm starts lowered D, architecture.md).

        Each joint sits in the middle of its range, the configuration farthest from every limit;
        on the Panda it gave the same D as the usual "ready" pose at six poses (within 6 of 100
        points, measured) while the all-zero pose violates joint 4's limit. A human's masked
        (leg) joints sit at zero clipped into their limits, so the human stands straight.
        """
        q = pin.neutral(self.model)
        for jid in range(2, self.model.njoints):
            idx = self.model.idx_qs[jid]
            lo, hi = float(self.lower[idx]), float(self.upper[idx])
            standing = self.model.names[jid] in self.masked
            q[idx] = min(max(0.0, lo), hi) if standing else 0.5 * (lo + hi)
        return q

    def _standing_base(self) -> np.ndarray:
        """The floating base that puts the midpoint of the soles at the origin, level and facing x.

        The soles' heading (the mean of their x axes projected on the floor) defines forward, so a
        model whose pelvis frame is turned still stands facing the agent's x axis.
        """
        q = self.rest.copy()
        q[:7] = _se3_to_q(np.eye(4))
        left, right = self.frame_pose(q, "left_foot"), self.frame_pose(q, "right_foot")
        middle = np.eye(4)
        heading = left[:3, 0] + right[:3, 0]
        yaw = math.atan2(heading[1], heading[0])
        middle[:3, :3] = rotation((0.0, 0.0, yaw))
        middle[:3, 3] = 0.5 * (left[:3, 3] + right[:3, 3])
        return np.linalg.inv(middle)


def _se3(matrix: np.ndarray) -> pin.SE3:
    return pin.SE3(matrix[:3, :3].copy(), matrix[:3, 3].copy())


def _se3_to_q(matrix: np.ndarray) -> np.ndarray:
    return np.asarray(pin.SE3ToXYZQUAT(_se3(matrix)))


def _joint_axis(model: pin.Model, jid: int, source: str) -> tuple[bool, np.ndarray]:
    """(prismatic, unit axis) of a one-DOF joint, from pinocchio's joint model."""
    joint = model.joints[jid]
    short = joint.shortname()
    axes = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]),
            "Z": np.array([0.0, 0.0, 1.0])}
    if short in ("JointModelRX", "JointModelRY", "JointModelRZ"):
        return False, axes[short[-1]]
    if short in ("JointModelPX", "JointModelPY", "JointModelPZ"):
        return True, axes[short[-1]]
    if short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        axis = np.asarray(joint.extract().axis, dtype=float)
        return short.startswith("JointModelP"), axis / np.linalg.norm(axis)
    raise ModelError(f"{source}: joint '{model.names[jid]}' has an unsupported model {short}")


def _joint_motion(model: pin.Model, jid: int, q: np.ndarray) -> pin.SE3:
    """The motion of a held (masked) joint at its rest value."""
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    parent = model.parents[jid]
    return model.jointPlacements[jid].inverse() * data.oMi[parent].inverse() * data.oMi[jid]
