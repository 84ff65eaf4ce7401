"""Damped least-squares IK: reaches poses of random configurations, reports unreachable ones."""

from __future__ import annotations

import numpy as np

from tosscatch.robots import inverse_kinematics, planar_2r, rodyman_right_arm


def test_ik_reaches_forward_kinematics_of_random_configurations() -> None:
    robot = rodyman_right_arm()
    rng = np.random.default_rng(11)
    for _ in range(10):
        q_true = rng.uniform(-2.0, 2.0, 7)
        target = robot.fk(q_true)
        q0 = q_true + rng.normal(scale=0.3, size=7)
        result = inverse_kinematics(robot, target, q0)
        assert result.converged, result
        T = robot.fk(result.q)  # residuals recomputed here, independently of the result
        assert np.linalg.norm(T[:3, 3] - target[:3, 3]) <= 1e-9
        assert np.linalg.norm(T[:3, :3] - target[:3, :3]) <= 1e-8
        assert result.iterations < 200


def test_unreachable_target_is_a_status_not_an_exception() -> None:
    robot = rodyman_right_arm()
    target = np.eye(4)
    target[:3, 3] = [3.0, 0.0, 1.0]  # [m] far beyond the 0.72 m reach
    result = inverse_kinematics(robot, target, np.zeros(7), max_iterations=50)
    assert result.status == "max_iterations"
    assert not result.converged
    assert result.position_error > 2.0


def test_ik_respects_joint_limits_of_the_virtual_joint() -> None:
    robot = planar_2r(virtual_joint=True, q3_max=0.015)
    q_true = np.array([0.7, 0.9, 0.01])
    result = inverse_kinematics(robot, robot.fk(q_true), np.array([0.6, 1.0, 0.0]))
    lo, hi = robot.joint_limits
    assert np.all(result.q >= lo) and np.all(result.q <= hi)
    np.testing.assert_allclose(robot.fk(result.q)[:3, 3], robot.fk(q_true)[:3, 3], atol=1e-8)
