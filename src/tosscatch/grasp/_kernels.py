r"""Compiled algebra of the grasp DAE (numba, ``cache=True``; :mod:`tosscatch.grasp.dynamics`).

The integrator evaluates Satici eq. (11) four times per RKMK4 step; in NumPy each
evaluation is some forty small-array calls whose dispatch costs far more than the
arithmetic. These kernels do the same algebra in explicit loops (loops rather than array
expressions: they compile faster):

- :func:`system_terms`: the dough's ``M_o`` and ``phi_o`` (Satici eq. (9)), ``M``, ``Phi``,
  the independent rows ``A = D_sel [I6, -Ad_{g_ot} J]`` and
  ``chi = D_sel ([V_so, Ad_{g_ot} J qdot] - Ad_{g_ot} Jdot qdot)`` (derivation in
  :mod:`tosscatch.grasp.contacts`; :func:`system_terms_bias`: the same from the arm's
  bias ``C qdot + N``);
- :func:`kkt_solve`: ``[[M, -A^T], [-A, 0]] [Vdot; Lambda] = [T - Phi; chi]`` by Gaussian
  elimination with partial pivoting (what LAPACK's ``gesv`` does; the matrix is 19 x 19;
  :func:`kkt_factor` and :func:`kkt_solve_factored`: the factors kept, for several torques);
- :func:`attached_terms`, :func:`attached_rates`: the same solution with the constraint
  eliminated (the object block ``A_o = D_sel`` is invertible), from the ``n`` x ``n``
  reduced mass matrix ``M_r + (Ad J)^T M_o Ad J`` by Cholesky: the integrator's stages;
- :func:`rkmk4_step`: a whole RKMK4 step of :meth:`~tosscatch.grasp.GraspedSystem.step`,
  its four stages' arm terms by the compiled chain (:mod:`tosscatch.robots.chain`; the later
  three by :func:`~tosscatch.robots.chain.dynamics_bias_into`, into :func:`arm_slots`),
  each stage's rates (:func:`stage_rates`), the SE(3) exponential and ``dexp^-1`` on the
  dough's pose, and the projection with the arm's terms at the new state
  (:func:`rkmk4_step_from`: the stages from a first one already solved);
- :func:`constraint_residuals`: :meth:`~tosscatch.grasp.GraspedSystem.residuals` (the
  velocity residual on all 4k rows and the norm of the pose error's logarithm), for the
  compiled tracking loop's log.

The tests compare the system terms with the NumPy formulas of :mod:`tosscatch.grasp.contacts`,
the solves (factored, eliminated) with ``numpy.linalg.solve`` of the KKT matrix, the step
with the NumPy step on Pinocchio's terms, the residuals with
:meth:`~tosscatch.grasp.GraspedSystem.residuals` (Pinocchio's ``log6``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from tosscatch._gauss import (
    Pivots,
    cholesky_in_place,
    cholesky_solve_in_place,
    lu_factor_in_place,
    lu_solve_in_place,
)
from tosscatch._validate import Array
from tosscatch.robots.chain import dynamics_bias_into, dynamics_terms_unchecked

__all__ = [
    "arm_at", "arm_slots", "attached_rates", "attached_terms", "constraint_residuals",
    "euler_pose", "kkt_factor", "kkt_solve", "kkt_solve_factored", "project", "rkmk4_step",
    "rkmk4_step_from", "stage_rates", "system_terms", "system_terms_bias",
]  # fmt: skip


@njit(cache=True)
def _inverse_times(g_a: Array, g_b: Array) -> Array:
    """``g_a^-1 g_b`` (4, 4) of two rigid transforms: ``[R_a^T R_b, R_a^T (p_b - p_a)]``."""
    out = np.zeros((4, 4))
    for i in range(3):
        for j in range(3):
            out[i, j] = g_a[0, i] * g_b[0, j] + g_a[1, i] * g_b[1, j] + g_a[2, i] * g_b[2, j]
        s = 0.0
        for k in range(3):
            s += g_a[k, i] * (g_b[k, 3] - g_a[k, 3])
        out[i, 3] = s
    out[3, 3] = 1.0
    return out


@njit(cache=True)
def _relative_adjoint(g_so: Array, g_st: Array) -> Array:
    """``Ad_{g_ot}`` (6, 6) with ``g_ot = g_so^-1 g_st``: ``[[R, p^ R], [0, R]]``."""
    g_ot = _inverse_times(g_so, g_st)
    R = g_ot[:3, :3]
    p = g_ot[:3, 3]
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
    bias = _bias_of(C, N, qdot)
    return system_terms_bias(D_sel, M_o, I_dot, mg, M_r, bias, J, Jdot, g_st, g_so, V_so, qdot)


@njit(cache=True)
def _hand_in_dough(
    g_so: Array, g_st: Array, J: Array, Jdot: Array, V_so: Array, qdot: Array
) -> tuple[Array, Array]:
    """``(Ad_{g_ot} J, a_t - [V_so, V_t])``: the dough's body twist per joint rate of the
    attached hand, and its body acceleration at ``qddot = 0`` (``V_t = Ad_{g_ot} J qdot``,
    ``a_t = Ad_{g_ot} Jdot qdot``; derivation in :mod:`tosscatch.grasp.contacts`)."""
    n = qdot.shape[0]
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
    for i in range(6):
        a_t[i] -= b[i]
    return AdJ, a_t


@njit(cache=True)
def attached_terms(
    M_o: Array, I_dot: Array, mg: float, M_r: Array, bias: Array, J: Array, Jdot: Array,
    g_st: Array, g_so: Array, V_so: Array, qdot: Array, H: Array, r0: Array,
) -> tuple[Array, Array, Array, bool]:  # fmt: skip
    """Satici eq. (11) with the constraint eliminated: ``H`` (n, n) the Cholesky factor of
    ``M_r + (Ad J)^T M_o Ad J`` and ``r0`` (n,) = ``bias + (Ad J)^T (M_o acc0 + phi_o)``,
    so that ``qddot = H^-1 (tau - r0)`` and ``Vdot_so = Ad J qddot + acc0``; returns
    ``(Ad J, acc0, phi_o, True)`` (``False``: ``H`` not positive definite).

    The independent rows' object block ``A_o = D_sel`` is invertible, so ``A Vdot + chi = 0``
    gives ``Vdot_so = Ad J qddot + acc0`` (:func:`_hand_in_dough`; ``D_sel^-1 chi = -acc0``),
    the object's rows ``F_o = D_sel^T Lambda = M_o Vdot_so + phi_o`` and the arm's
    ``M_r qddot + bias = tau + A_r^T Lambda = tau - (Ad J)^T F_o``: the KKT solution, from
    the arm's ``n`` unknowns instead of ``12 + n``."""
    n = qdot.shape[0]
    phi_o = _dough_bias(M_o, I_dot, mg, g_so, V_so)
    AdJ, acc0 = _hand_in_dough(g_so, g_st, J, Jdot, V_so, qdot)
    W = np.empty((6, n))  # M_o Ad J
    w = np.empty(6)  # M_o acc0 + phi_o
    for i in range(6):
        s = phi_o[i]
        for k in range(6):
            s += M_o[i, k] * acc0[k]
        w[i] = s
        for j in range(n):
            s = 0.0
            for k in range(6):
                s += M_o[i, k] * AdJ[k, j]
            W[i, j] = s
    for i in range(n):
        s = bias[i]
        for k in range(6):
            s += AdJ[k, i] * w[k]
        r0[i] = s
        for j in range(i + 1):
            s = M_r[i, j]
            for k in range(6):
                s += AdJ[k, i] * W[k, j]
            H[i, j] = s
            H[j, i] = s
    return AdJ, acc0, phi_o, cholesky_in_place(H)


@njit(cache=True)
def attached_rates(
    H: Array, r0: Array, AdJ: Array, acc0: Array, tau: Array, qddot: Array, Vdot: Array
) -> None:
    """``qddot`` (n,) and ``Vdot_so`` (6,) under ``tau`` from :func:`attached_terms`."""
    n = tau.shape[0]
    for i in range(n):
        qddot[i] = tau[i] - r0[i]
    cholesky_solve_in_place(H, qddot)
    for i in range(6):
        s = acc0[i]
        for j in range(n):
            s += AdJ[i, j] * qddot[j]
        Vdot[i] = s


@njit(cache=True)
def system_terms_bias(
    D_sel: Array, M_o: Array, I_dot: Array, mg: float, M_r: Array, bias: Array, J: Array,
    Jdot: Array, g_st: Array, g_so: Array, V_so: Array, qdot: Array,
) -> tuple[Array, Array, Array, Array, Array]:  # fmt: skip
    """:func:`system_terms` from the arm's bias ``C qdot + N`` (n,) instead of ``C`` and ``N``
    (:func:`tosscatch.robots.chain.dynamics_bias_into` computes it without ``C``)."""
    n = qdot.shape[0]
    phi_o = _dough_bias(M_o, I_dot, mg, g_so, V_so)
    M = np.zeros((6 + n, 6 + n))
    Phi = np.empty(6 + n)
    for i in range(6):
        Phi[i] = phi_o[i]
        for j in range(6):
            M[i, j] = M_o[i, j]
    for i in range(n):
        for j in range(n):
            M[6 + i, 6 + j] = M_r[i, j]
        Phi[6 + i] = bias[i]
    AdJ, acc0 = _hand_in_dough(g_so, g_st, J, Jdot, V_so, qdot)
    A = np.zeros((6, 6 + n))
    chi = np.zeros(6)
    for r in range(6):
        for k in range(6):
            A[r, k] = D_sel[r, k]
            chi[r] += D_sel[r, k] * -acc0[k]  # chi = D_sel (b - a_t)
        for j in range(n):
            s = 0.0
            for k in range(6):
                s += D_sel[r, k] * AdJ[k, j]
            A[r, 6 + j] = -s
    return M, Phi, A, chi, phi_o


@njit(cache=True)
def kkt_factor(M: Array, A: Array, K: Array, piv: Pivots) -> bool:
    """``K`` (nv + m, nv + m) the LU factors of ``[[M, -A^T], [-A, 0]]`` (Satici eq. (11)),
    ``piv`` its pivots (:func:`tosscatch._gauss.lu_factor_in_place`); ``False`` when a pivot
    is exactly zero (where LAPACK's ``gesv`` reports a singular matrix)."""
    nv = M.shape[0]
    m = A.shape[0]
    for i in range(nv):
        for j in range(nv):
            K[i, j] = M[i, j]
    for r in range(m):
        for j in range(nv):
            K[nv + r, j] = -A[r, j]
            K[j, nv + r] = -A[r, j]
        for c in range(m):
            K[nv + r, nv + c] = 0.0
    return lu_factor_in_place(K, piv)


@njit(cache=True)
def kkt_solve_factored(K: Array, piv: Pivots, Phi: Array, chi: Array, tau: Array, x: Array) -> None:
    """``x`` (nv + m, 1) = ``[Vdot; Lambda]`` under ``tau`` from :func:`kkt_factor`'s ``K``,
    ``piv``: the right side ``[[0; tau] - Phi; chi]``, then the two triangular solves."""
    nv = Phi.shape[0]
    for i in range(nv):
        x[i, 0] = -Phi[i] + (tau[i - 6] if i >= 6 else 0.0)
    for r in range(chi.shape[0]):
        x[nv + r, 0] = chi[r]
    lu_solve_in_place(K, piv, x)


@njit(cache=True)
def kkt_solve(M: Array, A: Array, Phi: Array, chi: Array, tau: Array) -> tuple[Array, bool]:
    """``([Vdot; Lambda], True)`` of ``[[M, -A^T], [-A, 0]] x = [[0; tau] - Phi; chi]``
    (Satici eq. (11)) by Gaussian elimination with partial pivoting; ``(NaN, False)`` when a
    pivot is exactly zero (where LAPACK's ``gesv`` reports a singular matrix)."""
    size = M.shape[0] + A.shape[0]
    K = np.empty((size, size))
    piv = np.empty(size, dtype=np.int64)
    if not kkt_factor(M, A, K, piv):
        return np.full(size, np.nan), False
    x = np.empty((size, 1))
    kkt_solve_factored(K, piv, Phi, chi, tau, x)
    return x[:, 0].copy(), True


@njit(cache=True)
def _exp_se3(xi: Array) -> Array:
    """``exp(xi^)`` (4, 4) for a twist ``xi = [v; w]``: ``R = 1 + a w^ + b w^2``,
    ``p = (1 + b w^ + c w^2) v`` with ``a = sin t / t``, ``b = (1 - cos t) / t^2``,
    ``c = (t - sin t) / t^3``, ``t = |w|`` (Murray, Li and Sastry eq. (2.36)); below
    ``t = 1e-2`` their Taylor series to ``t^4`` (the next terms are below 3e-16)."""
    w0, w1, w2 = xi[3], xi[4], xi[5]
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    if t2 < 1e-4:
        a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0
        b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
        c = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0
    else:
        t = np.sqrt(t2)
        s = np.sin(t)
        half = np.sin(0.5 * t)
        a = s / t
        b = 2.0 * half * half / t2
        c = (t - s) / (t2 * t)
    W = np.zeros((3, 3))
    W[0, 1], W[0, 2], W[1, 2] = -w2, w1, -w0
    W[1, 0], W[2, 0], W[2, 1] = w2, -w1, w0
    g = np.eye(4)
    for i in range(3):
        for j in range(3):
            W2 = W[i, 0] * W[0, j] + W[i, 1] * W[1, j] + W[i, 2] * W[2, j]
            g[i, j] += a * W[i, j] + b * W2
            g[i, 3] += ((1.0 if i == j else 0.0) + b * W[i, j] + c * W2) * xi[j]
    return g


@njit(cache=True)
def _compose(g0: Array, g1: Array) -> Array:
    """``g0 g1`` of two rigid transforms (4, 4)."""
    out = np.zeros((4, 4))
    for i in range(3):
        for j in range(4):
            out[i, j] = g0[i, 0] * g1[0, j] + g0[i, 1] * g1[1, j] + g0[i, 2] * g1[2, j]
        out[i, 3] += g0[i, 3]
    out[3, 3] = 1.0
    return out


@njit(cache=True)
def euler_pose(g_so: Array, V_so: Array, h: float) -> Array:
    """``g_so exp(h V_so^)``: the pose of an explicit Euler step of ``h`` [s] (the tracking
    tick's look-ahead, :meth:`~tosscatch.grasp.GraspedSystem.predict_euler`)."""
    return _compose(g_so, _exp_se3(h * V_so))


@njit(cache=True)
def _dexpinv(xi: Array, V: Array) -> Array:
    """``V + [xi, V]/2 + [xi, [xi, V]]/12`` (:func:`tosscatch.grasp.dynamics._dexpinv`)."""
    b1 = _bracket(xi, V)
    b2 = _bracket(xi, b1)
    out = np.empty(6)
    for i in range(6):
        out[i] = V[i] + 0.5 * b1[i] + b2[i] / 12.0
    return out


@njit(cache=True)
def arm_slots(n: int, slots: int) -> tuple[Array, ...]:
    """Room for the arm's terms at ``slots`` states, ``(g_st (slots, 4, 4), J, Jdot (slots,
    6, n), M (slots, n, n), bias (slots, n))``, and the chain's scratch ``(T, SV, Y6, v6)``
    (:func:`~tosscatch.robots.chain.dynamics_bias_into`): allocated once by a loop of steps."""
    return (
        np.empty((slots, 4, 4)), np.empty((slots, 6, n)), np.empty((slots, 6, n)),
        np.empty((slots, n, n)), np.empty((slots, n)), np.empty((n, 4, 4)),
        np.empty((4, n, 6)), np.empty((3, 6, 6)), np.empty((4, 6)),
    )  # fmt: skip


@njit(cache=True)
def arm_at(
    pl: Array, ax: Array, rv: Array, ms: Array, cm: Array, it: Array, tl: Array, sp: int,
    gr: Array, q: Array, qdot: Array, work: tuple, k: int,
) -> None:  # fmt: skip
    """Slot ``k`` of :func:`arm_slots`' ``work`` = the arm's ``g_st, J, Jdot, M`` and bias
    ``C qdot + N`` at ``(q, qdot)``."""
    g, J, Jd, M, B, T, SV, Y6, v6 = work
    dynamics_bias_into(
        pl, ax, rv, ms, cm, it, tl, sp, gr, q, qdot, g[k], J[k], Jd[k], M[k], B[k], T, SV, Y6,
        v6,
    )  # fmt: skip


@njit(cache=True)
def _bias_of(C: Array, N: Array, qdot: Array) -> Array:
    """``C qdot + N`` (n,), each row summed from ``N_i`` on."""
    n = qdot.shape[0]
    bias = np.empty(n)
    for i in range(n):
        acc = N[i]
        for j in range(n):
            acc += C[i, j] * qdot[j]
        bias[i] = acc
    return bias


@njit(cache=True)
def stage_rates(
    g_st: Array, J: Array, Jdot: Array, M_r: Array, bias: Array, D_sel: Array, M_o: Array,
    I_dot: Array, mg: float, g_so: Array, y: Array, tau: Array, F: Array, H: Array, r0: Array,
) -> bool:  # fmt: skip
    """``F = [Vdot_so; qdot; qddot]`` at one integrator stage ``(g_so, y = [V_so; q; qdot])``
    from the arm's terms there (``bias = C qdot + N``): :func:`attached_terms` (``H``,
    ``r0`` its room) and :func:`attached_rates`; where ``H`` is not positive definite to
    rounding (a diverging state), :func:`kkt_solve` of the full system (``False``, ``F``
    NaN: its matrix is singular)."""
    n = (y.shape[0] - 6) // 2
    V_so, qdot = y[:6], y[6 + n :]
    AdJ, acc0, _, ok = attached_terms(
        M_o, I_dot, mg, M_r, bias, J, Jdot, g_st, g_so, V_so, qdot, H, r0
    )
    for i in range(n):
        F[6 + i] = qdot[i]
    if ok:
        attached_rates(H, r0, AdJ, acc0, tau, F[6 + n :], F[:6])
        return True
    M, Phi, A, chi, _ = system_terms_bias(
        D_sel, M_o, I_dot, mg, M_r, bias, J, Jdot, g_st, g_so, V_so, qdot
    )
    sol, regular = kkt_solve(M, A, Phi, chi, tau)
    for i in range(6):
        F[i] = sol[i]
    for i in range(n):
        F[6 + n + i] = sol[6 + i]
    return regular


@njit(cache=True)
def project(g_st: Array, J: Array, qdot: Array, g_to: Array, Ad_ot: Array) -> tuple[Array, Array]:
    """The dough onto the hand (:mod:`tosscatch.grasp.dynamics`): ``(g_st g_to, Ad_ot J
    qdot)``."""
    Jq = np.empty(6)
    for i in range(6):
        s = 0.0
        for j in range(qdot.shape[0]):
            s += J[i, j] * qdot[j]
        Jq[i] = s
    V = np.empty(6)
    for i in range(6):
        s = 0.0
        for k in range(6):
            s += Ad_ot[i, k] * Jq[k]
        V[i] = s
    return _compose(g_st, g_to), V


@njit(cache=True)
def rkmk4_step(
    pl: Array, ax: Array, rv: Array, ms: Array, cm: Array, it: Array, tl: Array, sp: int,
    gr: Array, D_sel: Array, M_o3: Array, I_dot3: Array, mg: float, g_to: Array,
    Ad_ot: Array, g_so: Array, V_so: Array, q: Array, qdot: Array, g_st0: Array, J0: Array,
    Jdot0: Array, M0: Array, C0: Array, N0: Array, tau: Array, h: float,
) -> tuple[int, Array, Array, Array, Array, Array, Array, Array, Array, Array, Array]:  # fmt: skip
    """One RKMK4 step of the grasp DAE (:meth:`GraspedSystem.step`), all four stages here.

    ``pl .. gr``: the arm's :meth:`~tosscatch.robots.chain.Chain.arrays`; ``M_o3`` (3, 6, 6)
    and ``I_dot3`` (3, 3, 3): the dough's ``M_o`` and ``dI/dt`` at ``t``, ``t + h/2`` and
    ``t + h``; ``Ad_ot`` = ``Ad_{g_to}^-1``; ``g_st0 .. N0``: the arm's terms at ``(q, qdot)``
    (the first stage's; the previous step left them in the caller's cache).

    Returns:
        ``(status, g_raw, y1, g_proj, V_proj, g_st, J, Jdot, M, C, N)``: status 0 (done),
        1 (a singular KKT matrix; the rest undefined) or 2 (not finite: ``g_raw`` NaN
        where ``xi`` is not finite, ``y1`` as integrated); the integrated pose ``g_raw`` and
        ``y1 = [V_so; q; qdot]``; the projection ``g_st g_to``, ``Ad_ot J qdot``; the arm's
        terms at the new ``(q, qdot)``.
    """
    n = q.shape[0]
    y0 = np.empty(6 + 2 * n)
    y0[:6] = V_so
    y0[6 : 6 + n] = q
    y0[6 + n :] = qdot
    F0 = np.empty(6 + 2 * n)
    b0 = _bias_of(C0, N0, qdot)
    H, r0 = np.empty((n, n)), np.empty(n)
    ok = stage_rates(
        g_st0, J0, Jdot0, M0, b0, D_sel, M_o3[0], I_dot3[0], mg, g_so, y0, tau, F0, H, r0
    )
    slot: int = np.int64(0)  # type: ignore[assignment]  # int64 as the tick's: one compilation
    st, g_raw, y1 = rkmk4_step_from(
        pl, ax, rv, ms, cm, it, tl, sp, gr, D_sel, M_o3, I_dot3, mg, g_so, y0, F0, ok, tau, h,
        arm_slots(n, 1), slot, H, r0,
    )  # fmt: skip
    e = np.empty((0, 0))
    if st != 0:
        return st, g_raw, y1, e, y0, e, e, e, e, e, y0
    g_st, J, Jdot, M_r, C, N = dynamics_terms_unchecked(
        pl, ax, rv, ms, cm, it, tl, sp, gr, y1[6 : 6 + n], y1[6 + n :]
    )
    g_proj, V_proj = project(g_st, J, y1[6 + n :], g_to, Ad_ot)
    return 0, g_raw, y1, g_proj, V_proj, g_st, J, Jdot, M_r, C, N


@njit(cache=True)
def rkmk4_step_from(
    pl: Array, ax: Array, rv: Array, ms: Array, cm: Array, it: Array, tl: Array, sp: int,
    gr: Array, D_sel: Array, M_o3: Array, I_dot3: Array, mg: float, g_so: Array, y0: Array,
    F0: Array, ok: bool, tau: Array, h: float, work: tuple, k: int, H: Array, r0: Array,
) -> tuple[int, Array, Array]:  # fmt: skip
    """:func:`rkmk4_step` before the projection, from ``y0 = [V_so; q; qdot]`` with the first
    stage's rates ``F0`` (``ok``: its KKT matrix was regular) already known (a tracking tick
    has solved that stage's KKT system for the fingers' wrench: the same matrix, torques and
    right side); the later stages' arm terms in slot ``k`` of :func:`arm_slots`' ``work``,
    their :func:`stage_rates` in ``H``, ``r0``.

    Returns:
        ``(status, g_raw, y1)`` as :func:`rkmk4_step`'s first three.
    """
    n = (y0.shape[0] - 6) // 2
    F = np.empty((4, 6 + 2 * n))
    F[0] = F0
    K = np.empty((4, 6))
    K[0] = y0[:6]
    G, Jw, Jdw, Mw, Bw = work[0], work[1], work[2], work[3], work[4]
    for s, (frac, i) in enumerate(((0.5, 1), (0.5, 1), (1.0, 2))):
        xi = frac * h * K[s]
        y = y0 + frac * h * F[s]
        g = _compose(g_so, _exp_se3(xi))
        arm_at(pl, ax, rv, ms, cm, it, tl, sp, gr, y[6 : 6 + n], y[6 + n :], work, k)
        ok &= stage_rates(
            G[k], Jw[k], Jdw[k], Mw[k], Bw[k], D_sel, M_o3[i], I_dot3[i], mg, g, y, tau,
            F[s + 1], H, r0,
        )  # fmt: skip
        K[s + 1] = _dexpinv(xi, y[:6])
    if not ok:
        return 1, np.empty((0, 0)), y0
    xi = h / 6.0 * (K[0] + 2.0 * K[1] + 2.0 * K[2] + K[3])
    y1 = y0 + h / 6.0 * (F[0] + 2.0 * F[1] + 2.0 * F[2] + F[3])
    g_raw = _compose(g_so, _exp_se3(xi)) if np.all(np.isfinite(xi)) else np.full((4, 4), np.nan)
    if not (np.all(np.isfinite(g_raw)) and np.all(np.isfinite(y1))):
        return 2, g_raw, y1
    return 0, g_raw, y1


@njit(cache=True)
def _log_norm(g: Array) -> float:
    """``|log(g)^vee|`` of a rigid transform ``g = [R, p]`` without the logarithm itself.

    With ``theta`` in [0, pi] the angle and ``u`` the axis of ``R``, the twist ``[v; w]``
    has ``w = theta u`` and ``p = V(w) v``; ``V`` is the identity along ``u`` and, on the
    plane normal to ``u``, ``sin(theta)/theta`` plus ``(1 - cos(theta))/theta`` times a
    quarter turn: it scales that plane by ``sin(theta/2) / (theta/2)``. So
    ``|v|^2 = |p|^2 + (s^2 - 1) |p_perp|^2`` with ``s = (theta/2) / sin(theta/2)`` in
    [1, pi/2], which needs only ``(u . p)^2``: from the skew part ``sin(theta) u`` below a
    quarter turn (where a small ``sin`` blurs ``u`` only as ``s^2 - 1 ~ theta^2 / 12``
    shrinks), from the symmetric part ``cos(theta) I + (1 - cos(theta)) u u^T`` above
    (``1 - cos >= 1`` there, and near ``pi`` where ``sin`` loses the axis);
    ``theta = atan2(|sin|, cos)`` is accurate at every angle.
    """
    R, p = g[:3, :3], g[:3, 3]
    a0 = 0.5 * (R[2, 1] - R[1, 2])
    a1 = 0.5 * (R[0, 2] - R[2, 0])
    a2 = 0.5 * (R[1, 0] - R[0, 1])
    sin_t = np.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    cos_t = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    theta = np.arctan2(sin_t, cos_t)
    pp = p[0] * p[0] + p[1] * p[1] + p[2] * p[2]
    if cos_t >= 0.0:  # (u . p)^2 from the skew part
        ap = a0 * p[0] + a1 * p[1] + a2 * p[2]
        axial = ap * ap / (sin_t * sin_t) if sin_t > 0.0 else 0.0
    else:  # (u . p)^2 = (p^T S p - cos |p|^2) / (1 - cos), S the symmetric part
        Sp = 0.0
        for i in range(3):
            for j in range(3):
                Sp += p[i] * 0.5 * (R[i, j] + R[j, i]) * p[j]
        axial = (Sp - cos_t * pp) / (1.0 - cos_t)
    half = 0.5 * theta
    if half < 1e-4:  # s^2 - 1 = half^2 / 3 + O(half^4) (the next term below 1e-17)
        s2m1 = half * half / 3.0
    else:
        s = half / np.sin(half)
        s2m1 = s * s - 1.0
    v2 = pp + s2m1 * max(pp - axial, 0.0)
    return float(np.sqrt(v2 + theta * theta))


@njit(cache=True)
def constraint_residuals(
    D: Array, g_to: Array, g_so: Array, g_st: Array, J: Array, V_so: Array, qdot: Array
) -> tuple[float, float]:
    """``(|A V| [m/s, rad/s], |log(g_to^-1 g_st^-1 g_so)| [m, rad])`` on all the grasp's
    rows ``D`` (4k, 6): :meth:`~tosscatch.grasp.GraspedSystem.residuals`, compiled, with
    ``A V = D (V_so - Ad_{g_ot} J qdot)`` (:func:`system_terms`' rows)."""
    n = qdot.shape[0]
    Ad = _relative_adjoint(g_so, g_st)
    Jq = np.zeros(6)
    for i in range(6):
        for j in range(n):
            Jq[i] += J[i, j] * qdot[j]
    rel = np.empty(6)  # V_so - Ad_{g_ot} J qdot
    for i in range(6):
        s = V_so[i]
        for k in range(6):
            s -= Ad[i, k] * Jq[k]
        rel[i] = s
    vel = 0.0
    for r in range(D.shape[0]):
        s = 0.0
        for k in range(6):
            s += D[r, k] * rel[k]
        vel += s * s
    return float(np.sqrt(vel)), _log_norm(_inverse_times(g_to, _inverse_times(g_st, g_so)))
