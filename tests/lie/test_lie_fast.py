"""The unchecked layer against the checked one and Pinocchio (random inputs)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tosscatch.lie import fast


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
