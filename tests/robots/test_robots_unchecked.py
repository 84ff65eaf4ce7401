"""The hot-loop paths of Robot agree with the checked methods; dynamics_terms' fast test."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

from tosscatch.errors import RobotError
from tosscatch.robots import rodyman_right_arm


@pytest.fixture(scope="module")
def robot():
    return rodyman_right_arm()


def test_unchecked_kinematics_and_dynamics_equal_the_checked_methods(robot) -> None:
    rng = np.random.default_rng(4)
    for _ in range(20):
        q, qd, qdd = rng.uniform(-2, 2, 7), rng.normal(size=7), rng.normal(size=7)
        g_st, J = robot.kinematics_unchecked(q)
        np.testing.assert_array_equal(g_st, robot.fk(q))
        np.testing.assert_array_equal(J, robot.body_jacobian(q))
        np.testing.assert_array_equal(
            robot.body_jacobian_dot_unchecked(q, qd), robot.body_jacobian_dot(q, qd)
        )
        np.testing.assert_array_equal(
            robot.inverse_dynamics_unchecked(q, qd, qdd), robot.inverse_dynamics(q, qd, qdd)
        )
        fast, full = robot.dynamics_terms(q, qd), robot.dynamics_terms_unchecked(q, qd)
        for name in ("g_st", "J_body", "Jdot_body", "M", "C", "N"):
            np.testing.assert_array_equal(getattr(fast, name), getattr(full, name))
        # M qdd + C qd + N is the RNEA torque (the terms are mutually consistent)
        np.testing.assert_allclose(
            full.M @ qdd + full.C @ qd + full.N, robot.inverse_dynamics(q, qd, qdd), atol=1e-9
        )


@pytest.mark.parametrize(
    ("q", "qdot", "field"),
    [
        (np.full(7, np.nan), np.zeros(7), "q"),
        (np.zeros(7), np.array([0, 0, np.inf, 0, 0, 0, 0.0]), "qdot"),
        (np.zeros(6), np.zeros(7), "q"),
        (np.zeros(7, dtype=np.float32), np.full(7, np.nan, dtype=np.float32), "qdot"),
    ],
)
def test_dynamics_terms_rejects_bad_input_by_field(robot, q, qdot, field: str) -> None:
    with pytest.raises(RobotError, match=field):
        robot.dynamics_terms(q, qdot)


def test_dynamics_terms_accepts_huge_finite_input(robot) -> None:
    """Large finite joint values pass (the fast test sums, it does not square)."""
    q = np.zeros(7)
    q[0] = 1e200
    assert np.all(np.isfinite(robot.dynamics_terms(q, np.zeros(7)).M))


def test_dynamics_terms_rejects_inf_minus_inf_without_a_warning(robot) -> None:
    """Opposite infinities sum to NaN: rejected by field, and the fast test does not warn
    (NumPy's own sum warns "invalid value encountered" on them)."""
    q = np.zeros(7)
    q[:2] = np.inf, -np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(RobotError, match="q"):
            robot.dynamics_terms(q, np.zeros(7))


def test_mass_matrix_is_the_symmetric_completion_of_crba(robot) -> None:
    """M mirrors Pinocchio's upper triangle (CRBA fills only that) into the lower one."""
    rng = np.random.default_rng(9)
    q = rng.uniform(-2, 2, 7)
    M = robot.dynamics_terms(q, rng.normal(size=7)).M
    upper = np.triu(pin.crba(robot.model, robot.model.createData(), q, pin.Convention.WORLD))
    np.testing.assert_array_equal(M, upper + np.triu(upper, 1).T)
