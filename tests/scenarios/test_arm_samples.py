"""The run folder's arm polyline and tool twists in one compiled call, against Pinocchio per
sample (``Robot.joint_origins_world``, ``Robot.body_jacobian``) on catalogue arms."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.errors import RobotError
from tosscatch.robots import load_robot
from tosscatch.scenarios.pizza.arm_samples import joint_origins_along, tool_twists_along


@pytest.mark.parametrize("name", ["rodyman", "ur5", "panda"])
def test_compiled_samples_equal_pinocchios_per_sample(name: str) -> None:
    robot = load_robot(name)
    rng = np.random.default_rng(5)
    q = rng.uniform(-np.pi, np.pi, (40, robot.n))
    qdot = rng.normal(size=(40, robot.n))
    points = joint_origins_along(robot, q)
    ref = joint_origins_along(robot, q, compiled=False)
    assert points.shape == ref.shape == (40, robot.n + 2, 3)
    # the chain and Pinocchio compose the same frames in other orders: rounding apart
    np.testing.assert_allclose(points, ref, rtol=0, atol=1e-14 * max(1.0, np.abs(ref).max()))
    V = tool_twists_along(robot, q, qdot)
    V_ref = tool_twists_along(robot, q, qdot, compiled=False)
    np.testing.assert_allclose(V, V_ref, rtol=0, atol=1e-13 * np.abs(V_ref).max())


def test_a_twist_is_the_tools_motion_by_finite_differences() -> None:
    """``J_body qdot`` against the tool pose's central difference along ``qdot``."""
    robot = load_robot("rodyman")
    rng = np.random.default_rng(6)
    q, qdot = rng.uniform(-2.0, 2.0, robot.n), rng.normal(size=robot.n)
    h = 1e-6
    g_plus, g_minus = robot.fk(q + h * qdot), robot.fk(q - h * qdot)
    g = robot.fk(q)
    dg = g[:3, :3].T @ (g_plus - g_minus)[:3] / (2 * h)  # R^T dg/dt: [w^ | v] in the body
    v, W = dg[:, 3], dg[:, :3]
    w = np.array([W[2, 1], W[0, 2], W[1, 0]])
    V = tool_twists_along(robot, q[None], qdot[None])[0]
    np.testing.assert_allclose(V, np.concatenate((v, w)), atol=1e-8)


def test_bad_samples_are_refused() -> None:
    robot = load_robot("rodyman")
    with pytest.raises(RobotError, match=r"^q:"):
        joint_origins_along(robot, np.zeros(robot.n))
    with pytest.raises(RobotError, match=r"^qdot:"):
        tool_twists_along(robot, np.zeros((2, robot.n)), np.full((2, robot.n), np.nan))
    with pytest.raises(RobotError, match=r"^qdot:"):
        tool_twists_along(robot, np.zeros((2, robot.n)), np.zeros((3, robot.n)))
