"""Gaussian elimination with partial pivoting and Cholesky's factorisation as numba kernels,
shared by the compiled kernels that solve small dense systems (the grasp's KKT system and its
reduced mass matrix, the toss law's).

LAPACK's ``getrf`` / ``getrs`` do the same pivoting; kernels of their own avoid the call's
overhead from inside other kernels. :func:`lu_factor_in_place` keeps the multipliers and the
pivots, so that a matrix solved for several right sides (the tracking tick's KKT system
under two torques) is factored once; :func:`solve_in_place` is the pair on one right side,
the same operations in the same order as eliminating the right side along with the matrix.
:func:`cholesky_in_place` and :func:`cholesky_solve_in_place` are LAPACK's ``potrf`` /
``potrs`` for a symmetric positive-definite matrix. Each caller keeps its NumPy reference
test.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

from tosscatch._validate import Array

__all__ = [
    "cholesky_in_place", "cholesky_solve_in_place", "lu_factor_in_place", "lu_solve_in_place",
    "solve_in_place",
]  # fmt: skip

Pivots = npt.NDArray[np.int64]  # the row swapped into place at each step


@njit(cache=True)
def lu_factor_in_place(K: Array, piv: Pivots) -> bool:
    """Overwrite ``K`` (m, m) with its LU factors (``U`` on and above the diagonal, the
    multiplier of row ``i`` at column ``c`` below it, as it stood at step ``c``) and ``piv``
    (m,) int with the row swapped into place at each step; ``False`` (``K`` partly reduced)
    when a pivot is exactly zero."""
    m = K.shape[0]
    for c in range(m):
        p = c
        big = abs(K[c, c])
        for i in range(c + 1, m):
            if abs(K[i, c]) > big:
                big, p = abs(K[i, c]), i
        if big == 0.0:
            return False
        piv[c] = p
        if p != c:  # the columns left of c keep each step's multipliers where they were made
            for j in range(c, m):
                K[c, j], K[p, j] = K[p, j], K[c, j]
        for i in range(c + 1, m):
            f = K[i, c] / K[c, c]
            K[i, c] = f
            if f != 0.0:
                for j in range(c + 1, m):
                    K[i, j] -= f * K[c, j]
    return True


@njit(cache=True)
def lu_solve_in_place(K: Array, piv: Pivots, X: Array) -> None:
    """Overwrite ``X`` (m, r) with ``K^-1 X`` from :func:`lu_factor_in_place`'s ``K, piv``:
    each step's swap and elimination applied to ``X`` in the factorisation's order, then the
    back substitution."""
    m = K.shape[0]
    r = X.shape[1]
    for c in range(m):
        p = piv[c]
        if p != c:
            for j in range(r):
                X[c, j], X[p, j] = X[p, j], X[c, j]
        for i in range(c + 1, m):
            f = K[i, c]
            if f != 0.0:
                for j in range(r):
                    X[i, j] -= f * X[c, j]
    for c in range(m - 1, -1, -1):
        for j in range(r):
            s = X[c, j]
            for k in range(c + 1, m):
                s -= K[c, k] * X[k, j]
            X[c, j] = s / K[c, c]


@njit(cache=True)
def solve_in_place(K: Array, X: Array) -> bool:
    """Overwrite ``X`` (m, r) with ``K^-1 X`` for ``K`` (m, m), destroying ``K``; ``False``
    (``X`` untouched) when a pivot is exactly zero."""
    piv = np.empty(K.shape[0], dtype=np.int64)
    if not lu_factor_in_place(K, piv):
        return False
    lu_solve_in_place(K, piv, X)
    return True


@njit(cache=True)
def cholesky_in_place(H: Array) -> bool:
    """Overwrite the lower triangle of the symmetric ``H`` (m, m) with ``L``, ``H = L L^T``;
    ``False`` (``H`` partly overwritten) when a pivot is not positive: ``H`` is not positive
    definite to rounding (a NaN entry is not reported: it propagates into ``L``, as a
    non-finite matrix does through :func:`lu_factor_in_place`, for the caller's finiteness
    check)."""
    m = H.shape[0]
    for j in range(m):
        d = H[j, j]
        for k in range(j):
            d -= H[j, k] * H[j, k]
        if d <= 0.0:
            return False
        d = np.sqrt(d)
        H[j, j] = d
        for i in range(j + 1, m):
            s = H[i, j]
            for k in range(j):
                s -= H[i, k] * H[j, k]
            H[i, j] = s / d
    return True


@njit(cache=True)
def cholesky_solve_in_place(L: Array, x: Array) -> None:
    """Overwrite ``x`` (m,) with ``H^-1 x`` from :func:`cholesky_in_place`'s ``L``."""
    m = L.shape[0]
    for i in range(m):  # L z = x
        s = x[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(m - 1, -1, -1):  # L^T x = z
        s = x[i]
        for k in range(i + 1, m):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
