"""The absorb's speeds by differences: the batched rotation angle against ``log_so3`` per
interval, and both against the known angular rate of a constant-rate rotation."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from tosscatch.scenarios.pizza.absorb import speeds_by_differences


def _poses(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    g = np.tile(np.eye(4), (len(R), 1, 1))
    g[:, :3, :3], g[:, :3, 3] = R, p
    return g


def test_batched_angles_equal_the_per_interval_logarithm() -> None:
    rng = np.random.default_rng(3)
    n = 80
    t = np.cumsum(rng.uniform(1e-3, 2e-3, n))
    # steps from 1e-6 rad to near pi, about random axes
    rotvec = rng.normal(size=(n, 3))
    rotvec *= (np.geomspace(1e-6, 3.1, n) / np.linalg.norm(rotvec, axis=1))[:, None]
    steps = Rotation.from_rotvec(rotvec).as_matrix()
    R = np.empty((n, 3, 3))
    R[0] = np.eye(3)
    for i in range(1, n):  # R_i = R_{i-1} exp(rotvec_i): the step i-1 -> i turns |rotvec_i|
        R[i] = R[i - 1] @ steps[i]
    g = _poses(R, rng.normal(size=(n, 3)))
    v, w = speeds_by_differences(t, g)
    v_ref, w_ref = speeds_by_differences(t, g, batched=False)
    np.testing.assert_array_equal(v, v_ref)
    np.testing.assert_allclose(w, w_ref, rtol=1e-9, atol=0)
    np.testing.assert_allclose(w * np.diff(t), np.linalg.norm(rotvec[1:], axis=1), rtol=1e-9)


def test_a_constant_rate_rotation_and_translation() -> None:
    t = np.linspace(0.0, 0.2, 201)
    omega = np.array([0.3, -1.2, 2.0])  # [rad/s], body axes
    vel = np.array([0.1, 0.0, -0.4])  # [m/s]
    g = _poses(Rotation.from_rotvec(t[:, None] * omega).as_matrix(), t[:, None] * vel)
    for batched in (True, False):
        v, w = speeds_by_differences(t, g, batched=batched)
        np.testing.assert_allclose(v, np.linalg.norm(vel), rtol=1e-12)
        np.testing.assert_allclose(w, np.linalg.norm(omega), rtol=1e-10)
