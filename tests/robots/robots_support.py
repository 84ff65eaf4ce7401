"""Independent reference implementations for the robot tests (no Pinocchio in here).

- :func:`poe_fk`: Satici eq. (4) with the matrix exponential of ``hat6(xi) theta`` computed by
  :func:`scipy.linalg.expm`.
- :func:`log_se3`: the SE(3) logarithm by :func:`scipy.linalg.logm`.
- :func:`random_screw_robot`: a random serial arm (random unit axes, points, home pose and
  SPD link inertias) for property tests.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg

from tosscatch.robots import LinkInertia, Robot


def hat3(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def hat6(xi: np.ndarray) -> np.ndarray:
    X = np.zeros((4, 4))
    X[:3, :3] = hat3(xi[3:])
    X[:3, 3] = xi[:3]
    return X


def vee6(X: np.ndarray) -> np.ndarray:
    return np.array([X[0, 3], X[1, 3], X[2, 3], X[2, 1], X[0, 2], X[1, 0]])


def screw(omega: np.ndarray, point: np.ndarray) -> np.ndarray:
    """``xi = [-w x q; w]`` (Satici Sec. III)."""
    return np.concatenate((-np.cross(omega, point), omega))


def poe_fk(screws: np.ndarray, home: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """``g_st(theta) = exp(xi_1 theta_1) ... exp(xi_n theta_n) g_st(0)`` (Satici eq. (4))."""
    g = np.eye(4)
    for xi, th in zip(screws, theta, strict=True):
        g = g @ scipy.linalg.expm(hat6(xi) * th)
    return g @ home


def log_se3(T: np.ndarray) -> np.ndarray:
    """Twist ``[v; w]`` with ``expm(hat6(xi)) = T`` (for T near the identity)."""
    return vee6(np.real(scipy.linalg.logm(T)))


def adjoint(T: np.ndarray) -> np.ndarray:
    R, p = T[:3, :3], T[:3, 3]
    A = np.zeros((6, 6))
    A[:3, :3] = R
    A[:3, 3:] = hat3(p) @ R
    A[3:, 3:] = R
    return A


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q @ np.diag(np.sign(np.diag(R)))
    if np.linalg.det(Q) < 0:
        Q[:, 0] *= -1.0
    return Q


def random_link(rng: np.random.Generator) -> LinkInertia:
    principal = rng.uniform(0.01, 0.1, size=3)
    a, b, c = principal
    principal = np.array([a + b, b + c, a + c])  # satisfies the triangle inequalities
    R = random_rotation(rng)
    return LinkInertia(
        mass=float(rng.uniform(0.5, 3.0)),
        com=rng.uniform(-0.5, 0.5, size=3),
        inertia=R @ np.diag(principal) @ R.T,
    )


def random_screw_robot(rng: np.random.Generator, n: int = 5, **kwargs: Any) -> Robot:
    omegas = rng.normal(size=(n, 3))
    omegas /= np.linalg.norm(omegas, axis=1, keepdims=True)
    points = rng.uniform(-0.5, 0.5, size=(n, 3))
    home = np.eye(4)
    home[:3, :3] = random_rotation(rng)
    home[:3, 3] = rng.uniform(-0.5, 0.5, size=3)
    links = [random_link(rng) for _ in range(n)]
    return Robot.from_screws(omegas, points, home, links, **kwargs)
