"""Kinematics contracts: PoE forward kinematics (Satici eq. (4)) and the body Jacobian."""

from __future__ import annotations

import numpy as np
import pytest
from robots_support import adjoint, log_se3, poe_fk, random_screw_robot, screw

from tosscatch.robots import Robot, planar_2r, rodyman_right_arm

SEED = 20240611


def _robots() -> list[tuple[str, Robot]]:
    rng = np.random.default_rng(SEED)
    return [
        ("rodyman", rodyman_right_arm()),
        ("planar_2r", planar_2r()),
        ("planar_2r_virtual", planar_2r(virtual_joint=True, q3_max=0.05)),
        ("random5", random_screw_robot(rng, 5)),
        ("random_mixed", random_screw_robot(rng, 4, joint_types=["revolute", "prismatic"] * 2)),
    ]


ROBOTS = _robots()
IDS = [name for name, _ in ROBOTS]


def _random_q(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    q = rng.uniform(-np.pi, np.pi, robot.n)
    lo, hi = robot.joint_limits
    finite = np.isfinite(lo) & np.isfinite(hi)
    q[finite] = rng.uniform(lo[finite], hi[finite])
    return q


def test_rodyman_fk_equals_independent_poe_of_the_paper() -> None:
    """Satici eq. (4) with the Sec. VII axes, points and g_st(0), written out here."""
    robot = rodyman_right_arm()
    p = robot.params
    l0y, l0z, l1, l2, l3 = (p[k] for k in ("l0y", "l0z", "l1", "l2", "l3"))
    s, c = np.sin(np.pi / 3), np.cos(np.pi / 3)
    w = [[0, -s, c], [-1, 0, 0], [0, -1, 0], [0, -1, 0], [0, 0, -1], [0, -1, 0], [0, 0, -1]]
    sh, el, wr = [0, -l0y, l0z], [0, -l0y, l0z - l1], [0, -l0y, l0z - l1 - l2]
    pts = [sh, sh, sh, el, wr, wr, wr]
    xis = np.array(
        [screw(np.array(wi, float), np.array(qi, float)) for wi, qi in zip(w, pts, strict=True)]
    )
    home = np.array(
        [[1, 0, 0, 0], [0, -1, 0, -l0y], [0, 0, -1, l0z - l1 - l2 - l3], [0, 0, 0, 1]], float
    )
    np.testing.assert_allclose(robot.screws, xis, atol=1e-15)
    np.testing.assert_allclose(robot.home_pose, home, atol=1e-15)
    rng = np.random.default_rng(SEED)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 7)
        np.testing.assert_allclose(robot.fk(q), poe_fk(xis, home, q), rtol=0, atol=1e-12)


@pytest.mark.parametrize(("name", "robot"), ROBOTS, ids=IDS)
def test_fk_equals_poe_of_its_screws(name: str, robot: Robot) -> None:
    rng = np.random.default_rng(SEED + 1)
    xis, home = robot.screws, robot.home_pose
    for _ in range(10):
        q = _random_q(robot, rng)
        np.testing.assert_allclose(robot.fk(q), poe_fk(xis, home, q), rtol=0, atol=1e-12)


def test_random_screw_robot_screws_are_the_given_axes() -> None:
    rng = np.random.default_rng(SEED + 2)
    n = 6
    omegas = rng.normal(size=(n, 3))
    omegas /= np.linalg.norm(omegas, axis=1, keepdims=True)
    points = rng.uniform(-1, 1, size=(n, 3))
    home = np.eye(4)
    home[:3, 3] = [0.1, 0.2, 0.3]
    links = [(1.0, np.zeros(3), np.eye(3) * 0.01)] * n
    robot = Robot.from_screws(omegas, points, home, links)
    expected = np.array([screw(w, q) for w, q in zip(omegas, points, strict=True)])
    np.testing.assert_allclose(robot.screws, expected, atol=1e-14)
    q = rng.uniform(-np.pi, np.pi, n)
    np.testing.assert_allclose(robot.fk(q), poe_fk(expected, home, q), atol=1e-12)


@pytest.mark.parametrize(("name", "robot"), ROBOTS, ids=IDS)
def test_body_jacobian_matches_finite_differences_on_se3(name: str, robot: Robot) -> None:
    """J_body[:, k] = d/dh log(g(q)^-1 g(q + h e_k)) at h = 0 (central differences)."""
    rng = np.random.default_rng(SEED + 3)
    h = 1e-6
    for _ in range(5):
        q = _random_q(robot, rng)
        g = robot.fk(q)
        g_inv = np.linalg.inv(g)
        fd = np.empty((6, robot.n))
        for k in range(robot.n):
            e = np.zeros(robot.n)
            e[k] = h
            fd[:, k] = (log_se3(g_inv @ robot.fk(q + e)) - log_se3(g_inv @ robot.fk(q - e))) / (
                2 * h
            )
        J = robot.body_jacobian(q)
        np.testing.assert_allclose(J, fd, rtol=0, atol=1e-8)
        # Spatial Jacobian is the adjoint image of the body Jacobian: V^s = Ad_g V^b.
        np.testing.assert_allclose(robot.spatial_jacobian(q), adjoint(g) @ J, atol=1e-12)


@pytest.mark.parametrize(("name", "robot"), ROBOTS, ids=IDS)
def test_body_jacobian_dot_matches_finite_differences_along_qdot(name: str, robot: Robot) -> None:
    rng = np.random.default_rng(SEED + 4)
    h = 1e-6
    for _ in range(5):
        q = _random_q(robot, rng)
        qdot = rng.normal(size=robot.n)
        fd = (robot.body_jacobian(q + h * qdot) - robot.body_jacobian(q - h * qdot)) / (2 * h)
        np.testing.assert_allclose(robot.body_jacobian_dot(q, qdot), fd, rtol=0, atol=1e-8)


def test_jacobian_of_other_frames() -> None:
    """Frames other than the tool: FD on SE(3) for the elbow of the arm."""
    robot = rodyman_right_arm()
    q = np.random.default_rng(SEED + 5).uniform(-2, 2, 7)
    h = 1e-6
    g_inv = np.linalg.inv(robot.fk(q, "elbow"))
    fd = np.column_stack(
        [
            (
                log_se3(g_inv @ robot.fk(q + h * e, "elbow"))
                - log_se3(g_inv @ robot.fk(q - h * e, "elbow"))
            )
            / (2 * h)
            for e in np.eye(7)
        ]
    )
    J = robot.body_jacobian(q, frame="elbow")
    np.testing.assert_allclose(J, fd, atol=1e-8)
    assert np.allclose(J[:, 4:], 0.0)  # the wrist joints do not move the elbow


def test_joint_origins_world_polyline() -> None:
    robot = rodyman_right_arm()
    q = np.random.default_rng(SEED + 6).uniform(-2, 2, 7)
    pts = robot.joint_origins_world(q)
    assert pts.shape == (9, 3)
    np.testing.assert_allclose(pts[0], 0.0)
    np.testing.assert_allclose(pts[1], robot.fk(q, "shoulder")[:3, 3], atol=1e-14)
    np.testing.assert_allclose(pts[4], robot.fk(q, "elbow")[:3, 3], atol=1e-14)
    np.testing.assert_allclose(pts[7], robot.fk(q, "wrist")[:3, 3], atol=1e-14)
    np.testing.assert_allclose(pts[-1], robot.fk(q)[:3, 3], atol=1e-14)
    p = robot.params
    assert np.linalg.norm(pts[4] - pts[1]) == pytest.approx(p["l1"], abs=1e-12)
    assert np.linalg.norm(pts[7] - pts[4]) == pytest.approx(p["l2"], abs=1e-12)
    assert np.linalg.norm(pts[8] - pts[7]) == pytest.approx(p["l3"], abs=1e-12)
