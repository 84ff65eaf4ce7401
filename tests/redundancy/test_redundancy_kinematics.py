"""Augmented kinematics: Jacobian by finite differences, inverse kinematics, and agreement
with the robot model (Pinocchio) and its closed-form helpers."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.errors import RedundancyError
from tosscatch.redundancy.augmented_kinematics import AugmentedPlanarArm
from tosscatch.robots import planar_2r, planar_2r_jacobian, planar_2r_position

RNG = np.random.default_rng(7)


@pytest.mark.parametrize("psi", [0.0, 0.7, -np.pi / 2])
def test_jacobian_matches_central_differences(psi: float) -> None:
    arm = AugmentedPlanarArm(0.32, 0.28, psi)
    for q in RNG.uniform([-3, -3, 0], [3, 3, 0.05], size=(20, 3)):
        J = arm.jacobian(q)
        eps = 1e-6
        fd = np.column_stack(
            [(arm.position(q + eps * e) - arm.position(q - eps * e)) / (2 * eps) for e in np.eye(3)]
        )
        assert np.max(np.abs(J - fd)) < 1e-9


def test_agrees_with_robot_model_and_its_closed_form() -> None:
    arm = AugmentedPlanarArm(0.32, 0.32)
    robot = planar_2r(virtual_joint=True, q3_max=0.05)
    for q in RNG.uniform([-3, -3, 0], [3, 3, 0.05], size=(10, 3)):
        p_pin = robot.fk(q)[:3, 3]  # world (x, 0, z) = paper (x1, x2)
        assert np.allclose(arm.position(q), [p_pin[0], p_pin[2]], atol=1e-14)
        assert np.allclose(arm.position(q), planar_2r_position(q), atol=1e-14)
        assert np.allclose(arm.jacobian(q), planar_2r_jacobian(q), atol=1e-14)


@pytest.mark.parametrize("elbow", [-1, 1])
@pytest.mark.parametrize("psi", [0.0, 0.4])
def test_inverse_round_trip_and_branch(elbow: int, psi: float) -> None:
    arm = AugmentedPlanarArm(0.32, 0.32, psi, elbow)
    x = np.array([[0.13, 0.56], [0.33, 0.38], [-0.2, 0.3]])
    q3 = np.array([0.015, 0.0, 0.04])
    q = arm.inverse(x, q3)
    assert np.allclose(arm.position(q), x, atol=1e-13)
    assert np.allclose(q[:, 2], q3)
    delta = np.arctan2(q3 * np.sin(psi), 0.32 + q3 * np.cos(psi))
    assert np.all(elbow * (q[:, 1] + delta) > 0)


def test_out_of_reach_gives_nan() -> None:
    arm = AugmentedPlanarArm(0.32, 0.32)
    q = arm.inverse(np.array([0.7, 0.0]), 0.01)
    assert np.all(np.isnan(q[:2]))
    lo, hi = arm.reach(0.01)
    assert lo == pytest.approx(0.01) and hi == pytest.approx(0.65)


def test_points_layout() -> None:
    arm = AugmentedPlanarArm(0.32, 0.32)
    q = np.array([0.3, -0.5, 0.01])
    pts = arm.points(q, 0.015)
    assert np.allclose(pts[0], 0.0)
    assert np.allclose(pts[4], arm.position(q))
    assert np.linalg.norm(pts[3] - pts[2]) == pytest.approx(0.015)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"l1": 0.0, "l2": 0.3}, "l1"), ({"l1": 0.3, "l2": 0.3, "elbow": 0}, "elbow")],
)
def test_bad_input(kwargs: dict, field: str) -> None:
    with pytest.raises(RedundancyError) as info:
        AugmentedPlanarArm(**kwargs)
    assert info.value.field == field
