r"""Compiled algebra of the toss law (numba, ``cache=True``; :mod:`tosscatch.control.toss`).

The law runs at every control tick of the toss and the absorb; in NumPy its eq. (15)-(16)
algebra is five LAPACK calls (three solves, an inverse, a least-squares solve) and a dozen
small products, whose dispatch costs far more than the arithmetic on these 6 x 13 matrices.
:func:`toss_torques` does the same algebra in explicit loops:

- ``F_o = M_o (Vdot_d - K_d (V_so - V_d)) + phi_o`` (Satici eq. (15));
- ``Lambda`` from ``A_o^T Lambda = F_o``, ``A M^-1 Phi`` and ``A M^-1 A^T Lambda`` by Gaussian
  elimination with partial pivoting (what LAPACK's ``gesv`` does);
- ``G = A_r M_r^-1`` (``G^T = M_r^-1 A_r^T``, ``M_r`` symmetric) and the torque closest to
  ``tau_ref`` with ``G tau = rhs``: ``tau_ref`` plus the minimum-norm solution of
  ``G x = rhs - G tau_ref``, from the Householder QR of ``G^T = Q R``: ``x = Q R^-T r``
  (the same solution as ``numpy.linalg.lstsq`` for a ``G`` of full row rank).

A singular pivot or a ``G`` whose QR has a diagonal entry at or below ``lstsq``'s cutoff
(machine epsilon times ``max(6, n)`` times the largest) is reported, and the caller falls back
to the LAPACK path, which handles a rank-deficient ``G`` as ``lstsq`` does. The tests compare
the kernel with ``numpy.linalg.solve`` / ``inv`` / ``lstsq``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tosscatch._gauss import solve_in_place
from tosscatch._validate import Array

__all__ = ["toss_torques"]

_EPS = 2.220446049250313e-16  # float64 machine epsilon (numpy.finfo(float).eps)


@njit(cache=True)
def _solve(K_in: Array, B_in: Array) -> tuple[Array, bool]:
    """``K^-1 B`` for ``B`` (m, r) by Gaussian elimination with partial pivoting; ``False``
    when a pivot is exactly zero (inputs untouched)."""
    X = B_in.copy()
    return X, solve_in_place(K_in.copy(), X)


@njit(cache=True)
def _min_norm(Gt_in: Array, r: Array) -> tuple[Array, bool]:
    """The minimum-norm ``x`` (n,) of ``G x = r`` for ``G^T`` (n, m), ``m <= n``, by the
    Householder QR ``G^T = Q R``: ``x = Q [R^-T r; 0]``; ``False`` below ``lstsq``'s cutoff."""
    n, m = Gt_in.shape
    B = Gt_in.copy()
    V = np.zeros((n, m))  # the reflectors, column k acting on rows k..n-1
    for k in range(m):
        norm = 0.0
        for i in range(k, n):
            norm += B[i, k] * B[i, k]
        norm = math.sqrt(norm)
        alpha = -norm if B[k, k] >= 0.0 else norm  # the sign that avoids cancellation
        vv = 0.0
        for i in range(k, n):
            V[i, k] = B[i, k]
        V[k, k] -= alpha
        for i in range(k, n):
            vv += V[i, k] * V[i, k]
        if vv > 0.0:
            for j in range(k, m):
                s = 0.0
                for i in range(k, n):
                    s += V[i, k] * B[i, j]
                s *= 2.0 / vv
                for i in range(k, n):
                    B[i, j] -= s * V[i, k]
        B[k, k] = alpha
    biggest = 0.0
    for k in range(m):
        biggest = max(biggest, abs(B[k, k]))
    x = np.zeros(n)
    for k in range(m):  # R^T z = r, forward substitution
        if abs(B[k, k]) <= _EPS * max(m, n) * biggest:
            return x, False
        s = r[k]
        for j in range(k):
            s -= B[j, k] * x[j]
        x[k] = s / B[k, k]
    for k in range(m - 1, -1, -1):  # x = Q [z; 0], the reflectors in reverse order
        vv = 0.0
        s = 0.0
        for i in range(k, n):
            vv += V[i, k] * V[i, k]
            s += V[i, k] * x[i]
        if vv > 0.0:
            s *= 2.0 / vv
            for i in range(k, n):
                x[i] -= s * V[i, k]
    return x, True


@njit(cache=True)
def toss_torques(
    K_d: Array, M_o: Array, phi_o: Array, V_so: Array, V_d: Array, Vdot_d: Array, M: Array,
    Phi: Array, A: Array, chi: Array, M_r: Array, tau_ref: Array,
) -> tuple[Array, Array, Array, float, bool]:  # fmt: skip
    """``(tau, F_o, Lambda, |G tau - rhs|, True)`` of Satici eqs. (15)-(16) (module
    docstring); ``False`` last when a pivot is zero or ``G`` is rank-deficient."""
    nv = M.shape[0]
    n = nv - 6
    accel = np.empty(6)
    for i in range(6):
        s = Vdot_d[i]
        for j in range(6):
            s -= K_d[i, j] * (V_so[j] - V_d[j])
        accel[i] = s
    F_o = np.empty((6, 1))
    for i in range(6):
        s = phi_o[i]
        for j in range(6):
            s += M_o[i, j] * accel[j]
        F_o[i, 0] = s
    A_o_t = np.empty((6, 6))  # A_o^T
    A_r_t = np.empty((n, 6))  # A_r^T
    for r in range(6):
        for j in range(6):
            A_o_t[j, r] = A[r, j]
        for j in range(n):
            A_r_t[j, r] = A[r, 6 + j]
    Lam, ok_o = _solve(A_o_t, F_o)
    rhs_M = np.empty((nv, 2))  # [Phi, A^T Lambda]
    for i in range(nv):
        rhs_M[i, 0] = Phi[i]
        s = 0.0
        for r in range(6):
            s += A[r, i] * Lam[r, 0]
        rhs_M[i, 1] = s
    Mi, ok_m = _solve(M, rhs_M)
    Gt, ok_r = _solve(M_r, A_r_t)  # G^T = M_r^-1 A_r^T
    rhs = np.empty(6)
    for r in range(6):
        s = 0.0
        for i in range(nv):
            s += A[r, i] * Mi[i, 0]
        for i in range(nv):
            s -= A[r, i] * Mi[i, 1]
        rhs[r] = s - chi[r]
    res = np.empty(6)  # rhs - G tau_ref
    for r in range(6):
        s = rhs[r]
        for j in range(n):
            s -= Gt[j, r] * tau_ref[j]
        res[r] = s
    step, ok_g = _min_norm(Gt, res)
    tau = np.empty(n)
    for j in range(n):
        tau[j] = tau_ref[j] + step[j]
    err = 0.0
    for r in range(6):
        s = -rhs[r]
        for j in range(n):
            s += Gt[j, r] * tau[j]
        err += s * s
    F_out = np.empty(6)
    Lam_out = np.empty(6)
    for i in range(6):
        F_out[i] = F_o[i, 0]
        Lam_out[i] = Lam[i, 0]
    ok = ok_o and ok_m and ok_r and ok_g
    return tau, F_out, Lam_out, math.sqrt(err), ok
