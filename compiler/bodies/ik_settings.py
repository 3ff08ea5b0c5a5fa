"""What an IK answer must meet and how long the loops may try: part of every reachability key.

Both loops (compiler.bodies.ik_precheck, compiler.bodies.ik) stop on the same convergence test.
After every step the error is measured by forward kinematics (never by placo's
`task.error_norm()`, which reports the error from before the last step):
    e = max(|p - p*| / tol.position, angle(R^T R*) / tol.orientation)
The pre-check stops a row with success when e <= 1. placo stops with success when its
configuration is valid, with failure when e <= 1 yet it is not (a support or a limit). Either
stops with failure after `max_steps` (placo: `placo_steps` when started from the pre-check), or
when e has not fallen below `stall` times its value `window` steps earlier: the error stopped
improving. An early stop keeps D and is about 10x cheaper than a long fixed loop (measured).
"""

from __future__ import annotations

from dataclasses import dataclass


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
undamped steps break the hard foot constraints of a human (measured)."""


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
