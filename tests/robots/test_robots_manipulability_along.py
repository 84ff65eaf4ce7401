"""The index along a trajectory in one compiled call, against exact rational arithmetic and
against the per-sample :func:`~tosscatch.robots.dynamic_manipulability`."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from robots_support import random_screw_robot

from tosscatch.errors import RobotError
from tosscatch.robots import Robot, planar_2r, rodyman_right_arm
from tosscatch.robots.chain import dynamics_terms_unchecked
from tosscatch.robots.manipulability import dynamic_manipulability_along, index_of_terms

SEED = 7


def _exact_index(J: np.ndarray, M: np.ndarray) -> float:
    """``sqrt(det(J M^-1 M^-1 J^T))`` of the float64 ``J``, ``M`` in exact rationals (one
    rounding, the final square root's)."""
    n = M.shape[0]
    K = [[Fraction(x) for x in row] for row in M]
    X = [[Fraction(x) for x in row] for row in J.T]  # solve K X = J^T by elimination
    for c in range(n):
        p = next(i for i in range(c, n) if K[i][c] != 0)
        K[c], K[p], X[c], X[p] = K[p], K[c], X[p], X[c]
        for i in range(n):
            if i != c and K[i][c] != 0:
                f = K[i][c] / K[c][c]
                K[i] = [a - f * b for a, b in zip(K[i], K[c], strict=True)]
                X[i] = [a - f * b for a, b in zip(X[i], X[c], strict=True)]
    X = [[x / K[i][i] for x in X[i]] for i in range(n)]
    A = [[sum(X[k][a] * X[k][b] for k in range(n)) for b in range(6)] for a in range(6)]
    det = Fraction(1)
    for c in range(6):
        p = next(i for i in range(c, 6) if A[i][c] != 0)
        if p != c:
            A[c], A[p], det = A[p], A[c], -det
        det *= A[c][c]
        for i in range(c + 1, 6):
            f = A[i][c] / A[c][c]
            A[i] = [a - f * b for a, b in zip(A[i], A[c], strict=True)]
    return math.sqrt(det)


def _trajectory(robot: Robot, rng: np.random.Generator, count: int) -> np.ndarray:
    """A smooth random joint path (N, n) [rad]."""
    s = np.linspace(0.0, 1.0, count)[:, None]
    a, b, c = (rng.uniform(-2.0, 2.0, robot.n) for _ in range(3))
    return a + b * s + c * np.sin(3.0 * s)


@pytest.mark.parametrize("which", ["rodyman", "random7"])
def test_the_kernel_is_exact_to_rounding_on_pinocchios_terms(which: str) -> None:
    """The kernel's own error, given Pinocchio's J and M: QR of ``X`` never forms ``A``."""
    rng = np.random.default_rng(SEED)
    robot = rodyman_right_arm() if which == "rodyman" else random_screw_robot(rng, 7)
    for q in _trajectory(robot, rng, 8):
        J, M = robot.body_jacobian(q), robot.mass_matrix(q)
        exact = _exact_index(J, M)
        got = index_of_terms(J.copy(), M.copy(), np.empty((robot.n, 6)))
        assert got == pytest.approx(exact, rel=1e-13)


def test_along_is_exact_to_rounding_on_the_chains_terms() -> None:
    rng = np.random.default_rng(SEED + 1)
    robot = rodyman_right_arm()
    q = _trajectory(robot, rng, 10)
    w = dynamic_manipulability_along(robot, q)
    for qs, ws in zip(q, w, strict=True):
        _, J, _, M, _, _ = dynamics_terms_unchecked(*robot.chain.arrays(), qs, np.zeros(7))
        assert ws == pytest.approx(_exact_index(J, M), rel=1e-13)


@pytest.mark.parametrize("which", ["rodyman", "random7"])
def test_along_equals_the_per_sample_reference(which: str) -> None:
    """Two implementations from different terms (the chain's, Pinocchio's): in exact
    arithmetic their inputs alone move the index by up to about 2e-12 relative, and the
    reference's ``det(Jt Jt^T)`` squares the condition number of ``Jt`` (errors up to
    about 3e-11 where it is 5e4)."""
    rng = np.random.default_rng(SEED + 2)
    robot = rodyman_right_arm() if which == "rodyman" else random_screw_robot(rng, 7)
    q = _trajectory(robot, rng, 300)
    ref = dynamic_manipulability_along(robot, q, compiled=False)
    np.testing.assert_allclose(dynamic_manipulability_along(robot, q), ref, rtol=1e-10, atol=0)


def test_fewer_joints_than_task_rows_and_bad_input() -> None:
    robot = planar_2r()
    q = np.array([[0.4, 0.9], [0.1, -0.3]])
    np.testing.assert_array_equal(dynamic_manipulability_along(robot, q), 0.0)
    np.testing.assert_array_equal(dynamic_manipulability_along(robot, q, compiled=False), 0.0)
    assert dynamic_manipulability_along(robot, np.zeros((0, 2))).shape == (0,)
    with pytest.raises(RobotError, match=r"^q:"):
        dynamic_manipulability_along(robot, np.zeros(2))
    with pytest.raises(RobotError, match=r"^q:"):
        dynamic_manipulability_along(robot, [[0.1, np.nan]])
