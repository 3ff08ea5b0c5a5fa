"""The points and TCP frames of eq. (2): a sphere of N points around the pose, each frame's z axis
pointing at the centre (or the pose's own orientation), and the turns tried about it.
"""

from __future__ import annotations

import math

import numpy as np


def sphere_frames(centre: np.ndarray, radius: float, samples: int,
                  seed: int) -> tuple[np.ndarray, np.ndarray]:
    """N points spread uniformly over the sphere, and their TCP rotations.

    The points are a Fibonacci lattice turned by a seeded, uniformly random rotation: each point
    is still uniformly distributed on the sphere, as eq. (2) asks, but the N points cover it
    evenly instead of clumping as independent draws do. With independent points D at one pose
    moved by about 0.05 from one seed to the next (the Panda at the paper's bench: 0.68 to 0.92
    over 30 seeds); with the turned lattice by about 0.01, so D reflects the geometry, not the
    luck of a seed.

    A frame's z axis points from its point to the centre; its x axis is the agent's x (or y, when
    z is within 25 deg of x) made orthogonal to z, so the first attempt of every point is fixed.
    """
    rng = np.random.default_rng(seed)
    k = np.arange(samples) + 0.5
    height = 1.0 - 2.0 * k / samples
    ring = np.sqrt(np.clip(1.0 - height**2, 0.0, 1.0))
    angle = k * math.pi * (3.0 - math.sqrt(5.0))
    lattice = np.stack([ring * np.cos(angle), ring * np.sin(angle), height], axis=1)
    quaternion = rng.standard_normal(4)
    w, qx, qy, qz = quaternion / np.linalg.norm(quaternion)
    turn = np.array([
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * w), 2 * (qx * qz + qy * w)],
        [2 * (qx * qy + qz * w), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * w)],
        [2 * (qx * qz - qy * w), 2 * (qy * qz + qx * w), 1 - 2 * (qx * qx + qy * qy)],
    ])
    radial = lattice @ turn.T
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    points = centre + radius * radial
    z = -radial
    helper = np.where(np.abs(z[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    x = helper - z * np.sum(helper * z, axis=1, keepdims=True)
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z, x)
    return points, np.stack([x, y, z], axis=2)


def turns(step: float) -> int:
    """Attempts per point: the turns k * step for k = 0, 1, ... while k * step < 360 deg."""
    return max(1, math.ceil(2.0 * math.pi / step - 1e-9))


def about_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def oriented_frames(orientation: np.ndarray, count: int) -> np.ndarray:
    """The TCP frames of eq. (2) at a pose with an orientation: that orientation at every point.

    Eq. (2) asks how many of N nearby TCP frames have an IK solution, each turned about its own z
    by the step until one does. Where the spec leaves the orientation open the frames' z points
    at the centre (`sphere_frames`); where the pose fixes it, a radial frame would count
    approaches the task never makes, so every point gets the pose's own frame, turned about its
    own z by the same steps. D then says how robustly the agent holds that orientation around
    the pose; whether it holds it at the pose itself, unturned, is `_at_pose`'s answer.
    """
    return np.repeat(orientation[None], count, axis=0)
