"""Damped least-squares IK: reaches poses of random configurations, reports unreachable ones."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from tosscatch.errors import RobotError
from tosscatch.robots import Robot, inverse_kinematics, planar_2r, rodyman_right_arm


def _random_targets() -> Iterator[tuple[Robot, np.ndarray, np.ndarray]]:
    """Ten tool poses of random configurations and starts 0.3 rad (std) from them."""
    robot = rodyman_right_arm()
    rng = np.random.default_rng(11)
    for _ in range(10):
        q_true = rng.uniform(-2.0, 2.0, 7)
        yield robot, robot.fk(q_true), q_true + rng.normal(scale=0.3, size=7)


def test_ik_reaches_forward_kinematics_of_random_configurations() -> None:
    for robot, target, q0 in _random_targets():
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


def test_stall_window_keeps_every_converging_descent() -> None:
    # The same random targets as above, from the same starts: a descent that converges
    # halves its excess well within 10 iterations, so the stall test never cuts it and the
    # solution is the one of the full budget.
    for robot, target, q0 in _random_targets():
        full = inverse_kinematics(robot, target, q0)
        early = inverse_kinematics(robot, target, q0, stall_window=10)
        assert early.converged and full.converged
        np.testing.assert_array_equal(early.q, full.q)
        assert early.iterations == full.iterations


def _beyond_limit(joint: int, by: float = 0.6) -> tuple[np.ndarray, np.ndarray]:
    """The tool pose of RoDyMan with ``joint`` ``by`` [rad] past its upper limit (the rest at
    zero), and that configuration clipped to the limits (a start pressed against it)."""
    robot = rodyman_right_arm()
    lower, upper = robot.joint_limits
    q = np.zeros(7)
    q[joint] = upper[joint] + by
    return robot.fk(q), np.clip(q, lower, upper)


def test_stall_window_stops_a_descent_pressed_against_a_limit() -> None:
    # Joint 4 (index 3) past its limit: no configuration inside the limits reaches the pose
    # (as the full budget of three descents shows); the stalled descents stop far sooner,
    # as far from the target.
    robot = rodyman_right_arm()
    target, q0 = _beyond_limit(3)
    full = inverse_kinematics(robot, target, q0, max_iterations=100, restarts=2)
    early = inverse_kinematics(robot, target, q0, max_iterations=100, restarts=2, stall_window=10)
    assert not early.converged and not full.converged
    assert full.iterations == 300  # three descents, each to the budget
    assert early.iterations < full.iterations / 3
    assert abs(early.position_error - full.position_error) < 1e-3 * full.position_error


def test_stall_window_keeps_the_restarts_that_converge() -> None:
    # Joints 2 and 3 (index 1, 2) past their limits: the descent from the clipped start
    # stalls, a random restart converges; stopping the stalled one early leaves the same
    # restarts (same seed) and the same solution.
    robot = rodyman_right_arm()
    for joint in (1, 2):
        target, q0 = _beyond_limit(joint)
        full = inverse_kinematics(robot, target, q0, max_iterations=100, restarts=2)
        early = inverse_kinematics(
            robot, target, q0, max_iterations=100, restarts=2, stall_window=10
        )
        assert full.converged and early.converged
        assert early.restarts_used == full.restarts_used >= 1
        np.testing.assert_array_equal(early.q, full.q)
        assert early.iterations < full.iterations


def test_stall_window_must_be_a_nonnegative_integer() -> None:
    robot = rodyman_right_arm()
    for bad in (-1, 2.5, True):
        with pytest.raises(RobotError, match="stall_window"):
            inverse_kinematics(robot, robot.fk(np.zeros(7)), np.zeros(7), stall_window=bad)
