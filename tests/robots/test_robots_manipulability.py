"""The dynamic manipulability index of Satici Sec. VI and its analytic gradient."""

from __future__ import annotations

import numpy as np
import pytest
from robots_support import adjoint, random_screw_robot

from tosscatch.errors import RobotError
from tosscatch.robots import (
    dynamic_manipulability,
    dynamic_manipulability_gradient,
    planar_2r,
    rodyman_right_arm,
)

SEED = 99


def _w_direct(J: np.ndarray, M: np.ndarray) -> float:
    Jt = J @ np.linalg.inv(M)
    return float(np.sqrt(np.linalg.det(Jt @ Jt.T)))


def test_index_matches_the_definition_and_is_frame_invariant() -> None:
    robot = rodyman_right_arm()
    rng = np.random.default_rng(SEED)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 7)
        M = robot.mass_matrix(q)
        w = dynamic_manipulability(robot, q)
        assert w == pytest.approx(_w_direct(robot.body_jacobian(q), M), rel=1e-10)
        # Spatial Jacobian: det Ad_g = 1, so the same value (up to the rounding of a 6x6
        # determinant whose matrix entries span several orders of magnitude).
        J_s = adjoint(robot.fk(q)) @ robot.body_jacobian(q)
        assert w == pytest.approx(_w_direct(J_s, M), rel=1e-7)


@pytest.mark.parametrize("which", ["rodyman", "random7"])
def test_gradient_matches_central_finite_differences(which: str) -> None:
    """Fourth-order central differences, h = 1e-3 rad."""
    rng = np.random.default_rng(SEED + 1)
    robot = rodyman_right_arm() if which == "rodyman" else random_screw_robot(rng, 7)
    h = 1e-3
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 7)
        grad = dynamic_manipulability_gradient(robot, q)

        def w(x: np.ndarray) -> float:
            return dynamic_manipulability(robot, x)

        fd = np.array(
            [
                (-w(q + 2 * h * e) + 8 * w(q + h * e) - 8 * w(q - h * e) + w(q - 2 * h * e))
                / (12 * h)
                for e in np.eye(7)
            ]
        )
        np.testing.assert_allclose(grad, fd, rtol=0, atol=1e-7 * np.abs(fd).max())


def test_task_rows_and_singular_case() -> None:
    robot = planar_2r()
    q = np.array([0.4, 0.9])
    # Six rows of a 2-DoF arm: rank 2, index 0 and gradient zero by convention.
    assert dynamic_manipulability(robot, q) == 0.0
    np.testing.assert_array_equal(dynamic_manipulability_gradient(robot, q), 0.0)
    # The planar task: body x-velocity along the link and the y rotation (rows 0 and 4)
    # form a 2x2 invertible map.
    rows = [0, 4]
    w = dynamic_manipulability(robot, q, rows=rows)
    J = robot.body_jacobian(q)[rows]
    assert w == pytest.approx(_w_direct(J, robot.mass_matrix(q)), rel=1e-12)
    h = 1e-6
    fd = [
        (
            dynamic_manipulability(robot, q + h * e, rows=rows)
            - dynamic_manipulability(robot, q - h * e, rows=rows)
        )
        / (2 * h)
        for e in np.eye(2)
    ]
    grad = dynamic_manipulability_gradient(robot, q, rows=rows)
    np.testing.assert_allclose(grad, fd, rtol=0, atol=1e-6 * np.abs(fd).max())
    with pytest.raises(RobotError, match=r"^rows:"):
        dynamic_manipulability(robot, q, rows=[0, 6])
    with pytest.raises(RobotError, match=r"^frame:"):
        dynamic_manipulability(robot, q, frame="nope")
    with pytest.raises(RobotError, match=r"^q:"):
        dynamic_manipulability_gradient(robot, [0.1, np.inf])
