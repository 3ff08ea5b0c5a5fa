"""Eqs. (4)-(6): the closed forms agree with a fine integration of the differential equation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from compiler.bodies.fatigue import (
    Profile,
    Segment,
    effort_term,
    integrate,
    mean_fatigue,
    rest,
    run,
)


def _integrate(v0: float, tau: float, dt: float, c: float, r: float, th: float) -> float:
    """Explicit RK4 on eq. (4) with 20,000 steps: the reference the closed form must match."""
    loaded = abs(tau) >= th and abs(tau) > 1e-9  # under 1e-9 Nm: rounding, not load

    def f(v: float) -> float:
        return (1 - v) * abs(tau) / c if loaded else -v * r / c

    v, h = v0, dt / 20000
    for _ in range(20000):
        k1 = f(v)
        k2 = f(v + h * k1 / 2)
        k3 = f(v + h * k2 / 2)
        k4 = f(v + h * k3)
        v += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
    return v


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    v0=st.floats(0, 0.99),
    tau=st.floats(-30, 30),
    dt=st.floats(0.1, 120),
    c=st.floats(10, 500),
    r=st.floats(0, 5),
    th=st.floats(0, 10),
)
def test_closed_form_matches_numerical_integration(
    v0: float, tau: float, dt: float, c: float, r: float, th: float
) -> None:
    closed = integrate(np.array([v0]), np.array([tau]), dt, np.array([c]), r, np.array([th]))[0]
    assert closed == pytest.approx(_integrate(v0, tau, dt, c, r, th), abs=1e-9)


def test_zero_load_gives_no_fatigue() -> None:
    profile = Profile(("j1", "j2"), (Segment(60.0, (0.0, 0.0)),))
    v = run(profile, np.zeros(2), np.full(2, 50.0), 1.0, np.zeros(2))[-1]
    assert mean_fatigue(v) == 0.0
    assert effort_term(mean_fatigue(v)) == 0.0


def _task_fatigue(tau: float, duration: float, capacity: float) -> float:
    profile = Profile(("j",), (Segment(duration, (tau,)),))
    return mean_fatigue(run(profile, np.zeros(1), np.array([capacity]), 1.0, np.zeros(1))[-1])


def test_fatigue_grows_with_load_duration_and_lower_capacity() -> None:
    base = _task_fatigue(4.0, 20.0, 100.0)
    assert _task_fatigue(8.0, 20.0, 100.0) > base
    assert _task_fatigue(4.0, 60.0, 100.0) > base
    assert _task_fatigue(4.0, 20.0, 50.0) > base
    assert base == pytest.approx(1 - math.exp(-4.0 * 20.0 / 100.0))


def test_recovery_while_waiting_has_time_constant_c_over_r() -> None:
    v = rest(np.array([0.5]), 50.0, np.array([50.0]), 1.0)[0]
    assert v == pytest.approx(0.5 * math.exp(-1.0))


def test_torque_below_threshold_recovers() -> None:
    v = integrate(np.array([0.4]), np.array([2.0]), 10.0, np.array([100.0]), 2.0,
                  np.array([5.0]))[0]
    assert v == pytest.approx(0.4 * math.exp(-0.2))


def test_effort_term_is_infinite_at_full_fatigue() -> None:
    assert effort_term(1.0) == math.inf
    assert effort_term(0.5) == pytest.approx(math.log(2.0))


@pytest.mark.parametrize("noise", [2.8e-16, -2.8e-16, 1e-12])
def test_a_torque_that_is_zero_but_for_rounding_recovers(noise: float) -> None:
    """Issue 22: motor_mount's plug_mt has a wrist joint at tau = -2.8e-16 Nm (J^T f of a force
    the joint's axis cannot turn). It recovers as an unloaded joint does, on every machine: with
    `|tau| > 0` it fatigued at a zero rate and kept its V (0.3694 for the task, where a BLAS that
    gave exactly 0 made it 0.3673)."""
    v = integrate(np.array([0.4]), np.array([noise]), 8.0, np.array([50.0]), 1.0,
                  np.array([0.0]))[0]
    assert v == pytest.approx(0.4 * math.exp(-8.0 / 50.0))
