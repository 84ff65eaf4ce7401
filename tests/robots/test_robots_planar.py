"""The planar 2R of Schill and Buss: textbook closed forms with Table I, the virtual joint."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.errors import RobotError
from tosscatch.robots import (
    TABLE_I,
    planar_2r,
    planar_2r_jacobian,
    planar_2r_jacobian_dot,
    planar_2r_position,
)

SEED = 4242

# Table I of Schill and Buss, typed in here independently of the package.
L1, A1, A2 = 0.32, 0.216, 0.154
M1, M2, I1, I2, G = 2.3, 1.3, 0.0333, 0.0215, 9.81


def textbook_M(q: np.ndarray) -> np.ndarray:
    """Spong, Hutchinson, Vidyasagar, Robot Modeling and Control, Sec. 7.4.1 (2R arm)."""
    c2 = np.cos(q[1])
    m11 = M1 * A1**2 + M2 * (L1**2 + A2**2 + 2 * L1 * A2 * c2) + I1 + I2
    m12 = M2 * (A2**2 + L1 * A2 * c2) + I2
    m22 = M2 * A2**2 + I2
    return np.array([[m11, m12], [m12, m22]])


def textbook_C(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Christoffel-symbol Coriolis matrix, h = -m2 l1 a2 sin q2."""
    h = -M2 * L1 * A2 * np.sin(q[1])
    return np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])


def textbook_G(q: np.ndarray) -> np.ndarray:
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    return np.array([(M1 * A1 + M2 * L1) * G * c1 + M2 * A2 * G * c12, M2 * A2 * G * c12])


def test_table_i_values() -> None:
    assert TABLE_I == {
        "l1": 0.32, "l2": 0.32, "a1": 0.216, "a2": 0.154, "m1": 2.3, "m2": 1.3,
        "I1": 0.0333, "I2": 0.0215, "g": 9.81,
    }  # fmt: skip
    robot = planar_2r()
    assert robot.n == 2
    for key, value in TABLE_I.items():
        assert robot.params[key] == value
    np.testing.assert_allclose(robot.gravity_vector, [0.0, 0.0, -9.81])


def test_planar_2r_dynamics_equal_textbook_closed_forms() -> None:
    robot = planar_2r()
    rng = np.random.default_rng(SEED)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 2)
        qd = rng.normal(size=2) * 3.0
        np.testing.assert_allclose(robot.mass_matrix(q), textbook_M(q), rtol=0, atol=1e-14)
        np.testing.assert_allclose(robot.coriolis_matrix(q, qd), textbook_C(q, qd), atol=1e-13)
        np.testing.assert_allclose(robot.gravity(q), textbook_G(q), rtol=0, atol=1e-13)


def test_planar_2r_geometry_in_the_xz_plane() -> None:
    """x1 -> world x, x2 -> world z, angles from the x1 axis, q2 relative to link 1."""
    robot = planar_2r()
    q = np.array([np.pi / 2, -np.pi / 2])  # link 1 straight up, link 2 horizontal
    np.testing.assert_allclose(robot.fk(q)[:3, 3], [0.32, 0.0, 0.32], atol=1e-15)
    np.testing.assert_allclose(robot.fk(q, "paddle_base")[:3, 3], [0.32, 0.0, 0.32], atol=1e-15)
    # Gravity torque at the horizontal stretched pose: (m1 a1 + m2 (l1 + a2)) g.
    G0 = robot.gravity(np.zeros(2))
    assert G0[0] == pytest.approx((M1 * A1 + M2 * (L1 + A2)) * G, rel=1e-14)


def test_virtual_joint_is_massless_and_bounded() -> None:
    robot = planar_2r(virtual_joint=True, q3_max=0.05)
    base = planar_2r()
    assert robot.n == 3
    lo, hi = robot.joint_limits
    np.testing.assert_array_equal(lo[2:], [0.0])
    np.testing.assert_array_equal(hi[2:], [0.05])
    rng = np.random.default_rng(SEED + 1)
    for _ in range(20):
        q = np.concatenate((rng.uniform(-np.pi, np.pi, 2), rng.uniform(0, 0.05, 1)))
        qd = rng.normal(size=3)
        M = robot.mass_matrix(q)
        np.testing.assert_array_equal(M[2], 0.0)
        np.testing.assert_array_equal(M[:, 2], 0.0)
        np.testing.assert_allclose(M[:2, :2], base.mass_matrix(q[:2]), atol=1e-15)
        np.testing.assert_allclose(robot.gravity(q)[:2], base.gravity(q[:2]), atol=1e-14)
        assert robot.gravity(q)[2] == 0.0
        np.testing.assert_allclose(
            robot.coriolis_matrix(q, qd)[:2, :2], base.coriolis_matrix(q[:2], qd[:2]), atol=1e-14
        )
        # The tool slides along link 2 from the paddle base.
        u = np.array([np.cos(q[0] + q[1]), 0.0, np.sin(q[0] + q[1])])
        np.testing.assert_allclose(
            robot.fk(q)[:3, 3], robot.fk(q, "paddle_base")[:3, 3] + q[2] * u, atol=1e-15
        )
        np.testing.assert_allclose(
            robot.fk(q, "paddle_end")[:3, 3], robot.fk(q, "paddle_base")[:3, 3] + 0.05 * u,
            atol=1e-15,
        )  # fmt: skip
    with pytest.raises(RobotError, match="tau"):
        robot.forward_dynamics(np.zeros(3), np.zeros(3), np.zeros(3))


@pytest.mark.parametrize("virtual", [False, True])
def test_planar_helpers_match_the_model_and_finite_differences(virtual: bool) -> None:
    robot = planar_2r(virtual_joint=virtual, q3_max=0.015)
    rng = np.random.default_rng(SEED + 2)
    h = 1e-6
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        if virtual:
            q[2] = rng.uniform(0.0, 0.015)
        qd = rng.normal(size=robot.n)
        p_world = robot.fk(q)[:3, 3]
        np.testing.assert_allclose(planar_2r_position(q), p_world[[0, 2]], atol=1e-15)
        assert p_world[1] == 0.0
        J = planar_2r_jacobian(q)
        fd = np.column_stack(
            [
                (planar_2r_position(q + h * e) - planar_2r_position(q - h * e)) / (2 * h)
                for e in np.eye(robot.n)
            ]
        )
        np.testing.assert_allclose(J, fd, atol=1e-9)
        Jd_fd = (planar_2r_jacobian(q + h * qd) - planar_2r_jacobian(q - h * qd)) / (2 * h)
        np.testing.assert_allclose(planar_2r_jacobian_dot(q, qd), Jd_fd, atol=1e-8)


def test_planar_helpers_reject_bad_input() -> None:
    with pytest.raises(RobotError, match=r"^q:"):
        planar_2r_position([0.1])
    with pytest.raises(RobotError, match=r"^q:"):
        planar_2r_jacobian([0.1, np.nan])
    with pytest.raises(RobotError, match=r"^qdot:"):
        planar_2r_jacobian_dot([0.1, 0.2, 0.0], [0.1, 0.2])
    with pytest.raises(RobotError, match=r"^q3_max:"):
        planar_2r(virtual_joint=True, q3_max=0.0)
