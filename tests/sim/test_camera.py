"""The simulated camera: seeded, unbiased, with the stated noise levels."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from tosscatch.errors import SimulationError
from tosscatch.sim.camera import Camera


def test_noise_statistics_match_the_stated_standard_deviations() -> None:
    cam = Camera(200.0, 0.002, math.radians(1.0), np.random.default_rng(0))
    R = np.asarray(pin.exp3(np.array([0.3, -0.2, 1.0])))
    p = np.array([0.3, -0.2, 1.6])
    n = 4000
    dp = np.empty((n, 3))
    dth = np.empty((n, 3))
    for k in range(n):
        m = cam.measure(0.0, p, R)
        dp[k] = m.p - p
        dth[k] = np.asarray(pin.log3(m.R @ R.T))
        assert abs(np.linalg.det(m.R) - 1.0) < 1e-12
    # std error of a std estimate ~ sigma / sqrt(2 n) ~ 1.1 %: allow 5 %
    assert np.allclose(dp.std(axis=0), 0.002, rtol=0.05)
    assert np.allclose(dth.std(axis=0), math.radians(1.0), rtol=0.05)
    assert np.all(np.abs(dp.mean(axis=0)) < 4 * 0.002 / math.sqrt(n))


def test_same_seed_same_measurements_and_zero_noise_is_exact() -> None:
    R = np.eye(3)
    p = np.zeros(3)
    a = Camera(100.0, 0.002, 0.01, np.random.default_rng(7)).measure(0.1, p, R)
    b = Camera(100.0, 0.002, 0.01, np.random.default_rng(7)).measure(0.1, p, R)
    assert np.array_equal(a.p, b.p) and np.array_equal(a.R, b.R)
    exact = Camera(100.0, 0.0, 0.0, np.random.default_rng(7)).measure(0.1, p, R)
    assert np.array_equal(exact.p, p) and np.array_equal(exact.R, R)


def test_frame_times_and_bad_inputs() -> None:
    cam = Camera(200.0, 0.0, 0.0, np.random.default_rng(0))
    assert np.allclose(cam.frame_times(0.1, 0.12), [0.1, 0.105, 0.11, 0.115, 0.12])
    with pytest.raises(SimulationError, match="rate_hz"):
        Camera(0.0, 0.0, 0.0, np.random.default_rng(0))
    with pytest.raises(SimulationError, match="rng"):
        Camera(10.0, 0.0, 0.0, 3)  # type: ignore[arg-type]
    with pytest.raises(SimulationError, match="R"):
        cam.measure(0.0, np.zeros(3), np.ones((3, 3)))
