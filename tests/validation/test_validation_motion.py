"""The tool's interpolated motion: through the samples, C1, and its twist is its derivative.

The twist the replay gives MuJoCo must be the derivative of the poses it gives it: checked
by central finite differences on the manifold at random instants of a random sampled motion.
"""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.errors import ValidationError
from tosscatch.lie import exp_so3, log_so3
from tosscatch.validation import ToolMotion


def _samples(seed: int, n: int = 12, dt: float = 1e-3) -> ToolMotion:
    """Samples of a smooth motion with a fast spin (49 rad/s about z, like the toss)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    c = rng.normal(size=(3, 3))
    T = np.tile(np.eye(4), (n, 1, 1))
    V = np.zeros((n, 6))
    for k, tk in enumerate(t):
        w = np.array([1.0, -0.5, 49.0]) + c[0] * tk * 100.0
        R = exp_so3(c[1] * 0.3) @ exp_so3(np.array([0.75, -0.5, 49.0]) * tk)
        p = c[2] * tk + 0.5 * np.array([0.0, 0.0, 40.0]) * tk**2
        T[k, :3, :3], T[k, :3, 3] = R, p
        V[k, :3] = R.T @ (c[2] + np.array([0.0, 0.0, 40.0]) * tk)
        V[k, 3:] = w
    return ToolMotion(t, T, V)


def test_passes_through_the_samples_with_their_twists() -> None:
    m = _samples(0)
    for k in range(1, m.t.size - 1):
        T, V = m.at(float(m.t[k]) + 1e-15)
        assert np.allclose(T, m.T_world_tool[k], atol=1e-9)
        assert np.allclose(V, m.V_body[k], atol=1e-6)


@pytest.mark.parametrize("seed", range(4))
def test_twist_is_the_finite_difference_of_the_poses(seed: int) -> None:
    m = _samples(seed)
    rng = np.random.default_rng(100 + seed)
    eps = 1e-7
    for time in rng.uniform(m.t[0] + 1e-5, m.t[-1] - 1e-5, size=20):
        T, V = m.at(float(time))
        Tm, _ = m.at(float(time) - eps)
        Tp, _ = m.at(float(time) + eps)
        v_fd = T[:3, :3].T @ (Tp[:3, 3] - Tm[:3, 3]) / (2 * eps)
        w_fd = log_so3(Tm[:3, :3].T @ Tp[:3, :3]) / (2 * eps)
        assert np.allclose(np.concatenate((v_fd, w_fd)), V, rtol=1e-6, atol=1e-5)


def test_is_continuous_across_samples_and_held_after_the_end() -> None:
    m = _samples(1)
    tk = float(m.t[5])
    Ta, Va = m.at(tk - 1e-9)
    Tb, Vb = m.at(tk + 1e-9)
    assert np.allclose(Ta, Tb, atol=1e-6) and np.allclose(Va, Vb, atol=1e-4)
    T, V = m.at(float(m.t[-1]) + 0.3)
    assert np.allclose(T, m.T_world_tool[-1]) and np.all(V == 0.0)


def test_rejects_times_that_do_not_increase() -> None:
    m = _samples(2)
    with pytest.raises(ValidationError, match=r"^t:"):
        ToolMotion(m.t[::-1], m.T_world_tool, m.V_body)


def _constant_twist_poses(V: np.ndarray, n: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    from tosscatch.lie import exp_se3

    T0 = np.eye(4)
    T0[:3, :3], T0[:3, 3] = exp_so3(np.array([0.2, -0.1, 0.4])), [0.3, -0.2, 1.4]
    t = np.arange(n) * dt
    return t, np.array([T0 @ exp_se3(V * tk) for tk in t])


def test_body_twists_of_a_constant_twist_are_exact() -> None:
    from tosscatch.validation.motion import body_twists_from_poses

    V = np.array([0.1, -0.4, -1.2, 0.9, -0.3, 49.0])
    t, T = _constant_twist_poses(V, 50, 1e-3)
    np.testing.assert_allclose(body_twists_from_poses(t, T), np.tile(V, (50, 1)), atol=1e-9)


def test_body_twists_of_a_varying_motion_converge_at_second_order() -> None:
    """A spin with angular acceleration and a cubic path (twist known in closed form): the
    central differences' error falls about fourfold when the step halves."""
    from tosscatch.validation.motion import body_twists_from_poses

    def pose_and_twist(t: float) -> tuple[np.ndarray, np.ndarray]:
        theta, dtheta = 49.0 * t + 800.0 * t**2, 49.0 + 1600.0 * t
        p = np.array([0.3 + 0.5 * t, -0.2 + 40.0 * t**3, 1.4 - 1.2 * t])
        dp = np.array([0.5, 120.0 * t**2, -1.2])
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = exp_so3(np.array([0.0, 0.0, theta])), p
        return T, np.concatenate((T[:3, :3].T @ dp, [0.0, 0.0, dtheta]))

    errors = []
    for dt in (2e-3, 1e-3):
        t = np.arange(round(0.02 / dt) + 1) * dt
        T = np.array([pose_and_twist(tk)[0] for tk in t])
        k = round(0.01 / dt)  # the same instant on both grids
        V_fd = body_twists_from_poses(t, T)
        errors.append(float(np.linalg.norm(V_fd[k] - pose_and_twist(t[k])[1])))
    assert 3.0 < errors[0] / errors[1] < 5.0, errors
