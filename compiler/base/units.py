"""Units of the language and their dimensions: everything past lowering is SI."""

from __future__ import annotations

import math

DIMENSION_WORDS = {
    "length": "a length (m, cm, mm)",
    "mass": "a mass (kg, g)",
    "time": "a time (s, ms, min)",
    "angle": "an angle (deg, rad)",
    "force": "a force (N)",
    "torque": "a torque (Nm)",
    "ratio": "a ratio (%)",
    "number": "a plain number",
}

UNITS: dict[str, tuple[str, float]] = {
    "m": ("length", 1.0),
    "cm": ("length", 0.01),
    "mm": ("length", 0.001),
    "kg": ("mass", 1.0),
    "g": ("mass", 0.001),
    "s": ("time", 1.0),
    "ms": ("time", 0.001),
    "min": ("time", 60.0),
    "deg": ("angle", math.pi / 180.0),
    "rad": ("angle", 1.0),
    "N": ("force", 1.0),
    "Nm": ("torque", 1.0),
    "%": ("ratio", 0.01),
}


def convert(value: float, unit: str | None, expected: tuple[str, ...]) -> float | None:
    """The value in SI, or None when the unit has none of the expected dimensions.

    A bare number is taken in the SI unit of whatever dimension is expected.
    """
    if unit is None:
        return value
    dimension, factor = UNITS[unit]
    if dimension not in expected:
        return None
    return value * factor


def expected_words(expected: tuple[str, ...]) -> str:
    words = [DIMENSION_WORDS[d] for d in expected]
    return words[0] if len(words) == 1 else " or ".join(words)
