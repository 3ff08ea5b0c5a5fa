"""The IK pre-check: damped least squares on all the sphere's frames at once, in numpy.

Why a pre-check: an attempt takes placo 5-20 steps of 10-70 us, so placo alone at every
(point, turn) takes 26-140 ms per Panda index and 180-290 ms per human index here
(docs/performance.md). The pre-check takes the same damped Gauss-Newton step as placo's soft
frame task with its regularisation (lambda^2 = REGULARISATION), on all the sphere's frames at
once in numpy, from fixed seeds, keeping to the joint limits. placo then starts from the
pre-check's answer for that very frame (never from another frame's solution, which lowered D)
and its configuration is the one validated and reported; it usually needs one step
(compiler.bodies.ik).

Why several seeds (`start_seeds`, `LoopSettings.starts`): both loops are local, so from one
seed they miss frames whose solutions lie in another branch of the arm; D counts the frames
that have a solution. A frame that no seed solves counts as unreachable, as before; the
validity test is the same whichever seed found the configuration.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from compiler.bodies.ik_settings import MAX_STEP, REGULARISATION, LoopSettings, Tolerances
from compiler.bodies.kinematics import Chain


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
    (compiler.bodies.urdf.CONTINUOUS_RANGE) twice over: q and q +- 2 pi are one posture.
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
        is not. compiler/reach/search.py uses it to solve all turns of eq. (2) as one problem.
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
