"""Shared test helpers on SO(3) and SE(3): random rotations and poses, finite differences
taken on the manifold (perturbations ``X exp(+-h e_i)`` along body coordinates).

Built on Pinocchio's exponential maps, independent of :mod:`tosscatch.lie`, so that tests of
the library's own Lie layer compare against a second implementation.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly distributed rotation (3, 3): a normalised Gaussian quaternion (w, x, y, z)."""
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def random_pose(rng: np.random.Generator, spread: float = 1.0) -> np.ndarray:
    """A random transform (4, 4): uniform rotation, Gaussian position of std ``spread`` [m]."""
    T = np.eye(4)
    T[:3, :3] = random_rotation(rng)
    T[:3, 3] = spread * rng.normal(size=3)
    return T


def exp_twist(xi: np.ndarray) -> np.ndarray:
    """``exp(hat(xi))`` (4, 4) of a twist ``[v; w]`` (Pinocchio's ``exp6``)."""
    return np.asarray(pin.exp6(pin.Motion(np.asarray(xi, dtype=float))).homogeneous)


def exp_rotation(w: np.ndarray) -> np.ndarray:
    """``exp(hat(w))`` (3, 3) (Pinocchio's ``exp3``)."""
    return np.asarray(pin.exp3(np.asarray(w, dtype=float)))


def fd_se3(
    f: Callable[[np.ndarray], np.ndarray | float], T: np.ndarray, h: float = 1e-6
) -> np.ndarray:
    """Central differences of ``f`` along body twists: column i is
    ``(f(T exp(h e_i)) - f(T exp(-h e_i))) / 2h``; shape (m, 6) (m = size of ``f``)."""
    cols = []
    for i in range(6):
        xi = np.zeros(6)
        xi[i] = h
        plus, minus = np.atleast_1d(f(T @ exp_twist(xi))), np.atleast_1d(f(T @ exp_twist(-xi)))
        cols.append((plus - minus) / (2.0 * h))
    return np.stack(cols, axis=1)


def fd_so3(
    f: Callable[[np.ndarray], np.ndarray | float], R: np.ndarray, h: float = 1e-6
) -> np.ndarray:
    """Central differences of ``f`` along ``R exp(+-h e_i)``; shape (m, 3)."""
    cols = []
    for i in range(3):
        w = np.zeros(3)
        w[i] = h
        plus, minus = np.atleast_1d(f(R @ exp_rotation(w))), np.atleast_1d(f(R @ exp_rotation(-w)))
        cols.append((plus - minus) / (2.0 * h))
    return np.stack(cols, axis=1)
