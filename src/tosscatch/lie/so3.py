"""SO(3): the rotation group and its Lie algebra so(3) identified with R^3.

Conventions: ``hat(w) @ x == cross(w, x)``; ``exp_so3(w)`` rotates by ``|w|`` [rad] about
``w/|w|``; ``log_so3`` returns the rotation vector with angle in [0, pi].
Right Jacobian ``J_r(w)``: ``exp(w + dw) = exp(w) exp(J_r(w) dw) + O(dw^2)``; the left
Jacobian is ``J_l(w) = J_r(-w) = J_r(w)^T``, with ``exp(w + dw) = exp(J_l(w) dw) exp(w)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from tosscatch._validate import Array, matrix, rotation, vector
from tosscatch.errors import LieError


def hat(w: Any) -> Array:
    """Skew-symmetric matrix of ``w`` (3,): ``hat(w) @ x = w x x``."""
    w = vector(w, 3, "w", LieError)
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def vee(W: Any, tol: float = 1e-9) -> Array:
    """Inverse of :func:`hat`; ``W`` must be skew-symmetric within ``tol`` (absolute)."""
    W = matrix(W, (3, 3), "W", LieError)
    asym = float(np.max(np.abs(W + W.T)))
    if asym > tol * max(1.0, float(np.max(np.abs(W)))):
        raise LieError("W", f"must be skew-symmetric, |W + W^T|_max = {asym:.3g}")
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def exp_so3(w: Any) -> Array:
    """Rotation matrix ``exp(hat(w))`` for a rotation vector ``w`` (3,) [rad]."""
    return np.asarray(pin.exp3(vector(w, 3, "w", LieError)), dtype=np.float64)


def log_so3(R: Any) -> Array:
    """Rotation vector (3,) of ``R``, angle in [0, pi] (Pinocchio's near-pi branch)."""
    return np.asarray(pin.log3(rotation(R, "R", LieError)), dtype=np.float64)


def right_jacobian_so3(w: Any) -> Array:
    """Right Jacobian of exp on SO(3) at ``w`` (Pinocchio's ``Jexp3``)."""
    return np.asarray(pin.Jexp3(vector(w, 3, "w", LieError)), dtype=np.float64)


def right_jacobian_inv_so3(w: Any) -> Array:
    """Inverse right Jacobian at ``w``: ``Jlog3(exp(w))`` (valid for ``|w| < pi``)."""
    w = vector(w, 3, "w", LieError)
    return np.asarray(pin.Jlog3(pin.exp3(w)), dtype=np.float64)


def left_jacobian_so3(w: Any) -> Array:
    """Left Jacobian ``J_l(w) = J_r(w)^T``."""
    return right_jacobian_so3(w).T.copy()


def left_jacobian_inv_so3(w: Any) -> Array:
    """Inverse left Jacobian ``J_l(w)^-1 = (J_r(w)^-1)^T``."""
    return right_jacobian_inv_so3(w).T.copy()
