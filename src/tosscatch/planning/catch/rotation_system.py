r"""The rotational catch plan's first-order system (see :mod:`.rotation` for its derivation).

``X = (w, a, b, y, m, q, J)`` (20 states) obeys a *quadratic* ODE. Here it is twice: as the
bilinear table ``X' = S (X[ia] * X[ib])`` that the compiled Taylor recursion runs on
(:func:`recursion_table`), and written out with cross products (:func:`rotation_rhs`, the
reference that checks the table and the right-hand side of the ``solve_bvp`` reference).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tosscatch._validate import Array

__all__ = ["Recursion", "recursion_table", "rotation_rhs"]

IntArray = npt.NDArray[np.intp]

_N = 20  # states
_W, _A, _B, _Y, _M, _Q, _J = (
    slice(0, 3),
    slice(3, 6),
    slice(6, 9),
    slice(9, 12),
    slice(12, 15),
    slice(15, 19),
    19,
)
_ORDER = 20  # Taylor order
# Taylor order of the Jacobian's columns (the nominal solution keeps _ORDER): a step sized for
# order-20 terms of relative size eps leaves order-13 terms of eps^(13/20), a Jacobian error of
# 8e-8 (eps = 1e-12) to 3e-6 (the loose 1e-9) on the benchmark plan, which Newton only uses for
# its steps (convergence is judged on the nominal residual); it costs 37 % of the full order's
# convolutions. Measured on 60 envelope problems: all solved, 7 % more Newton iterations,
# 38 % less time.
_DUAL_ORDER = 12
_EPS = 1e-12  # local truncation tolerance (relative to the state's size) of the step control
_MAX_STEPS = 400
_POWERS = np.arange(_ORDER + 1, dtype=float)


def _bilinear_structure(alpha: float, beta: float) -> tuple[Array, IntArray, IntArray]:
    """(S, ia, ib) with ``X' = S (X[ia] * X[ib])`` for the system above.

    State 20 is the constant 1, so the linear terms are products with it.
    """
    one = _N
    terms: list[tuple[int, int, int, float]] = []  # (row, i, j, coefficient)
    for i in range(3):
        terms.append((0 + i, 3 + i, one, 1.0))  # w' = a
        terms.append((3 + i, 6 + i, one, 1.0))  # a' = b ...
        terms.append((6 + i, 3 + i, one, beta / alpha))  # b' = (beta a - y) / alpha ...
        terms.append((6 + i, 9 + i, one, -1.0 / alpha))
        terms.append((9 + i, 12 + i, one, -1.0))  # y' = ... - m

    def cross(row: int, u: int, v: int, coef: float) -> None:  # rows += coef * (u x v)
        for c, a, b, sign in ((0, 1, 2, 1), (0, 2, 1, -1), (1, 2, 0, 1), (1, 0, 2, -1)):
            terms.append((row + c, u + a, v + b, coef * sign))
        for c, a, b, sign in ((2, 0, 1, 1), (2, 1, 0, -1)):
            terms.append((row + c, u + a, v + b, coef * sign))

    cross(3, 0, 3, -0.5)  # a' += -w x a / 2
    cross(6, 0, 6, -0.5)  # b' += -w x b / 2
    cross(9, 3, 6, 0.5 * alpha)  # y' += alpha/2 a x b
    cross(12, 0, 12, -1.0)  # m' += -w x m
    for i in range(3):  # q' = q (0, w) / 2: qw' = -qv.w/2, qv' = (qw w + qv x w)/2
        terms.append((15, 16 + i, i, -0.5))
        terms.append((16 + i, 15, i, 0.5))
        terms.append((19, 6 + i, 6 + i, alpha))  # J' = alpha |b|^2 + beta |a|^2
        terms.append((19, 3 + i, 3 + i, beta))
    cross(16, 16, 0, 0.5)
    S = np.zeros((_N, len(terms)))
    ia = np.empty(len(terms), dtype=np.intp)
    ib = np.empty(len(terms), dtype=np.intp)
    for r, (row, i, j, coef) in enumerate(terms):
        S[row, r] = coef
        ia[r] = i
        ib[r] = j
    return S, ia, ib


def rotation_rhs(X: Array, alpha: float, beta: float) -> Array:
    """The first-order system written out with cross products (independent of the bilinear
    table; used to check it). X: (20, ...) states, returns X' of the same shape."""
    w, a, b, y, m, q = X[_W], X[_A], X[_B], X[_Y], X[_M], X[_Q]
    out = np.empty_like(X)
    out[_W] = a
    out[_A] = b - 0.5 * np.cross(w, a, axis=0)
    out[_B] = (beta * a - y) / alpha - 0.5 * np.cross(w, b, axis=0)
    out[_Y] = 0.5 * alpha * np.cross(a, b, axis=0) - m
    out[_M] = -np.cross(w, m, axis=0)
    out[15] = -0.5 * (q[1] * w[0] + q[2] * w[1] + q[3] * w[2])
    out[16:19] = 0.5 * np.cross(q[1:], w, axis=0) + 0.5 * q[0] * w
    out[_J] = alpha * (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]) + beta * (
        a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
    )
    return out


@dataclass(frozen=True)
class Recursion:
    """The bilinear table in the form of the compiled Taylor recursion (see
    :func:`recursion_table` and :mod:`._kernels`)."""

    quad: IntArray  # (R, 3) (state row, factor a, factor b) of the quadratic products
    quad_coef: Array  # (R,)
    lin: IntArray  # (L, 2) (state row, state column) of the linear terms
    lin_coef: Array  # (L,)


@functools.lru_cache(maxsize=64)
def recursion_table(alpha: float, beta: float) -> Recursion:
    """The Taylor recursion of the system, from the bilinear table (cached per weights).

    The table's linear terms (products with the constant) act on the order-k coefficients
    directly, and the cost row ``J`` is left out of the recursion (it feeds back into nothing;
    :func:`_cost_coefficients` adds it afterwards), so only the 36 genuinely quadratic products
    are convolved: ``X_(k+1) = (S_q sum_i X_i[ia] X_(k-i)[ib] + L X_k) / (k + 1)``.

    Dual form (the Jacobian of the shooting map): a state of 9 columns, the nominal solution
    ``x`` and its derivatives ``dx_j`` along the 8 unknowns, obeys the same recursion with the
    product rule ``(a b)_j = a db_j + da_j b`` (:func:`._kernels.taylor_rotation`), exact to
    rounding up to its Taylor order (``_DUAL_ORDER``) and about half the multiplications of a
    complex step on the same 8 directions.
    """
    S, ia, ib = _bilinear_structure(alpha, beta)
    rows = np.argmax(S != 0.0, axis=0)  # each table column feeds exactly one state
    coef = S[rows, np.arange(S.shape[1])]
    linear = ib == _N
    quad = ~linear & (rows != _J)
    return Recursion(
        quad=np.ascontiguousarray(np.stack([rows[quad], ia[quad], ib[quad]], axis=1), np.int64),
        quad_coef=np.ascontiguousarray(coef[quad]),
        lin=np.ascontiguousarray(np.stack([rows[linear], ia[linear]], axis=1), np.int64),
        lin_coef=np.ascontiguousarray(coef[linear]),
    )
