"""The compiled IK descent (:func:`tosscatch.robots.ik._dls_chain`) against Pinocchio's.

Two independent implementations of the same descent: the compiled one on the arm's chain
(its own forward kinematics, Jacobian, ``log3``/``log6`` and Cholesky solve) and the
Pinocchio one (:func:`tosscatch.robots.ik._dls`). They sum in different orders, so they agree
to rounding step by step; over a long descent the rounding grows (a descent pressed against
a limit or near a singularity amplifies it by up to ~1.3 an iteration), so whole descents
are compared where the reference converges, as the catch window's do.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pinocchio as pin
import pytest
from robots_support import random_screw_robot

from tosscatch.robots import Robot, ik, inverse_kinematics, load_robot
from tosscatch.robots.chain import chain_of, tool_kinematics_into

ARMS = ("rodyman", "panda", "ur5", "talos_left_arm")
EPS = float(np.finfo(float).eps)
#: ``(tol_p, tol_r, max_iterations, lambda, max_step)``: the catch window's joint
#: configurations (planning.catch.joint_window) and its pose checks (robots.joint_reach).
SETTINGS = ((1e-9, 1e-9, 200, 1e-4, 0.5), (1e-6, 1e-5, 100, 1e-4, 0.5))


def _kinematics(robot: Robot, q: np.ndarray, frame_id: int) -> tuple[np.ndarray, np.ndarray]:
    arrays = chain_of(robot.model, frame_id).arrays()
    placements, axes, revolute, _, _, _, tool, support, _ = arrays
    n = robot.n
    g, J = np.empty((4, 4)), np.empty((6, n))
    scratch = np.empty((n, 4, 4)), np.empty((n, 6)), np.empty((2, 4, 4))
    tool_kinematics_into(placements, axes, revolute, tool, support, q, *scratch, g, J)
    return g, J


@pytest.mark.parametrize("name", ARMS)
def test_tool_kinematics_equal_pinocchios(name: str) -> None:
    robot = load_robot(name)
    rng = np.random.default_rng(1)
    fid = robot.tool_frame_id
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        g, J = _kinematics(robot, q, fid)
        pin.forwardKinematics(robot.model, robot.data, q)
        ref = pin.updateFramePlacement(robot.model, robot.data, fid).homogeneous
        J_ref = pin.computeFrameJacobian(robot.model, robot.data, q, fid, pin.LOCAL)
        np.testing.assert_allclose(g, ref, rtol=0, atol=1e-14)
        np.testing.assert_allclose(J, J_ref, rtol=0, atol=1e-14)


def test_kinematics_of_prismatic_joints_and_an_inner_frame() -> None:
    kinds = ["revolute", "prismatic", "revolute", "prismatic", "revolute"]
    robot = random_screw_robot(np.random.default_rng(6), n=5, joint_types=kinds)
    link3 = robot.frame_id("link3")
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = rng.uniform(-1.0, 1.0, robot.n)
        g, J = _kinematics(robot, q, link3)
        J_ref = pin.computeFrameJacobian(robot.model, robot.data, q, link3, pin.LOCAL)
        np.testing.assert_allclose(g, robot.fk(q, "link3"), rtol=0, atol=1e-14)
        np.testing.assert_allclose(J, J_ref, rtol=0, atol=1e-14)
        assert np.all(J[:, 3:] == 0.0)


def _angles() -> list[float]:
    """Angles [rad] across each branch of the logs: the Taylor series near 0, the nominal
    formula, the symmetric part within ~1e-5 of pi, and pi itself."""
    small = [0.0, 1e-15, 1e-12, 1e-9, 1e-6, 6e-6, 1e-4, 1e-2]
    return [*small, 0.5, 1.5, 3.0, *(math.pi - a for a in small)]


def _rotations(rng: np.random.Generator) -> list[np.ndarray]:
    out = []
    for angle in _angles():
        for _ in range(5):
            axis = rng.normal(size=3)
            out.append(pin.exp3(angle * axis / np.linalg.norm(axis)))
    return out


def test_log3_equals_pinocchios_near_0_and_pi() -> None:
    rng = np.random.default_rng(3)
    for R in _rotations(rng):
        w = np.empty(3)
        theta = ik._log3(R, w)
        ref = pin.log3(R)
        np.testing.assert_allclose(w, ref, rtol=0, atol=1e-13)
        # the angle near 0 comes from the trace (Pinocchio's too): sqrt(eps) accurate
        assert abs(theta - np.linalg.norm(ref)) < 1e-7
        # a logarithm of R; near pi the symmetric part gives the axis to sqrt(eps) only
        np.testing.assert_allclose(pin.exp3(w), R, rtol=0, atol=math.sqrt(EPS))


def test_log6_equals_pinocchios_near_0_and_pi() -> None:
    rng = np.random.default_rng(4)
    for R in _rotations(rng):
        p = rng.normal(size=3)
        out = np.empty(6)
        ik._log6(R, p, out)
        ref = pin.log6(pin.SE3(R, p)).vector
        np.testing.assert_allclose(out, ref, rtol=0, atol=1e-12 * (1.0 + np.abs(ref).max()))
        back = pin.exp6(pin.Motion(out)).homogeneous  # a logarithm of [R, p]
        np.testing.assert_allclose(back[:3, 3], p, rtol=0, atol=1e-12)


def _settings(robot: Robot, kind: tuple, iterations: int, stall: int) -> tuple:
    tol_p, tol_r, _, lam, step = kind
    return (robot.tool_frame_id, tol_p, tol_r, iterations, lam, step, stall)


def _both(robot: Robot, T: np.ndarray, q0: np.ndarray, settings: tuple) -> tuple:
    ref = ik._dls(robot, pin.SE3(T[:3, :3], T[:3, 3]), q0, settings)
    return ref, ik._chain_descent(robot, T, settings)(q0)


def _random_pairs(robot: Robot, count: int, seed: int) -> Iterator[tuple[np.ndarray, ...]]:
    """``count`` (tool target, start) pairs, each from a random configuration in the limits."""
    lower, upper = robot.joint_limits
    rng = np.random.default_rng(seed)
    for _ in range(count):
        T = robot.fk(ik._random_start(rng, lower, upper), "tool")
        yield T, ik._random_start(rng, lower, upper)


@pytest.mark.parametrize("name", ARMS)
def test_each_step_is_pinocchios_step(name: str) -> None:
    """Along the reference's descents from random starts to random targets, one compiled
    step from each iterate equals one Pinocchio step, to the rounding a solve with
    ``J J^T + lambda^2 I`` of that conditioning allows."""
    robot = load_robot(name)
    one = _settings(robot, SETTINGS[0], 1, 0)
    for T, q in _random_pairs(robot, 6, seed=5):
        for _ in range(40):
            (q_ref, _, e_ref), (q_ours, _, e_ours) = _both(robot, T, q, one)
            J = robot.body_jacobian(q)
            cond = np.linalg.cond(J @ J.T + one[4] ** 2 * np.eye(6))
            bound = 100.0 * EPS * (1.0 + cond * np.abs(q_ref - q).max())
            assert np.abs(q_ours - q_ref).max() <= bound
            # the excess is the residual [m, rad] over a tolerance of 1e-9: compare residuals
            tol = min(one[1], one[2])
            assert abs(e_ours - e_ref) * tol <= 1e-12 * (1.0 + e_ref * tol)
            if e_ref <= 0.0:
                break
            q = q_ref


@pytest.mark.parametrize("name", ARMS)
@pytest.mark.parametrize("kind", SETTINGS)
def test_converging_descents_equal_pinocchios(name: str, kind: tuple) -> None:
    """From starts near the target (the catch window seeds from its last solution), every
    descent the reference converges the compiled one converges too, in as many
    iterations, to the same ``q``; with and without the stall test."""
    robot = load_robot(name)
    lower, upper = robot.joint_limits
    rng = np.random.default_rng(6)
    converged = 0
    for trial in range(40):
        q0 = ik._random_start(rng, lower, upper)
        q_target = np.clip(q0 + rng.normal(0.0, 0.2, robot.n), lower, upper)
        settings = _settings(robot, kind, kind[2], 10 * (trial % 2))
        ref, ours = _both(robot, robot.fk(q_target, "tool"), q0, settings)
        if ref[2] > 0.0:
            continue
        converged += 1
        assert ours[1] == ref[1] and ours[2] <= 0.0
        np.testing.assert_allclose(ours[0], ref[0], rtol=0, atol=1e-10)
    assert converged >= 30  # the comparison covers most descents


@pytest.mark.parametrize("name", ARMS)
def test_inverse_kinematics_of_the_tool_reaches_the_target(name: str) -> None:
    """The public call (the compiled descent, restarts included) checked by Pinocchio's
    forward kinematics."""
    robot = load_robot(name)
    lower, upper = robot.joint_limits
    for T, q0 in _random_pairs(robot, 10, seed=7):
        res = inverse_kinematics(robot, T, q0, tol_position=1e-9, tol_rotation=1e-9)
        assert res.converged
        assert np.all((res.q >= lower) & (res.q <= upper))
        T_q = robot.fk(res.q, "tool")
        assert np.linalg.norm(T_q[:3, 3] - T[:3, 3]) <= 1e-9
        assert np.linalg.norm(pin.log3(T_q[:3, :3].T @ T[:3, :3])) <= 1e-9
