"""Gaussian elimination with partial pivoting as a numba kernel, shared by the compiled
kernels that solve small dense systems (the grasp's KKT system, the toss law's).

LAPACK's ``gesv`` does the same pivoting; a kernel of its own avoids the call's overhead
from inside other kernels. Each caller keeps its NumPy reference test.
"""

from __future__ import annotations

from numba import njit

from tosscatch._validate import Array

__all__ = ["solve_in_place"]


@njit(cache=True)
def solve_in_place(K: Array, X: Array) -> bool:
    """Overwrite ``X`` (m, r) with ``K^-1 X`` for ``K`` (m, m), destroying ``K``; ``False``
    (``X`` then partly reduced) when a pivot is exactly zero."""
    m = K.shape[0]
    r = X.shape[1]
    for c in range(m):
        p = c
        big = abs(K[c, c])
        for i in range(c + 1, m):
            if abs(K[i, c]) > big:
                big, p = abs(K[i, c]), i
        if big == 0.0:
            return False
        if p != c:
            for j in range(m):
                K[c, j], K[p, j] = K[p, j], K[c, j]
            for j in range(r):
                X[c, j], X[p, j] = X[p, j], X[c, j]
        for i in range(c + 1, m):
            f = K[i, c] / K[c, c]
            if f != 0.0:
                for j in range(c + 1, m):
                    K[i, j] -= f * K[c, j]
                for j in range(r):
                    X[i, j] -= f * X[c, j]
    for c in range(m - 1, -1, -1):
        for j in range(r):
            s = X[c, j]
            for k in range(c + 1, m):
                s -= K[c, k] * X[k, j]
            X[c, j] = s / K[c, c]
    return True
