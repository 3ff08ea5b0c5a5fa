"""Where the view's labels go so that none covers another, seen from the opening camera.

viser draws a label at a constant size on the screen: its em is 12 px of an 800 px tall
viewport, whatever the viewport's height (viser's LabelRenderer). Two labels whose anchors are a
few centimetres apart (the paper's storage poses are 7 cm apart), or far apart along the line of
sight (two cobots side by side, seen from the front), are drawn on top of each other. So each
label is laid out on the screen of the view's opening camera, in units of the viewport's height
(the layout then holds at any window size), its box estimated from its text; a label that would
cover one placed before it is lifted, in steps, until it covers none. Turning the camera may
bring labels together again; the opening view, and the pictures made of it, are readable.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

EM = 12.0 / 800.0
"""A label's em, in viewport heights."""
LINE = 1.25 * EM
"""One line of a label."""
CHAR = 0.55 * EM
"""A character of the labels' font, on average: measured 0.45 em over the view's cost labels
(digits, letters, bars), taken larger so a box is never smaller than what is drawn."""
PAD = 0.3 * EM
"""Background padding and a margin between two labels."""
STEP = 0.01
"""m: a lift is a whole number of these."""
HIGHEST = 0.6
"""m: the most a label is lifted; past it, it is left where it is (and may cover another)."""

Anchor = Literal["bottom-left", "bottom-center"]


@dataclass(frozen=True)
class Camera:
    """A perspective camera as viser's initial camera holds it (fov vertical, radians)."""

    position: np.ndarray
    look_at: np.ndarray
    up: np.ndarray
    fov: float

    def screen(self, point: np.ndarray) -> tuple[float, float] | None:
        """The point on the screen, in viewport heights from its centre (y up); None behind
        the camera."""
        forward = self.look_at - self.position
        forward = forward / np.linalg.norm(forward)
        right = np.cross(forward, self.up)
        right = right / np.linalg.norm(right)
        up = np.cross(right, forward)
        offset = np.asarray(point, dtype=float) - self.position
        depth = float(offset @ forward)
        if depth <= 1e-6:
            return None
        scale = 1.0 / (2.0 * math.tan(self.fov / 2.0) * depth)
        return float(offset @ right) * scale, float(offset @ up) * scale


Box = tuple[float, float, float, float]
"""(left, bottom, right, top) in viewport heights."""


def box(camera: Camera, point: np.ndarray, text: str, anchor: Anchor) -> Box | None:
    """The screen box of a label of this text anchored at this point (None: behind the
    camera)."""
    at = camera.screen(point)
    if at is None:
        return None
    lines = text.split("\n")
    width = max(len(line) for line in lines) * CHAR + PAD
    height = len(lines) * LINE + PAD
    x, y = at
    left = x if anchor == "bottom-left" else x - width / 2.0
    return (left, y, left + width, y + height)


def _overlap(a: Box, b: Box) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


@dataclass(frozen=True)
class Label:
    point: np.ndarray
    """Where its anchor is before any lift (world frame, m)."""
    text: str
    anchor: Anchor


def place(camera: Camera, labels: Sequence[Label],
          placed: Sequence[Box] = ()) -> tuple[list[float], list[Box]]:
    """Each label's lift (m, along world z) so that it covers neither a box of `placed` nor a
    label before it, the lowest such; and every box, `placed` first."""
    boxes = list(placed)
    lifts = []
    for label in labels:
        chosen = 0.0
        for k in range(int(round(HIGHEST / STEP)) + 1):
            lift = k * STEP
            found = box(camera, label.point + np.array([0.0, 0.0, lift]), label.text,
                        label.anchor)
            if found is None or not any(_overlap(found, other) for other in boxes):
                chosen = lift
                break
        lifts.append(chosen)
        final = box(camera, label.point + np.array([0.0, 0.0, chosen]), label.text,
                    label.anchor)
        if final is not None:
            boxes.append(final)
    return lifts, boxes
