"""The compiled catch-pose check (:func:`tosscatch.robots.joint_reach.pose_reach`) against its
Pinocchio reference (``compiled=False``) and against the definitions it checks.

The compiled check does everything on the arm's chain (the target's least rotation, the IK
descents and restarts, the residuals, numba's SVD, the weighted velocity by elimination); the
reference calls :func:`~tosscatch.robots.inverse_kinematics` on a target built with
Pinocchio's exponential, Pinocchio's Jacobian and NumPy's SVD and solve. Targets are the
tool poses of random configurations (reachable), seeds near them (the catch window's
warm starts) or anywhere in the limits (restarts).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tosscatch.robots import Robot, load_robot
from tosscatch.robots.ik import _random_start
from tosscatch.robots.joint_reach import (
    PoseReach,
    ReachArrays,
    pose_reach,
    velocity_limit_weights,
    weighted_velocity,
)

ARMS = ("rodyman", "panda", "ur5", "talos_left_arm")


def _cases(robot: Robot, count: int, seed: int):  # type: ignore[no-untyped-def]
    """``(p, z, V, q_seed)``: a random configuration's tool position and z-axis, a random
    body twist, and a seed near it (two in three) or anywhere in the limits."""
    lower, upper = robot.joint_limits
    rng = np.random.default_rng(seed)
    for k in range(count):
        q = _random_start(rng, lower, upper)
        g = robot.fk(q)
        V = rng.normal(size=6) * [0.5, 0.5, 0.5, 1.0, 1.0, 5.0]
        near = np.clip(q + rng.normal(size=robot.n) * 0.2, lower, upper)
        seed_q = near if k % 3 else _random_start(rng, lower, upper)
        yield g[:3, 3], g[:3, 2], V, seed_q


def _agree(a: PoseReach, b: PoseReach) -> None:
    assert (a.ok, a.constraint) == (b.ok, b.constraint)
    if b.constraint == "joint_limits":  # a failed descent: its last iterate is not compared
        assert math.isnan(a.sigma_min) and math.isnan(a.velocity_usage)
        return
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-8)
    assert a.sigma_min == pytest.approx(b.sigma_min, rel=1e-9, abs=1e-12)
    assert a.velocity_usage == pytest.approx(b.velocity_usage, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("name", ARMS)
def test_the_compiled_check_is_the_reference_check(name: str) -> None:
    """The compiled check, gathering the robot's arrays itself or handed them once (the catch
    window's use), against the reference."""
    robot = load_robot(name)
    arrays = ReachArrays.of(robot)
    outcomes = set()
    for p, z, V, q_seed in _cases(robot, 40, seed=7):
        for sigma_min in (0.0, 0.15):
            ours = pose_reach(robot, p, z, V, q_seed, sigma_min)
            held = pose_reach(robot, p, z, V, q_seed, sigma_min, arrays=arrays)
            ref = pose_reach(robot, p, z, V, q_seed, sigma_min, compiled=False)
            _agree(ours, ref)
            _agree(held, ref)
            outcomes.add(ref.constraint)
    assert "" in outcomes and len(outcomes) >= 2  # both admissible and rejected poses


@pytest.mark.parametrize("name", ["rodyman", "ur5"])
def test_an_admissible_check_holds_its_definitions(name: str) -> None:
    """At the returned ``q`` the tool is at ``p`` with z-axis ``z`` (the IK tolerances), and
    ``sigma_min`` and the usage are those of the body Jacobian there (NumPy)."""
    robot = load_robot(name)
    lim = robot.velocity_limits
    for p, z, V, q_seed in _cases(robot, 30, seed=8):
        out = pose_reach(robot, p, z, V, q_seed, 0.0)
        if out.constraint == "joint_limits":
            continue
        g = robot.fk(out.q)
        assert np.linalg.norm(g[:3, 3] - p) <= 1e-6
        assert math.acos(min(1.0, float(g[:3, 2] @ z))) <= 1e-5 + 1e-7
        J = robot.body_jacobian(out.q)
        assert out.sigma_min == pytest.approx(np.linalg.svd(J, compute_uv=False)[-1], rel=1e-12)
        qd = weighted_velocity(J, V, velocity_limit_weights(lim))
        np.testing.assert_allclose(J @ qd, V, atol=1e-9 * (1.0 + np.abs(V).max()))
        assert out.velocity_usage == pytest.approx(float(np.max(np.abs(qd) / lim)), rel=1e-9)
