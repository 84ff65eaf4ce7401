"""The unchecked hot-loop layer ``tosscatch.lie.fast`` against the checked layer and Pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from manifold_support import exp_twist, random_pose, random_rotation
from tosscatch import lie
from tosscatch.lie import fast


@pytest.mark.parametrize("seed", range(5))
def test_cross_hat_and_triples_agree_with_numpy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=3), rng.normal(size=3)
    assert np.allclose(fast.cross(a, b), np.cross(a, b), atol=1e-15)
    assert np.allclose(fast.cross3(tuple(a), tuple(b)), np.cross(a, b), atol=1e-15)
    assert np.allclose(fast.hat(a) @ b, np.cross(a, b), atol=1e-15)
    assert np.allclose(fast.hat(a), lie.hat(a), atol=0.0)
    R = random_rotation(rng)
    assert np.allclose(fast.matvec3(R.tolist(), tuple(a)), R @ a, atol=1e-15)


@pytest.mark.parametrize("seed", range(5))
def test_adjoint_inverse_and_bracket_agree_with_the_checked_layer(seed: int) -> None:
    rng = np.random.default_rng(10 + seed)
    T = random_pose(rng)
    x, y = rng.normal(size=6), rng.normal(size=6)
    assert np.allclose(fast.adjoint(T[:3, :3], T[:3, 3]), lie.adjoint(T), atol=1e-14)
    assert np.allclose(fast.adjoint_transform(T), lie.adjoint(T), atol=1e-14)
    assert np.allclose(fast.inverse_se3(T) @ T, np.eye(4), atol=1e-14)
    assert np.allclose(fast.inverse_se3(T), lie.inverse_se3(T), atol=1e-14)
    assert np.allclose(fast.bracket(x, y), lie.bracket(x, y), atol=1e-14)
    # Pinocchio's action matrix is the same Ad_T for [v; w] twists
    pin_ad = pin.SE3(T[:3, :3], T[:3, 3]).action
    assert np.allclose(fast.adjoint_transform(T), pin_ad, atol=1e-14)
    # and Ad_T maps body twists to spatial ones: T exp(xi) T^-1 = exp(Ad_T xi)
    h = 1e-3
    lhs = T @ exp_twist(h * x) @ fast.inverse_se3(T)
    assert np.allclose(lhs, exp_twist(h * fast.adjoint_transform(T) @ x), atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_quaternion_to_matrix_agrees_with_pinocchio(seed: int) -> None:
    rng = np.random.default_rng(20 + seed)
    q = rng.normal(size=4) * rng.uniform(0.1, 3.0)  # not normalised on purpose
    w, x, y, z = q / np.linalg.norm(q)
    R_pin = pin.Quaternion(w, x, y, z).toRotationMatrix()  # Eigen order: (w, x, y, z)
    assert np.allclose(fast.quat_to_rotation(q), R_pin, atol=1e-14)
    assert np.allclose(fast.quat_to_rotation(-q), R_pin, atol=1e-14)  # q and -q: one rotation


def test_inv3_inverts() -> None:
    rng = np.random.default_rng(7)
    M = rng.normal(size=(3, 3)) + 3.0 * np.eye(3)
    assert np.allclose(fast.inv3(M) @ M, np.eye(3), atol=1e-13)


def test_cross_xyz_is_the_cross_product() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        u, v = rng.normal(size=3), rng.normal(size=3)
        assert np.allclose(fast.cross_xyz(*u, *v), np.cross(u, v), rtol=0, atol=1e-14)
        assert np.allclose(fast.cross(u, v), np.cross(u, v), rtol=0, atol=1e-14)


def test_quaternions_to_rotations_are_pinocchios() -> None:
    rng = np.random.default_rng(4)
    qs = rng.normal(size=(4, 40)) * rng.uniform(0.1, 10.0, size=40)  # any norm, (w, x, y, z)
    batch = fast.quat_to_rotation_batch(qs)
    for i in range(qs.shape[1]):
        w, x, y, z = qs[:, i] / np.linalg.norm(qs[:, i])
        R = pin.Quaternion(w, x, y, z).toRotationMatrix()  # Pinocchio's constructor: (w, x, y, z)
        assert np.allclose(fast.quat_to_rotation(qs[:, i]), R, atol=1e-14)
        assert np.allclose(batch[i], R, atol=1e-14)
        assert np.allclose(fast.quat_z_axis(qs[:, i]), R[:, 2], atol=1e-14)
    assert np.allclose(fast.quat_z_axis(qs), batch[:, :, 2].T, atol=1e-14)
