"""SE(3): rigid transforms and twists ``xi = [v; w]`` (linear first).

``hat6(xi) = [[hat(w), v], [0, 0]]``; ``Ad_T = [[R, hat(p) R], [0, R]]`` maps body twists to
spatial ones (``V^s = Ad_T V^b``); ``ad(xi) = [[hat(w), hat(v)], [0, hat(w)]]`` so that
``ad(xi) eta = [xi, eta]`` is the matrix commutator ``hat6(xi) hat6(eta) - hat6(eta) hat6(xi)``
read back as a twist (Murray–Li–Sastry sign convention).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from tosscatch._validate import Array, matrix, transform, vector
from tosscatch.errors import LieError
from tosscatch.lie import fast
from tosscatch.lie.so3 import hat


def hat6(xi: Any) -> Array:
    """4x4 matrix of the twist ``xi = [v; w]`` (6,)."""
    xi = vector(xi, 6, "xi", LieError)
    X = np.zeros((4, 4))
    X[:3, :3] = hat(xi[3:])
    X[:3, 3] = xi[:3]
    return X


def vee6(X: Any, tol: float = 1e-9) -> Array:
    """Inverse of :func:`hat6`; ``X`` must be in se(3) within ``tol``."""
    X = matrix(X, (4, 4), "X", LieError)
    W = X[:3, :3]
    scale = max(1.0, float(np.max(np.abs(X))))
    if float(np.max(np.abs(W + W.T))) > tol * scale or float(np.max(np.abs(X[3]))) > tol * scale:
        raise LieError("X", "must be in se(3): skew-symmetric 3x3 block and a zero last row")
    return np.array([X[0, 3], X[1, 3], X[2, 3], W[2, 1], W[0, 2], W[1, 0]])


def exp_se3(xi: Any) -> Array:
    """Homogeneous transform ``exp(hat6(xi))`` for a twist ``xi = [v; w]`` (6,)."""
    xi = vector(xi, 6, "xi", LieError)
    return np.asarray(pin.exp6(pin.Motion(xi)).homogeneous, dtype=np.float64)


def log_se3(T: Any) -> Array:
    """Twist ``[v; w]`` (6,) with ``exp_se3(log_se3(T)) = T``, rotation angle in [0, pi]."""
    T = transform(T, "T", LieError)
    return np.asarray(pin.log6(pin.SE3(T)).vector, dtype=np.float64)


def inverse_se3(T: Any) -> Array:
    """Inverse transform ``[[R^T, -R^T p], [0, 1]]``."""
    return fast.inverse_se3(transform(T, "T", LieError))


def adjoint(T: Any) -> Array:
    """6x6 adjoint ``Ad_T = [[R, hat(p) R], [0, R]]`` of ``T = (R, p)``."""
    T = transform(T, "T", LieError)
    return fast.adjoint(T[:3, :3], T[:3, 3])


def adjoint_inv(T: Any) -> Array:
    """6x6 ``Ad_{T^-1} = [[R^T, -R^T hat(p)], [0, R^T]]``."""
    T = transform(T, "T", LieError)
    R, p = T[:3, :3], T[:3, 3]
    return fast.adjoint(R.T, -R.T @ p)


def ad(xi: Any) -> Array:
    """6x6 small adjoint ``ad(xi) = [[hat(w), hat(v)], [0, hat(w)]]`` of ``xi = [v; w]``."""
    xi = vector(xi, 6, "xi", LieError)
    A = np.zeros((6, 6))
    W = hat(xi[3:])
    A[:3, :3] = W
    A[3:, 3:] = W
    A[:3, 3:] = hat(xi[:3])
    return A


def bracket(xi: Any, eta: Any) -> Array:
    """Lie bracket ``[xi, eta] = ad(xi) eta`` of two twists (6,)."""
    return ad(xi) @ vector(eta, 6, "eta", LieError)
