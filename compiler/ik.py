"""Our inverse kinematics loop: a batched numpy pre-check, then placo, then a check by FK.

placo's `KinematicsSolver.solve()` is one QP step, so the loop around it is ours, and so is the
decision of when a target counts as reached. A point of eq. (2) is reached only when placo's
configuration passes `PlacoIK.valid`: forward kinematics run afresh (pinocchio) puts the TCP
within `Tolerances` of the target frame, every joint is inside its limits, and a human's soles
and waist are where they stand. Nothing else adds to R.

Convergence test (both loops). After every step the error is measured by forward kinematics
(never by `task.error_norm()`, which reports the error from before the last step):
    e = max(|p - p*| / tol.position, angle(R^T R*) / tol.orientation)
The pre-check stops a row with success when e <= 1. placo stops with success when its
configuration is valid, with failure when e <= 1 yet it is not (a support or a limit). Either
stops with failure after `max_steps` (placo: `placo_steps` when started from the pre-check), or
when e has not fallen below `stall` times its value `window` steps earlier: the error stopped
improving. An early stop keeps D and is about 10x cheaper than a long fixed loop
(../shared/design/architecture.md).

Why a pre-check: an attempt takes placo 5-20 steps of 10-70 us, so placo alone at every
(point, turn) takes 26-140 ms per Panda index and 180-290 ms per human index here
(docs/performance.md). The pre-check takes the same damped Gauss-Newton step as placo's soft
frame task with its regularisation (lambda^2 = REGULARISATION), on all the sphere's frames at
once in numpy, from fixed seeds, keeping to the joint limits. placo then starts from the
pre-check's answer for that very frame (never from another frame's solution, which lowered D)
and its configuration is the one validated and reported; it usually needs one step.

Why several seeds (`start_seeds`, `LoopSettings.starts`): both loops are local, so from one
seed they miss frames whose solutions lie in another branch of the arm; D counts the frames
that have a solution. A frame that no seed solves counts as unreachable, as before; the
validity test is the same whichever seed found the configuration.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import placo

from compiler.kinematics import AgentModel, Chain


@dataclass(frozen=True)
class Tolerances:
    """What a valid IK solution must meet; part of the reachability cache key.

    1 mm is 1/25 of the sphere radius of eq. (2), so a solution is never credited to a point
    that is really a neighbour's; 0.01 rad (0.57 deg) is under 1/100 of the 60 deg turn step,
    so two turns of one frame are never confused. A human's soles and waist get the same.
    """

    position: float = 1e-3
    """m"""
    orientation: float = 1e-2
    """rad"""
    support_position: float = 1e-3
    """m: soles and waist of a human"""
    support_orientation: float = 1e-2
    """rad"""
    joint: float = 1e-9
    """rad or m: floating-point slack on the joint limits"""


REGULARISATION = 1e-4
"""Weight of placo's regularisation task (and the pre-check's damping lambda^2): without it,
undamped steps break the hard foot constraints of a human (../shared/design/architecture.md)."""


MAX_STEP = (0.1, 0.5)
"""m, rad: the largest position and rotation error one pre-check step aims to remove. Unclamped,
the first Gauss-Newton step from the seed threw every joint onto a limit and D fell to 0-5 of 100
at Panda poses where placo found 57-97 (measured); clamping the target error is the usual remedy
(S. R. Buss, "Introduction to inverse kinematics with Jacobian transpose, pseudoinverse and
damped least squares methods", 2004). Of six pairs tried over 11 Panda and human poses this one
gave the highest total D; larger ones were up to 15 % cheaper but lost up to 30 points."""


@dataclass(frozen=True)
class LoopSettings:
    """How long each loop may run; part of the cache key because they can change D."""

    max_steps: int = 40
    """No row of the paper's poses needed more than 25 (25 and 40 gave the same D, measured)."""
    window: int = 4
    stall: float = 0.9
    """Stop when e has not fallen below stall * (e window steps ago): 10 % in 4 steps. Stricter
    rules (3 steps, 20-30 %) were 10-40 % cheaper but lost up to all of D at storage_sp."""
    placo_steps: int = 12
    """Placo steps after the pre-check; a good pre-check answer needs one."""
    tail: int = 3
    """When this few rows are still iterating, the pre-check hands them to placo as they are:
    one batched step costs about 130 us whatever the batch, a placo step 30-70 us a row."""
    starts: int = 12
    """Seeds (`start_seeds`) tried on the frames that no earlier seed solved. One seed (the
    middle of the box) missed 5-11 of 100 points at the paper's four Panda poses that a
    brute-force search (31 starts per frame and turn) finds. Over 30 Panda spheres 8, 12, 16
    and 24 seeds found 2044, 2095, 2099 and 2102 points, and 32 seeds with every turn tried
    one by one 2104 (measured): 12 is where more seeds stop paying for their cost."""


def start_seeds(chain: Chain, count: int) -> np.ndarray:
    """The fixed IK seeds of a chain (count, n): the middle of the joint box, then points
    spread evenly over it.

    The IK is local, so one seed misses frames whose solutions lie in another branch (elbow or
    wrist flipped, a joint wound the other way), and D counts the frames that have a solution:
    further seeds are tried where the first fails. The seeds depend on the joint limits only,
    the same for every pose, job, worker and run, so D stays independent of job order.

    They are the additive recurrence u_i = frac(1/2 + i * alpha) with alpha_j = phi_n^-j, phi_n
    the root of x^(n+1) = x + 1 (M. Roberts, "The unreasonable effectiveness of quasirandom
    sequences", 2018): low-discrepancy in the whole box and in every joint alone for any
    count, and i = 0 is the middle of every range, the seed a single start used. (Halton
    points gave the same D at 30 Panda spheres and 9 human poses, measured, but with one prime
    base per joint the first dozen lie in the lower third of a tenth joint's range.) A named
    "ready" posture cannot be derived from a URDF alone, and the Panda's would not earn a
    place: added to the middle and five Halton points it found 2 more of 3200 points over 32
    spheres, and as the second seed fewer than one Halton point (2529 vs 2554, measured). A
    human chain's seeds set only its free joints (torso and arm); the masked legs stay put.
    """
    lower, upper = seed_box(chain)
    n = len(lower)
    phi = 2.0
    for _ in range(64):  # a contraction: converges to double precision well within 64 steps
        phi = (1.0 + phi) ** (1.0 / (n + 1))
    alpha = phi ** -np.arange(1.0, n + 1)
    unit = np.mod(0.5 + np.arange(max(1, count))[:, None] * alpha, 1.0)
    return lower + unit * (upper - lower)


TURN = 2.0 * math.pi


def periodic_joints(chain: Chain, lower: np.ndarray | None = None,
                    upper: np.ndarray | None = None) -> np.ndarray:
    """Which joints of the chain are revolute with a range of a whole turn or more.

    Such a joint reaches every angle, the UR5's six (+-2 pi) and a continuous joint's
    (compiler.kinematics.CONTINUOUS_RANGE) twice over: q and q +- 2 pi are one posture.
    """
    low = chain.lower if lower is None else lower
    high = chain.upper if upper is None else upper
    revolute = np.array([not j.prismatic for j in chain.joints])
    return revolute & (high - low >= TURN - 1e-9)


def seed_box(chain: Chain) -> tuple[np.ndarray, np.ndarray]:
    """The box the seeds spread over: the joint limits, except one turn centred in the range for
    a joint that turns all the way round (`periodic_joints`).

    Over +-2 pi the seeds would place every angle twice and cover the circle of postures
    unevenly; at control_box's hinge the UR5's seeds over +-2 pi missed 6 of the 94 of 100
    sphere points that an independent multi-start IK with angles wrapped to (-pi, pi] solves,
    and with the seeds spread over one turn none (measured, tests/test_costs_trust.py).
    """
    lower, upper = chain.lower.copy(), chain.upper.copy()
    periodic = periodic_joints(chain)
    middle = 0.5 * (lower + upper)
    lower[periodic] = middle[periodic] - 0.5 * TURN
    upper[periodic] = middle[periodic] + 0.5 * TURN
    return lower, upper


def _z_to(axis: np.ndarray) -> np.ndarray:
    """A rotation taking z onto the unit vector `axis`."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = helper - z * (helper @ z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def log3_batch(rot: np.ndarray) -> np.ndarray:
    """Rotation vectors of a batch of rotation matrices (B, 3, 3) -> (B, 3).

    The angle is exact; within 0.06 deg of pi the axis read from the skew part loses precision,
    which only turns the first step of a far-off attempt (the step is clamped anyway).
    """
    r = rot.reshape(-1, 9)
    cos = np.clip((r[:, 0] + r[:, 4] + r[:, 8] - 1.0) * 0.5, -1.0, 1.0)
    angle = np.arccos(cos)
    scale = 0.5 * angle / np.maximum(np.sqrt(1.0 - cos * cos), 1e-3)
    out = np.empty((len(r), 3))
    out[:, 0] = r[:, 7] - r[:, 5]
    out[:, 1] = r[:, 2] - r[:, 6]
    out[:, 2] = r[:, 3] - r[:, 1]
    out *= scale[:, None]
    return out


FULL, POSITION = 0, 1
"""Row modes of the pre-check: the whole TCP pose, or its position only (is the point reachable
at all, whatever the orientation?)."""


class BatchIK:
    """Damped least squares on many targets of one chain at once (the pre-check)."""

    def __init__(self, chain: Chain, tol: Tolerances, loop: LoopSettings) -> None:
        self.chain, self.tol, self.loop = chain, tol, loop
        self.lower, self.upper = chain.lower, chain.upper
        n = len(chain.joints)
        self._prismatic = np.array([j.prismatic for j in chain.joints])
        # Every joint frame is turned so that its axis is z (before @ A, A^T moved into the next
        # constant transform): then a joint's world axis is its frame's third column, and its
        # transform from the previous joint is c*G0 + s*G1 + G2, with (c, s) = (cos q, sin q)
        # for a revolute joint and (1, q) for a prismatic one.
        gens = np.zeros((n, 3, 4, 4))
        carry = np.eye(4)
        for i, joint in enumerate(chain.joints):
            align = np.eye(4)
            align[:3, :3] = _z_to(joint.axis)
            before = carry @ joint.before @ align
            carry = align.T
            rb, tb = before[:3, :3], before[:3, 3]
            if joint.prismatic:
                gens[i, 0, :3, :3] = rb
                gens[i, 1, :3, 3] = rb[:, 2]
            else:
                gens[i, 0, :3, 0], gens[i, 0, :3, 1] = rb[:, 0], rb[:, 1]
                gens[i, 1, :3, 0], gens[i, 1, :3, 1] = rb[:, 1], -rb[:, 0]
                gens[i, 2, :3, 2] = rb[:, 2]
            gens[i, 2, :3, 3] = tb
            gens[i, 2, 3, 3] = 1.0
        self._flat = gens.reshape(n, 3, 16)
        self._after = carry @ chain.after
        self._any_prismatic = bool(np.any(self._prismatic))
        self._periodic = periodic_joints(chain)
        self.turn_sign = self._turn_sign()

    def _turn_sign(self) -> int:
        """+1 (or -1) when the TCP's z axis lies on the last joint's axis, same (or opposite)
        sense; else 0.

        Then turning a target about its own z by phi is exactly moving the last joint by
        sign * phi: with the joint's frame turned so that its axis is z, the constant transform
        after it is a turn about z and a shift along z, which commutes with Rz. The arms of
        this project (the Panda's hand TCP, the UR5's tool0) are built this way; a human hand
        is not. compiler/dexterity.py uses it to solve all turns of eq. (2) as one problem.
        """
        if self._prismatic[-1]:
            return 0
        z, origin = self._after[:3, 2], self._after[:3, 3]
        if max(abs(z[0]), abs(z[1]), abs(origin[0]), abs(origin[1])) > 1e-9:
            return 0
        return 1 if z[2] > 0 else -1

    def with_limits(self, lower: np.ndarray, upper: np.ndarray) -> BatchIK:
        """The same pre-check with other joint limits (its kinematics are shared, not copied)."""
        other = copy.copy(self)
        other.lower, other.upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        other._periodic = periodic_joints(self.chain, other.lower, other.upper)
        return other

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """TCP rotation (B,3,3) and position (B,3), world joint axes and origins (n,B,3).

        The frames are kept as 3x4 affine blocks (the last row of a transform is constant),
        a quarter less work than 4x4 products and 10-30 % faster here (measured).
        """
        batch, n = q.shape
        qt = q.T
        coef = np.empty((n, batch, 3))
        if self._any_prismatic:
            coef[..., 0] = np.where(self._prismatic[:, None], 1.0, np.cos(qt))
            coef[..., 1] = np.where(self._prismatic[:, None], qt, np.sin(qt))
        else:
            np.cos(qt, out=coef[..., 0])
            np.sin(qt, out=coef[..., 1])
        coef[..., 2] = 1.0
        local = (coef @ self._flat).reshape(n, batch, 4, 4)
        frames = np.empty((n, batch, 3, 4))
        frames[0] = local[0, :, :3]
        for i in range(1, n):
            np.matmul(frames[i - 1], local[i], out=frames[i])
        tcp = frames[-1] @ self._after
        return tcp[:, :, :3], tcp[:, :, 3], frames[:, :, :, 2], frames[:, :, :, 3]

    def solve(self, points: np.ndarray, rotations: np.ndarray, mode: np.ndarray,
              seed: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q (B,n), reached (B,), unfinished (B,)) for each target from its seed.

        `seed` is one configuration (n,) for every row or one per row (B, n). `mode` says per
        row what must be reached: FULL or POSITION (module constants). Rows still converging
        when only `loop.tail` are left come back unfinished, for placo.
        """
        batch = len(points)
        q = np.array(np.broadcast_to(seed, (batch, len(self.lower))), dtype=float)
        reached = np.zeros(batch, dtype=bool)
        unfinished = np.zeros(batch, dtype=bool)
        # Working copies of the rows still iterating, compacted as rows finish.
        active = np.arange(batch)
        qa, pa, ra = q.copy(), points, rotations
        wa = np.where(mode == POSITION, 0.0, 1.0)
        history: list[np.ndarray] = []
        damping = REGULARISATION * np.eye(6)
        tol_p, tol_r = self.tol.position, self.tol.orientation
        for step in range(self.loop.max_steps + 1):
            rot, pos, axes, origins = self.forward(qa)
            err = np.empty((len(active), 6))
            err[:, :3] = pa - pos
            local = log3_batch(np.transpose(rot, (0, 2, 1)) @ ra)
            err[:, 3:] = (rot @ (local * wa[:, None])[..., None])[..., 0]
            squares = err * err
            norms = np.sqrt(np.stack((squares[:, 0] + squares[:, 1] + squares[:, 2],
                                      squares[:, 3] + squares[:, 4] + squares[:, 5])))
            score = np.maximum(norms[0] / tol_p, norms[1] / tol_r)
            done = score <= 1.0
            keep = ~done
            if len(history) >= self.loop.window:
                keep &= score < self.loop.stall * history[-self.loop.window]
            stop = (step == self.loop.max_steps or not keep.any()
                    or (keep.sum() <= self.loop.tail and step >= self.loop.window))
            if stop or not keep.all():
                q[active] = qa
                reached[active[done]] = True
                if stop:
                    unfinished[active[keep]] = step < self.loop.max_steps
                    break
                history = [h[keep] for h in history]
                active, qa, pa, ra, wa = active[keep], qa[keep], pa[keep], ra[keep], wa[keep]
                err, pos, score, norms = err[keep], pos[keep], score[keep], norms[:, keep]
                axes, origins = axes[:, keep], origins[:, keep]
            history = (history + [score])[-self.loop.window:]
            qa = self._step(qa, self._jacobian(axes, origins, pos, wa), err, norms, damping)
        return q, reached, unfinished

    def _jacobian(self, axes: np.ndarray, origins: np.ndarray, pos: np.ndarray,
                  weight: np.ndarray) -> np.ndarray:
        """Transposed world-frame geometric Jacobian (B, n, 6); rotation rows scaled by weight."""
        d = pos[None] - origins
        ax, ay, az = axes[..., 0], axes[..., 1], axes[..., 2]
        dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
        rows = np.empty((6,) + ax.shape)
        rows[0] = ay * dz - az * dy
        rows[1] = az * dx - ax * dz
        rows[2] = ax * dy - ay * dx
        rows[3:] = axes.transpose(2, 0, 1) * weight
        if self._any_prismatic:
            prism = self._prismatic[:, None]
            rows[:3] = np.where(prism, axes.transpose(2, 0, 1), rows[:3])
            rows[3:] = np.where(prism, 0.0, rows[3:])
        return np.ascontiguousarray(rows.transpose(2, 1, 0))

    def _step(self, q: np.ndarray, jt: np.ndarray, err: np.ndarray, norms: np.ndarray,
              damping: np.ndarray) -> np.ndarray:
        """One damped Gauss-Newton step; joints it would push past a limit are frozen, once.

        `norms` holds the position and rotation error norms (2, B); the error each step aims to
        remove is clamped to MAX_STEP, position and rotation apart. A joint that turns all the way
        round (`periodic_joints`) never meets its limit: past one end it goes on a turn earlier,
        the same posture, instead of being frozen there.
        """
        limit = np.minimum(1.0, np.asarray(MAX_STEP)[:, None] / np.maximum(norms, 1e-12))
        err = (err * np.repeat(limit.T, 3, axis=1))[..., None]
        jac = np.ascontiguousarray(np.transpose(jt, (0, 2, 1)))
        new = q + (jt @ np.linalg.solve(jac @ jt + damping, err))[..., 0]
        if self._periodic.any():
            new = self._wrap(new)
        hit = (new < self.lower) | (new > self.upper)
        rows = np.flatnonzero(hit.any(axis=1))
        if len(rows):
            j2t = jt[rows] * (~hit[rows])[:, :, None]
            j2 = np.ascontiguousarray(np.transpose(j2t, (0, 2, 1)))
            new[rows] = q[rows] + (j2t @ np.linalg.solve(j2 @ j2t + damping, err[rows]))[..., 0]
        return np.clip(new, self.lower, self.upper)

    def _wrap(self, q: np.ndarray) -> np.ndarray:
        """Periodic joints past a limit moved a whole turn back into their range."""
        over = self._periodic & (q > self.upper)
        under = self._periodic & (q < self.lower)
        return q - TURN * over + TURN * under


class PlacoIK:
    """placo's kinematics solver for one TCP of one agent, with our loop and our validity test."""

    def __init__(self, model: AgentModel, chain: Chain, tol: Tolerances,
                 loop: LoopSettings) -> None:
        self.model, self.chain, self.tol, self.loop = model, chain, tol, loop
        robot = model.robot
        solver = placo.KinematicsSolver(robot)
        solver.enable_joint_limits(True)
        solver.enable_velocity_limits(False)
        # Only the chain moves. For a human this holds the soles and the waist exactly where they
        # stand, which is what hard foot and waist tasks would ask; in this masked form the QP
        # stays well posed (hard foot tasks on a masked base raise a QR rank error in placo) and
        # is about 3x cheaper (37 vs 112 us a step on the 31-DOF human, measured).
        solver.mask_fbase(True)
        moving = {joint.name for joint in chain.joints}
        for name in model.joint_names:
            if name not in moving:
                solver.mask_dof(name)
        self.task = solver.add_frame_task(chain.tcp, np.eye(4))
        self.task.configure(chain.tcp, "soft", 1.0, 1.0)
        solver.add_regularization_task(REGULARISATION)
        self.solver = solver
        self._indices = chain.q_indices
        self._frame = model.model.getFrameId(chain.tcp)
        self._supports = [(model.model.getFrameId(name), where)
                          for name, where in model.supports.items()]
        self._lower = model.lower[7:] - tol.joint
        self._upper = model.upper[7:] + tol.joint

    def error(self, target: np.ndarray) -> float:
        """e of the convergence test at placo's current state (kinematics already updated)."""
        current = self.model.robot.get_T_world_frame(self.chain.tcp)
        d = current[:3, 3] - target[:3, 3]
        return max(math.sqrt(d @ d) / self.tol.position,
                   _angle(current[:3, :3], target[:3, :3]) / self.tol.orientation)

    def solve(self, target: np.ndarray, start: np.ndarray | None = None) -> np.ndarray | None:
        """A validated full configuration reaching `target`, or None.

        It starts from the chain values `start` (the pre-check's answer for this very target)
        or from the rest pose, and steps until the convergence test stops it; from a pre-check
        answer the first step usually ends it, leaving the error far inside the tolerance.
        """
        robot = self.model.robot
        q = self.model.rest.copy()
        if start is not None:
            q[self._indices] = start
        robot.state.q = q
        robot.update_kinematics()
        self.task.T_world_frame = target
        history: list[float] = []
        steps = self.loop.placo_steps if start is not None else self.loop.max_steps
        for _ in range(steps):
            try:
                self.solver.solve(True)
            except RuntimeError as error:
                # placo's QP has no step at all (a target 1e9 m away): no solution from here,
                # a failed attempt like any other, never an error of the compiler.
                if "QPError" in str(error):
                    return None
                raise
            robot.update_kinematics()
            solution = robot.state.q
            if self.valid(solution, target):
                return solution.copy()
            score = self.error(target)
            if score <= 1.0:
                return None  # at the target but not valid: a support moved, or a limit
            history.append(score)
            if (len(history) > self.loop.window
                    and score >= self.loop.stall * history[-1 - self.loop.window]):
                return None
        return None

    def valid(self, q: np.ndarray, target: np.ndarray) -> bool:
        """Forward kinematics (pinocchio, run afresh on q) against the tolerances and limits."""
        tol = self.tol
        joints = q[7:]
        if (joints < self._lower).any() or (joints > self._upper).any():
            return False
        pin.framesForwardKinematics(self.model.model, self.model.data, q)
        placed = self.model.data.oMf
        if not _close(placed[self._frame].homogeneous, target, tol.position, tol.orientation):
            return False
        return all(_close(placed[fid].homogeneous, where, tol.support_position,
                          tol.support_orientation) for fid, where in self._supports)


def _close(pose: np.ndarray, target: np.ndarray, distance: float, angle: float) -> bool:
    d = pose[:3, 3] - target[:3, 3]
    return bool(d @ d <= distance * distance) and _angle(pose[:3, :3], target[:3, :3]) <= angle


def _angle(current: np.ndarray, target: np.ndarray) -> float:
    """The angle of the rotation between two rotation matrices (rad)."""
    cos = (float(np.sum(current * target)) - 1.0) * 0.5
    return math.acos(max(-1.0, min(1.0, cos)))


def solve_target(batch: BatchIK, solver: PlacoIK, seeds: np.ndarray, position: np.ndarray,
                 rotation: np.ndarray | None = None) -> list[np.ndarray]:
    """Every distinct validated configuration that the seeds lead to at one TCP target.

    The one rule of the cost stage for an IK answer (a pose's representative configuration, a
    point of a transport's path): the pre-check runs from every seed (`start_seeds`) on the
    position, with the orientation too when `rotation` is given; placo starts from each answer
    and its configuration counts only when `PlacoIK.valid` passes, so every configuration
    returned puts the TCP within `Tolerances` of the target (1 mm; 0.01 rad where there is an
    orientation), inside the joint limits, a human's soles and waist where they stand. Without
    an orientation placo is asked for the orientation the pre-check ended with, which leaves it
    free. An empty list means no seed reached the target: the caller says so, it never
    substitutes a nearby answer. Configurations are full (model.nq) vectors, in seed order;
    two that differ by under 1 mrad on every joint (a whole turn apart on a periodic joint
    counts as equal) are one.
    """
    chain = batch.chain
    if float(np.linalg.norm(position - chain.root_origin)) > chain.reach + solver.tol.position:
        return []  # further from the chain's first joint than the chain is long: out for sure
    count = len(seeds)
    mode = FULL if rotation is not None else POSITION
    rotations = np.tile(np.eye(3) if rotation is None else rotation, (count, 1, 1))
    q, reached, unfinished = batch.solve(np.tile(position, (count, 1)), rotations,
                                         np.full(count, mode), seeds)
    ends = batch.forward(q)[0] if rotation is None else rotations
    periodic = periodic_joints(batch.chain)
    indices = batch.chain.q_indices
    found: list[np.ndarray] = []
    for k in np.flatnonzero(reached | unfinished):
        target = np.eye(4)
        target[:3, :3], target[:3, 3] = ends[k], position
        solution = solver.solve(target, q[k])
        if solution is None:
            continue
        values = solution[indices]
        if any(_same_posture(values, other[indices], periodic) for other in found):
            continue
        found.append(solution)
    return found


def _same_posture(a: np.ndarray, b: np.ndarray, periodic: np.ndarray) -> bool:
    delta = a - b
    delta = np.where(periodic, np.mod(delta + math.pi, TURN) - math.pi, delta)
    return bool(np.all(np.abs(delta) < 1e-3))


class PlacoPairIK:
    """placo with two TCPs at their targets at once: a human's two hands on one part.

    Both chains move (their shared trunk joints once); everything else is masked as in
    `PlacoIK`. A target without an orientation leaves that TCP's orientation free (its frame
    task's orientation weight is 0); validity is `PlacoIK.valid` for both frames at once.
    """

    def __init__(self, model: AgentModel, chains: tuple[Chain, Chain], tol: Tolerances,
                 loop: LoopSettings) -> None:
        self.model, self.chains, self.tol, self.loop = model, chains, tol, loop
        solver = placo.KinematicsSolver(model.robot)
        solver.enable_joint_limits(True)
        solver.enable_velocity_limits(False)
        solver.mask_fbase(True)
        moving = {joint.name for chain in chains for joint in chain.joints}
        for name in model.joint_names:
            if name not in moving:
                solver.mask_dof(name)
        self.tasks = [solver.add_frame_task(chain.tcp, np.eye(4)) for chain in chains]
        solver.add_regularization_task(REGULARISATION)
        self.solver = solver
        self._frames = [model.model.getFrameId(chain.tcp) for chain in chains]
        self._supports = [(model.model.getFrameId(name), where)
                          for name, where in model.supports.items()]
        self._lower = model.lower[7:] - tol.joint
        self._upper = model.upper[7:] + tol.joint

    def solve(self, position: np.ndarray, rotation: np.ndarray | None,
              start: np.ndarray) -> np.ndarray | None:
        """A validated full configuration with both TCPs at the target, from `start` (full q)."""
        robot = self.model.robot
        robot.state.q = start.copy()
        robot.update_kinematics()
        target = np.eye(4)
        target[:3, 3] = position
        if rotation is not None:
            target[:3, :3] = rotation
        for task, chain in zip(self.tasks, self.chains, strict=True):
            task.configure(chain.tcp, "soft", 1.0, 1.0 if rotation is not None else 0.0)
            task.T_world_frame = target
        history: list[float] = []
        for _ in range(self.loop.max_steps):
            self.solver.solve(True)
            robot.update_kinematics()
            solution = robot.state.q
            score = self._score(solution, target, rotation is not None)
            if score <= 1.0:
                return solution.copy() if self._supported(solution) else None
            history.append(score)
            if (len(history) > self.loop.window
                    and score >= self.loop.stall * history[-1 - self.loop.window]):
                return None
        return None

    def _score(self, q: np.ndarray, target: np.ndarray, oriented: bool) -> float:
        pin.framesForwardKinematics(self.model.model, self.model.data, q)
        worst = 0.0
        for fid in self._frames:
            pose = self.model.data.oMf[fid].homogeneous
            d = pose[:3, 3] - target[:3, 3]
            worst = max(worst, math.sqrt(d @ d) / self.tol.position)
            if oriented:
                worst = max(worst, _angle(pose[:3, :3], target[:3, :3]) / self.tol.orientation)
        return worst

    def _supported(self, q: np.ndarray) -> bool:
        joints = q[7:]
        if (joints < self._lower).any() or (joints > self._upper).any():
            return False
        placed = self.model.data.oMf
        return all(_close(placed[fid].homogeneous, where, self.tol.support_position,
                          self.tol.support_orientation) for fid, where in self._supports)


def pair_solutions(pair: PlacoPairIK, first: list[np.ndarray], second: list[np.ndarray],
                   position: np.ndarray, rotation: np.ndarray | None) -> list[np.ndarray]:
    """Every distinct validated configuration with both TCPs at one target.

    Each hand's own solutions (`solve_target`) are the starts: every solution of the first hand,
    with the second hand's own joints from its solution nearest in the joints both chains share,
    is handed to `PlacoPairIK`, which moves the shared joints to suit both.
    """
    if not first or not second:
        return []
    chain_a, chain_b = pair.chains
    shared = [j.q_index for j in chain_a.joints if j.name in {k.name for k in chain_b.joints}]
    own_b = [j.q_index for j in chain_b.joints if j.q_index not in shared]
    both = np.array(sorted({j.q_index for c in pair.chains for j in c.joints}), dtype=int)
    periodic = np.zeros(len(both), dtype=bool)
    found: list[np.ndarray] = []
    for a in first:
        b = min(second, key=lambda q: float(np.linalg.norm(q[shared] - a[shared])))
        start = a.copy()
        start[own_b] = b[own_b]
        solution = pair.solve(position, rotation, start)
        if solution is None:
            continue
        if any(_same_posture(solution[both], other[both], periodic) for other in found):
            continue
        found.append(solution)
    return found
