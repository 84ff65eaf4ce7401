"""Input validation shared by every public entry point.

Each helper takes the name of the field it checks and the exception class to raise (a
subclass of :class:`~tosscatch.errors.InputError`, so the message names the field), and
returns a fresh float64 array or float that the caller owns.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from tosscatch.errors import InputError

Array = npt.NDArray[np.float64]


def _as_float_array(x: Any, field: str, error: type[InputError]) -> Array:
    try:
        arr = np.array(x, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise error(field, f"must be numeric, got {type(x).__name__}") from err
    return arr


def _check_finite(arr: Array, field: str, error: type[InputError]) -> None:
    if not np.isfinite(arr).all():  # the method: no np.all dispatch on hot paths
        raise error(field, "must be finite (no NaN or Inf)")


def scalar(x: Any, field: str, error: type[InputError] = InputError) -> float:
    """A finite real number."""
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise error(field, f"must be a number, got {type(x).__name__}")
    value = float(x)
    if not math.isfinite(value):
        raise error(field, f"must be finite, got {value}")
    return value


def positive(x: Any, field: str, error: type[InputError] = InputError) -> float:
    """A finite number > 0."""
    value = scalar(x, field, error)
    if value <= 0.0:
        raise error(field, f"must be > 0, got {value}")
    return value


def nonnegative(x: Any, field: str, error: type[InputError] = InputError) -> float:
    """A finite number >= 0."""
    value = scalar(x, field, error)
    if value < 0.0:
        raise error(field, f"must be >= 0, got {value}")
    return value


def in_range(
    x: Any, lo: float, hi: float, field: str, error: type[InputError] = InputError
) -> float:
    """A finite number in the closed interval [lo, hi]."""
    value = scalar(x, field, error)
    if not lo <= value <= hi:
        raise error(field, f"must be in [{lo}, {hi}], got {value}")
    return value


def vector(x: Any, n: int, field: str, error: type[InputError] = InputError) -> Array:
    """A finite 1-D array of length ``n``."""
    arr = _as_float_array(x, field, error)
    if arr.shape != (n,):
        raise error(field, f"must have shape ({n},), got {arr.shape}")
    _check_finite(arr, field, error)
    return arr


def matrix(
    x: Any,
    shape: Sequence[int | None],
    field: str,
    error: type[InputError] = InputError,
) -> Array:
    """A finite array of the given shape (``None`` entries match any size)."""
    arr = _as_float_array(x, field, error)
    ok = arr.ndim == len(shape) and all(
        want is None or got == want for got, want in zip(arr.shape, shape, strict=True)
    )
    if not ok:
        wanted = "(" + ", ".join("*" if s is None else str(s) for s in shape) + ")"
        raise error(field, f"must have shape {wanted}, got {arr.shape}")
    _check_finite(arr, field, error)
    return arr


def rotation(x: Any, field: str, error: type[InputError] = InputError, tol: float = 1e-6) -> Array:
    """A 3x3 rotation matrix: ``R^T R = I`` within ``tol`` (Frobenius) and ``det R = +1``."""
    R = matrix(x, (3, 3), field, error)
    e = (R.T @ R - np.eye(3)).ravel()
    orth = math.sqrt(float(e.dot(e)))  # the Frobenius norm, as numpy.linalg.norm sums it
    if orth > tol:
        raise error(field, f"must be orthonormal (|R^T R - I| <= {tol}), got {orth:.3g}")
    (a, b, c), (d, e, f), (g, h, i) = R.tolist()
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)  # cofactors
    if det < 0.0:
        raise error(field, f"must have det(R) = +1 (a proper rotation), got {det:.6g}")
    return R


def transform(x: Any, field: str, error: type[InputError] = InputError, tol: float = 1e-6) -> Array:
    """A 4x4 homogeneous transform with a rotation block and last row ``[0, 0, 0, 1]``."""
    T = matrix(x, (4, 4), field, error)
    rotation(T[:3, :3], f"{field}[:3, :3]", error, tol)
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=tol):
        raise error(field, f"last row must be [0, 0, 0, 1], got {T[3].tolist()}")
    return T


def spd(x: Any, field: str, error: type[InputError] = InputError, tol: float = 1e-9) -> Array:
    """A symmetric positive-definite square matrix."""
    M = _as_float_array(x, field, error)
    if M.ndim != 2 or M.shape[0] != M.shape[1]:
        raise error(field, f"must be a square matrix, got shape {M.shape}")
    _check_finite(M, field, error)
    scale = max(1.0, float(np.max(np.abs(M))))
    if float(np.max(np.abs(M - M.T))) > tol * scale:
        raise error(field, "must be symmetric")
    eig_min = float(np.linalg.eigvalsh(M).min())
    if eig_min <= 0.0:
        raise error(field, f"must be positive definite, smallest eigenvalue {eig_min:.3g}")
    return M
