r"""Compiled algebra of the grasp DAE (numba, ``cache=True``; :mod:`tosscatch.grasp.dynamics`).

The integrator evaluates Satici eq. (11) four times per RKMK4 step; in NumPy each
evaluation is some forty small-array calls whose dispatch costs far more than the
arithmetic. These kernels do the same algebra in explicit loops (loops rather than array
expressions: they compile faster):

- :func:`system_terms`: the dough's ``M_o`` and ``phi_o`` (Satici eq. (9)), ``M``, ``Phi``,
  the independent rows ``A = D_sel [I6, -Ad_{g_ot} J]`` and
  ``chi = D_sel ([V_so, Ad_{g_ot} J qdot] - Ad_{g_ot} Jdot qdot)`` (derivation in
  :mod:`tosscatch.grasp.contacts`);
- :func:`kkt_solve`: ``[[M, -A^T], [-A, 0]] [Vdot; Lambda] = [T - Phi; chi]`` by Gaussian
  elimination with partial pivoting (what LAPACK's ``gesv`` does; the matrix is 19 x 19).

The tests compare both with the NumPy formulas of :mod:`tosscatch.grasp.contacts` and
``numpy.linalg.solve``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from tosscatch._gauss import solve_in_place
from tosscatch._validate import Array

__all__ = ["kkt_solve", "system_terms"]


@njit(cache=True)
def _relative_adjoint(g_so: Array, g_st: Array) -> Array:
    """``Ad_{g_ot}`` (6, 6) with ``g_ot = g_so^-1 g_st``: ``[[R, p^ R], [0, R]]``."""
    R = np.empty((3, 3))
    p = np.empty(3)
    for i in range(3):
        for j in range(3):
            R[i, j] = g_so[0, i] * g_st[0, j] + g_so[1, i] * g_st[1, j] + g_so[2, i] * g_st[2, j]
        p[i] = 0.0
        for k in range(3):
            p[i] += g_so[k, i] * (g_st[k, 3] - g_so[k, 3])
    Ad = np.zeros((6, 6))
    for i in range(3):
        for j in range(3):
            Ad[i, j] = R[i, j]
            Ad[3 + i, 3 + j] = R[i, j]
    for j in range(3):  # p^ R
        Ad[0, 3 + j] = -p[2] * R[1, j] + p[1] * R[2, j]
        Ad[1, 3 + j] = p[2] * R[0, j] - p[0] * R[2, j]
        Ad[2, 3 + j] = -p[1] * R[0, j] + p[0] * R[1, j]
    return Ad


@njit(cache=True)
def _bracket(x: Array, y: Array) -> Array:
    """``ad(x) y = [w x u + v x z; w x z]`` for twists ``x = [v; w]``, ``y = [u; z]``."""
    out = np.empty(6)
    v0, v1, v2, w0, w1, w2 = x[0], x[1], x[2], x[3], x[4], x[5]
    u0, u1, u2, z0, z1, z2 = y[0], y[1], y[2], y[3], y[4], y[5]
    out[0] = w1 * u2 - w2 * u1 + v1 * z2 - v2 * z1
    out[1] = w2 * u0 - w0 * u2 + v2 * z0 - v0 * z2
    out[2] = w0 * u1 - w1 * u0 + v0 * z1 - v1 * z0
    out[3] = w1 * z2 - w2 * z1
    out[4] = w2 * z0 - w0 * z2
    out[5] = w0 * z1 - w1 * z0
    return out


@njit(cache=True)
def _dough_bias(M_o: Array, I_dot: Array, mg: float, g_so: Array, V_so: Array) -> Array:
    """``phi_o = [w x m v + m gamma R^T e3; dI/dt w + w x I w]`` (Satici eq. (9))."""
    phi = np.empty(6)
    m = M_o[0, 0]
    v0, v1, v2, w0, w1, w2 = V_so[0], V_so[1], V_so[2], V_so[3], V_so[4], V_so[5]
    phi[0] = m * (w1 * v2 - w2 * v1) + mg * g_so[2, 0]
    phi[1] = m * (w2 * v0 - w0 * v2) + mg * g_so[2, 1]
    phi[2] = m * (w0 * v1 - w1 * v0) + mg * g_so[2, 2]
    Iw = np.empty(3)
    for i in range(3):
        Iw[i] = M_o[3 + i, 3] * w0 + M_o[3 + i, 4] * w1 + M_o[3 + i, 5] * w2
    phi[3] = w1 * Iw[2] - w2 * Iw[1]
    phi[4] = w2 * Iw[0] - w0 * Iw[2]
    phi[5] = w0 * Iw[1] - w1 * Iw[0]
    for i in range(3):
        phi[3 + i] += I_dot[i, 0] * w0 + I_dot[i, 1] * w1 + I_dot[i, 2] * w2
    return phi


@njit(cache=True)
def system_terms(
    D_sel: Array, M_o: Array, I_dot: Array, mg: float, M_r: Array, C: Array, N: Array,
    J: Array, Jdot: Array, g_st: Array, g_so: Array, V_so: Array, qdot: Array,
) -> tuple[Array, Array, Array, Array, Array]:  # fmt: skip
    """``(M, Phi, A, chi, phi_o)`` of Satici eq. (11) on the independent rows (module
    docstring); ``mg`` the dough's weight ``m gamma`` [N], ``I_dot`` its ``dI/dt``."""
    n = qdot.shape[0]
    phi_o = _dough_bias(M_o, I_dot, mg, g_so, V_so)
    M = np.zeros((6 + n, 6 + n))
    Phi = np.empty(6 + n)
    for i in range(6):
        Phi[i] = phi_o[i]
        for j in range(6):
            M[i, j] = M_o[i, j]
    for i in range(n):
        acc = N[i]
        for j in range(n):
            M[6 + i, 6 + j] = M_r[i, j]
            acc += C[i, j] * qdot[j]
        Phi[6 + i] = acc
    Ad = _relative_adjoint(g_so, g_st)
    AdJ = np.zeros((6, n))  # Ad_{g_ot} J
    V_t = np.zeros(6)  # Ad_{g_ot} J qdot
    a_t = np.zeros(6)  # Ad_{g_ot} Jdot qdot
    Jq = np.zeros(6)
    Jdq = np.zeros(6)
    for i in range(6):
        for j in range(n):
            Jq[i] += J[i, j] * qdot[j]
            Jdq[i] += Jdot[i, j] * qdot[j]
    for i in range(6):
        for k in range(6):
            for j in range(n):
                AdJ[i, j] += Ad[i, k] * J[k, j]
            V_t[i] += Ad[i, k] * Jq[k]
            a_t[i] += Ad[i, k] * Jdq[k]
    b = _bracket(V_so, V_t)
    A = np.zeros((6, 6 + n))
    chi = np.zeros(6)
    for r in range(6):
        for k in range(6):
            A[r, k] = D_sel[r, k]
            chi[r] += D_sel[r, k] * (b[k] - a_t[k])
        for j in range(n):
            s = 0.0
            for k in range(6):
                s += D_sel[r, k] * AdJ[k, j]
            A[r, 6 + j] = -s
    return M, Phi, A, chi, phi_o


@njit(cache=True)
def kkt_solve(M: Array, A: Array, Phi: Array, chi: Array, tau: Array) -> tuple[Array, bool]:
    """``([Vdot; Lambda], True)`` of ``[[M, -A^T], [-A, 0]] x = [[0; tau] - Phi; chi]``
    (Satici eq. (11)) by Gaussian elimination with partial pivoting; ``(NaN, False)`` when a
    pivot is exactly zero (where LAPACK's ``gesv`` reports a singular matrix)."""
    nv = M.shape[0]
    m = A.shape[0]
    size = nv + m
    K = np.zeros((size, size))
    x = np.empty((size, 1))
    for i in range(nv):
        for j in range(nv):
            K[i, j] = M[i, j]
        x[i, 0] = -Phi[i] + (tau[i - 6] if i >= 6 else 0.0)
    for r in range(m):
        for j in range(nv):
            K[nv + r, j] = -A[r, j]
            K[j, nv + r] = -A[r, j]
        x[nv + r, 0] = chi[r]
    if not solve_in_place(K, x):
        return np.full(size, np.nan), False
    return x[:, 0].copy(), True
