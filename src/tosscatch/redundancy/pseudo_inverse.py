"""Weighted pseudo-inverse and gradient projection (Schill eqs. (5)-(7)).

For a task Jacobian ``J`` (n x m, full row rank) and a symmetric positive-definite weight
``W`` (here diagonal, given by its diagonal ``w``), Schill eq. (6)

    J_W = W^-1 J^T (J W^-1 J^T)^-1

gives the joint velocity ``qdot = J_W xdot`` (eq. (5)) that solves ``J qdot = xdot`` with the
smallest ``qdot^T W qdot``. Gradient projection (Schill eq. (7)) adds

    k (I - J_W J) grad_w,

which lies in the null space of ``J`` because ``J (I - J_W J) = J - (J J_W) J = 0``
(``J J_W = I``). ``J_W`` and the projector are invariant to a positive scaling of ``W``, so only
the ratios of the weights matter.

All functions are vectorised over leading axes; the underscore-free public functions validate,
the ``_fast`` variants do not (hot loops).
"""

from __future__ import annotations

import numpy as np

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RedundancyError

__all__ = [
    "gradient_projection_rates",
    "null_space_projector",
    "weighted_pseudo_inverse",
]


def weighted_pseudo_inverse_fast(J: Array, w: Array) -> Array:
    """Schill eq. (6) without validation; ``J`` (..., n, m), ``w`` (..., m) -> (..., m, n)."""
    WinvJt = np.swapaxes(J, -1, -2) / w[..., :, None]  # W^-1 J^T, (..., m, n)
    A = J @ WinvJt  # J W^-1 J^T, (..., n, n), symmetric
    if A.shape[-1] == 2:
        # Closed-form 2 x 2 inverse (the planar task): faster than LAPACK on small batches,
        # and a singular A gives inf/NaN entries instead of an exception mid-integration.
        a, b, d = A[..., 0, 0], A[..., 0, 1], A[..., 1, 1]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            inv_det = 1.0 / (a * d - b * b)
            A_inv = np.empty_like(A)
            A_inv[..., 0, 0] = d * inv_det
            A_inv[..., 1, 1] = a * inv_det
            A_inv[..., 0, 1] = A_inv[..., 1, 0] = -b * inv_det
            return WinvJt @ A_inv
    # J_W = W^-1 J^T A^-1 = (A^-1 (W^-1 J^T)^T)^T because A is symmetric.
    return np.swapaxes(np.linalg.solve(A, np.swapaxes(WinvJt, -1, -2)), -1, -2)


def _check(J: object, w: object) -> tuple[Array, Array]:
    J_arr = np.asarray(J, dtype=float)
    if J_arr.ndim < 2:
        raise RedundancyError("J", f"must have shape (..., n, m), got {J_arr.shape}")
    m = J_arr.shape[-1]
    w_arr = np.asarray(w, dtype=float)
    if w_arr.shape[-1:] != (m,):
        raise RedundancyError("w", f"must have last dimension {m} (diag(W)), got {w_arr.shape}")
    if not (np.all(np.isfinite(J_arr)) and np.all(np.isfinite(w_arr))):
        raise RedundancyError("J", "J and w must be finite")
    if np.any(w_arr <= 0.0):
        raise RedundancyError("w", "weights must be > 0 (W positive definite)")
    return J_arr, w_arr


def weighted_pseudo_inverse(J: Array, w: Array) -> Array:
    """Weighted pseudo-inverse ``J_W`` of Schill eq. (6) with ``W = diag(w)``.

    Args:
        J: Jacobian(s), shape (..., n, m) with full row rank.
        w: diagonal(s) of ``W``, shape (..., m), all > 0.

    Returns:
        ``J_W``, shape (..., m, n).

    Raises:
        RedundancyError: wrong shapes, non-finite values, a non-positive weight, or a
            rank-deficient ``J`` (singular ``J W^-1 J^T``).
    """
    J_arr, w_arr = _check(J, w)
    try:
        JW = weighted_pseudo_inverse_fast(J_arr, w_arr)
    except np.linalg.LinAlgError as err:
        raise RedundancyError("J", "must have full row rank (J W^-1 J^T is singular)") from err
    if not np.all(np.isfinite(JW)):
        raise RedundancyError("J", "must have full row rank (J W^-1 J^T is singular)")
    return JW


def null_space_projector(J: Array, w: Array) -> Array:
    """``I - J_W J`` (Schill eq. (7)), shape (..., m, m)."""
    J_arr, w_arr = _check(J, w)
    m = J_arr.shape[-1]
    return np.eye(m) - weighted_pseudo_inverse(J_arr, w_arr) @ J_arr


def gradient_projection_rates_fast(
    J: Array, w: Array, xdot: Array, grad: Array | None = None, k: Array | float = 0.0
) -> Array:
    """Schill eq. (7) without validation: ``J_W xdot + k (I - J_W J) grad``, shape (..., m)."""
    JW = weighted_pseudo_inverse_fast(J, w)
    qdot = (JW @ xdot[..., :, None])[..., 0]
    if grad is not None:
        k_arr = np.asarray(k, dtype=float)
        # (I - J_W J) grad = grad - J_W (J grad)
        Jg = (J @ grad[..., :, None])[..., 0]
        qdot = qdot + k_arr[..., None] * (grad - (JW @ Jg[..., :, None])[..., 0])
    return qdot


def gradient_projection_rates(
    J: Array, w: Array, xdot: Array, grad: Array | None = None, k: float = 0.0
) -> Array:
    """Joint velocities of Schill eq. (5) (``grad`` None) or eq. (7).

    Args:
        J: Jacobian(s), shape (..., n, m).
        w: diagonal(s) of ``W``, shape (..., m), all > 0.
        xdot: task velocity, shape (..., n).
        grad: gradient of the secondary objective ``w(q)``, shape (..., m), or None.
        k: gain of the secondary objective (> 0 ascends ``w``, < 0 descends).

    Returns:
        ``qdot``, shape (..., m).
    """
    J_arr, w_arr = _check(J, w)
    xdot_arr = np.asarray(xdot, dtype=float)
    if xdot_arr.shape[-1:] != J_arr.shape[-2:-1]:
        raise RedundancyError("xdot", f"must have last dimension {J_arr.shape[-2]}")
    grad_arr = None
    if grad is not None:
        grad_arr = np.asarray(grad, dtype=float)
        if grad_arr.shape[-1:] != J_arr.shape[-1:]:
            raise RedundancyError("grad", f"must have last dimension {J_arr.shape[-1]}")
    k = v.scalar(k, "k", RedundancyError)
    weighted_pseudo_inverse(J_arr, w_arr)  # raises on a rank-deficient J
    return gradient_projection_rates_fast(J_arr, w_arr, xdot_arr, grad_arr, k)
