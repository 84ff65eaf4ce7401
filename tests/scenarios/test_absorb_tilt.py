"""The absorb profile stops the tilt rates a matched catch hands over within a quarter spin.

The profile's angular acceleration against central differences of its angular velocity
(the tilt's faster step included), the tilt rates zero after ``tilt_time`` while the spin
and the translation still run, and ``tilt_time`` a quarter of the spin's period.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tosscatch.scenarios.pizza.absorb_plan import AbsorbProfile


def _profile(w_c_body: np.ndarray) -> AbsorbProfile:
    return AbsorbProfile(np.array([0.1, -0.05, -0.8]), w_c_body, 1.0, 0.05, 0.3, 1.4)


def test_the_angular_acceleration_is_the_derivative_of_the_angular_velocity() -> None:
    p = _profile(np.array([0.9, -0.4, 50.0]))
    R = np.eye(3)
    h = 1e-6
    for t in np.linspace(1.0, 1.0 + p.rest_time, 97):
        V_plus, _ = p.twist(float(t) + h, R)
        V_minus, _ = p.twist(float(t) - h, R)
        _, dV = p.twist(float(t), R)
        fd = (V_plus[3:] - V_minus[3:]) / (2.0 * h)
        assert np.allclose(dV[3:], fd, atol=1e-5 * max(1.0, float(np.max(np.abs(fd))))), t


def test_the_tilt_rates_stop_first() -> None:
    w_c = np.array([0.9, -0.4, 50.0])
    p = _profile(w_c)
    assert p.tilt_time == pytest.approx(0.5 * math.pi / 50.0)  # a quarter period, 31 ms
    V, _ = p.twist(1.0, np.eye(3))
    assert np.allclose(V[3:], w_c)  # handed over at contact
    V, _ = p.twist(1.0 + p.tilt_time, np.eye(3))
    assert np.allclose(V[3:5], 0.0, atol=1e-12)
    assert V[5] == pytest.approx(50.0)  # the spin stops later (after the fingers close)
    assert _profile(np.array([0.9, -0.4, 0.0])).tilt_time == pytest.approx(0.3)
