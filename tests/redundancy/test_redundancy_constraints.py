"""The constraint vector, the inverse-distance barrier (Schill eq. (9)) and the dynamics."""

from __future__ import annotations

import numpy as np
import pytest
from redundancy_support import ClosedForm2R

from tosscatch.errors import RedundancyError
from tosscatch.redundancy.constraints import (
    ConstraintLimits,
    differentiate,
    extended_inverse_distance,
    inverse_distance,
    inverse_dynamics,
    range_centring_objective,
)
from tosscatch.robots import planar_2r

RNG = np.random.default_rng(3)


def test_barrier_infinite_at_both_limits_and_symmetric() -> None:
    lo, hi = -2.0, 5.0
    assert inverse_distance(lo, lo, hi) == np.inf
    assert inverse_distance(hi, lo, hi) == np.inf
    c = 0.5 * (lo + hi)
    assert inverse_distance(c, lo, hi) == pytest.approx(1.0)
    d = RNG.uniform(0, 3.5, size=100)
    assert np.allclose(inverse_distance(c + d, lo, hi), inverse_distance(c - d, lo, hi))
    # Grows towards the limits, negative outside.
    s = np.linspace(c, hi - 1e-9, 50)
    assert np.all(np.diff(inverse_distance(s, lo, hi)) > 0)
    assert inverse_distance(hi + 1e-6, lo, hi) < 0 and inverse_distance(lo - 3.0, lo, hi) < 0
    assert inverse_distance(1e9, -np.inf, np.inf) == 0.0


def test_extended_barrier_agrees_inside_and_is_smooth() -> None:
    lo, hi, eps = 0.0, 0.015, 1e-3
    s = np.linspace(eps, 1 - eps, 101) * hi
    assert np.allclose(extended_inverse_distance(s, lo, hi, eps), inverse_distance(s, lo, hi))
    # Value and slope continuous at the switch point, finite and growing beyond the limits.
    f = lambda x: extended_inverse_distance(x, lo, hi, eps)  # noqa: E731
    x0, h = eps * hi, 1e-9 * hi
    left = (f(x0) - f(x0 - h)) / h
    right = (f(x0 + h) - f(x0)) / h
    assert left == pytest.approx(right, rel=1e-4)  # no kink
    assert abs(f(x0 - h) - f(x0 + h)) < 3 * h * abs(right)  # no jump
    outside = f(np.array([-0.01, -0.001, 0.0, 0.016, 0.03]))
    assert np.all(np.isfinite(outside)) and outside[0] > outside[1] > outside[2]
    assert outside[4] > outside[3]


def test_centring_objective_gradient() -> None:
    q3 = RNG.uniform(-0.01, 0.06, size=20)
    w, dw = range_centring_objective(q3, 0.05)
    h = 1e-7
    fd = (range_centring_objective(q3 + h, 0.05)[0] - range_centring_objective(q3 - h, 0.05)[0]) / (
        2 * h
    )
    assert np.allclose(dw, fd, rtol=1e-6)
    assert np.argmax(range_centring_objective(np.linspace(0, 0.05, 101), 0.05)[0]) == 50
    assert np.all(w <= 0)


def test_inverse_dynamics_two_implementations_agree() -> None:
    robot, closed = planar_2r(), ClosedForm2R()
    q = RNG.uniform(-3, 3, size=(30, 2))
    qd = RNG.uniform(-8, 8, size=(30, 2))
    qdd = RNG.uniform(-300, 300, size=(30, 2))
    tau_pin = inverse_dynamics(robot, q, qd, qdd)  # Pinocchio RNEA
    tau_cf = inverse_dynamics(closed, q, qd, qdd)  # M, C, G of the textbook closed form
    assert np.max(np.abs(tau_pin - tau_cf)) < 1e-10
    assert inverse_dynamics(closed, q[0], qd[0], qdd[0]).shape == (2,)


def test_differentiation_exact_on_quadratics() -> None:
    t = np.linspace(0, 0.06, 61)
    y = np.column_stack([3 * t**2 - t + 1, -5 * t**2])
    yd = differentiate(y, t[1] - t[0])
    assert np.allclose(yd, np.column_stack([6 * t - 1, -10 * t]), atol=1e-10)


def test_limits_layout_and_errors() -> None:
    lim = ConstraintLimits.symmetric(0.015, [6, 6], [50, 50])
    assert lim.names == ("q1", "q2", "q3", "qdot1", "qdot2", "tau1", "tau2")
    assert list(lim.constrained) == [False, False, True, True, True, True, True]
    with pytest.raises(RedundancyError) as info:
        ConstraintLimits.symmetric(0.0, [6, 6], [50, 50])
    assert info.value.field == "q3_max"
    inf = np.inf
    with pytest.raises(RedundancyError) as info:
        ConstraintLimits((-inf, -inf, 0), (inf, inf, 0.01), (7, -6), (6, 6), (-50, -50), (50, 50))
    assert info.value.field == "qdot_lower[0]"


def test_violation_report_finds_the_worst_excess_and_its_times() -> None:
    lim = ConstraintLimits.symmetric(0.015, [6, 6], [50, 50])
    t = np.linspace(0.0, 0.06, 61)
    h = np.zeros((61, 7))
    h[:, 2] = 0.0075 - 0.01 * np.sin(np.pi * t / 0.06)  # dips below 0 in the middle
    h[:, 4] = -5.0 - 2.0 * t / 0.06  # crosses -6 at t = 30 ms, ends at -7
    h[:, 5] = 49.0
    rep = lim.violation_report(h, t)
    assert set(rep) == {"q3", "qdot2"}
    q3 = rep["q3"]
    assert q3["side"] == "lower" and q3["limit"] == 0.0
    assert q3["worst"] == pytest.approx(h[:, 2].min()) and q3["t_worst"] == pytest.approx(0.03)
    assert q3["excess"] == pytest.approx(0.0025)
    assert q3["excess_normalized"] == pytest.approx(0.0025 / 0.015)
    # Brute force: the first and last samples below the limit.
    below = t[h[:, 2] < 0.0]
    assert (q3["t_first"], q3["t_last"]) == (below[0], below[-1])
    qd = rep["qdot2"]
    assert qd["side"] == "lower" and qd["excess"] == pytest.approx(1.0)
    assert qd["excess_normalized"] == pytest.approx(1.0 / 12.0) and qd["t_last"] == 0.06
    assert qd["t_first"] == pytest.approx(t[h[:, 4] < -6.0][0])
    h[10, 5] = np.nan
    assert lim.violation_report(h, t)["tau1"]["side"] == "non-finite"
    inside = np.zeros((61, 7))
    inside[:, 2] = 0.01
    assert lim.violation_report(inside, t) == {}
    with pytest.raises(RedundancyError):
        lim.violation_report(h[:, :5], t)
