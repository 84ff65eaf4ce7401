r"""Compiled algebra of the toss law (numba, ``cache=True``; :mod:`tosscatch.control.toss`).

The law runs at every control tick of the toss and the absorb; in NumPy its eq. (15)-(16)
algebra is five LAPACK calls (three solves, an inverse, a least-squares solve) and a dozen
small products, whose dispatch costs far more than the arithmetic on these 6 x 13 matrices.
:func:`toss_torques` does the same algebra in explicit loops:

- ``F_o = M_o (Vdot_d - K_d (V_so - V_d)) + phi_o`` (Satici eq. (15));
- ``Lambda`` from ``A_o^T Lambda = F_o``, ``A M^-1 Phi`` and ``A M^-1 A^T Lambda`` by Gaussian
  elimination with partial pivoting (what LAPACK's ``gesv`` does) on ``M = diag(M_o, M_r)``
  block by block, ``M_r`` factored once for these and ``G``;
- ``G = A_r M_r^-1`` (``G^T = M_r^-1 A_r^T``, ``M_r`` symmetric) and the torque closest to
  ``tau_ref`` with ``G tau = rhs``: ``tau_ref`` plus the minimum-norm solution of
  ``G x = rhs - G tau_ref``, from the Householder QR of ``G^T = Q R``: ``x = Q R^-T r``
  (the same solution as ``numpy.linalg.lstsq`` for a ``G`` of full row rank).

A singular pivot or a ``G`` whose QR has a diagonal entry at or below ``lstsq``'s cutoff
(machine epsilon times ``max(6, n)`` times the largest) is reported, and the caller falls back
to the LAPACK path, which handles a rank-deficient ``G`` as ``lstsq`` does. The tests compare
the kernel with ``numpy.linalg.solve`` / ``inv`` / ``lstsq``.

:func:`tracking_tick` is a whole 1 kHz tick of the tracking loop
(:func:`tosscatch.planning.toss.track_motion`) around :func:`toss_torques`, on the grasp's
kernels (:mod:`tosscatch.grasp.dynamics` names them), so that a tick does not return to
Python (:func:`tick_from`: the same from the arm's terms at the state, already computed).
The state's accelerations come from the grasp DAE with its constraint eliminated
(:func:`~tosscatch.grasp.dynamics.attached_terms`), factored once for the look-ahead under
the previous torques and, under the new ones, the fingers' wrench and the first RKMK4 stage
(the same matrix, torques and right side); the look-ahead's and the stages' arm terms take
the bias ``C qdot + N`` by RNEA instead of ``C`` (:func:`~tosscatch.robots.chain.
dynamics_bias_into`). :func:`track_ticks` runs a motion's ticks through it in one call, the
arm's terms in slots allocated once (:func:`tick_workspace`; each tick's end its
successor's start), the log and the constraint residual
(:func:`~tosscatch.grasp.dynamics.constraint_residuals`) written into the caller's arrays,
so that a motion does not return to Python until a tick it cannot do. The tests compare
both tick by tick with the NumPy loop, and the loop with the per-tick call to the bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tosscatch._gauss import solve_in_place
from tosscatch._validate import Array
from tosscatch.grasp.dynamics import (
    arm_at,
    arm_slots,
    attached_rates,
    attached_terms,
    constraint_residuals,
    euler_pose,
    project,
    rkmk4_step_from,
    stage_rates,
    system_terms_bias,
)
from tosscatch.robots.chain import dynamics_terms_unchecked

__all__ = [
    "TICKS_DONE",
    "TICK_DECLINED",
    "TICK_NOT_FINITE",
    "tick_from",
    "tick_workspace",
    "toss_torques",
    "track_ticks",
    "tracking_tick",
]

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
    for r in range(6):
        for j in range(6):
            A_o_t[j, r] = A[r, j]
    Lam, ok_o = _solve(A_o_t, F_o)
    # M^-1 [Phi, A^T Lambda] block by block (M = diag(M_o, M_r): partial pivoting on M does
    # the same operations on each block), M_r's rows beside A_r^T: one factorisation of M_r
    Mi = np.empty((nv, 2))  # [Phi, A^T Lambda], then M^-1 of it
    Mi_r = np.empty((n, 2 + 6))  # its arm rows, then A_r^T; then M_r^-1 of them
    for i in range(nv):
        s = 0.0
        for r in range(6):
            s += A[r, i] * Lam[r, 0]
        if i < 6:
            Mi[i, 0], Mi[i, 1] = Phi[i], s
        else:
            Mi_r[i - 6, 0], Mi_r[i - 6, 1] = Phi[i], s
    for j in range(n):
        for r in range(6):
            Mi_r[j, 2 + r] = A[r, 6 + j]  # A_r^T
    ok_m = solve_in_place(M[:6, :6].copy(), Mi[:6])
    ok_r = solve_in_place(M_r.copy(), Mi_r)
    for j in range(n):
        Mi[6 + j, 0], Mi[6 + j, 1] = Mi_r[j, 0], Mi_r[j, 1]
    Gt = Mi_r[:, 2:]  # G^T = M_r^-1 A_r^T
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


@njit(cache=True)
def tick_workspace(n: int) -> tuple[tuple, tuple]:
    """What :func:`tick_from` writes into, allocated once per run of ticks: the arm's terms
    at three states (:func:`~tosscatch.grasp.dynamics.arm_slots`: the tick's state, the
    look-ahead and stages, the step's end) and the room of the eliminated system
    (:func:`~tosscatch.grasp.dynamics.attached_terms`: the state's factor, kept for its two
    solves, then the stages')."""
    return arm_slots(n, 3), (np.empty((n, n)), np.empty(n))


@njit(cache=True)
def tracking_tick(
    pl: Array, ax: Array, rv: Array, ms: Array, cm: Array, it: Array, tl: Array, sp: int,
    gr: Array, D_sel: Array, M_o2: Array, I_dot2: Array, M_o_steps: Array, I_dot_steps: Array,
    mg: float, g_to: Array, Ad_ot: Array, g_so: Array, V_so: Array, q: Array, qdot: Array,
    tau_prev: Array, ref: Array, K_d: Array, kp: float, kv: float, dt: float,
) -> tuple[int, Array, Array, Array, Array, Array, Array]:  # fmt: skip
    """One control tick of :func:`tosscatch.planning.toss.track_motion` in one call: the
    arm's terms at the state, then :func:`tick_from`.

    Returns:
        ``(status, tau, F_o, g_so, V_so, q, qdot)`` at the end of the tick (:func:`tick_from`).
    """
    work = tick_workspace(q.shape[0])
    c: int = np.int64(0)  # type: ignore[assignment]  # typed as track_ticks' slot (a literal
    # would compile another tick_from)
    arm_at(pl, ax, rv, ms, cm, it, tl, sp, gr, q, qdot, work[0], c)
    st, _, tau, F_o, g, V, qq, qd = tick_from(
        pl, ax, rv, ms, cm, it, tl, sp, gr, D_sel, M_o2, I_dot2, M_o_steps, I_dot_steps, mg,
        g_to, Ad_ot, g_so, V_so, q, qdot, tau_prev, ref, K_d, kp, kv, dt, work, c,
    )  # fmt: skip
    return st, tau, F_o, g, V, qq, qd


@njit(cache=True)
def _law_at_lookahead(
    pl: Array, ax: Array, rv: Array, ms: Array, cm: Array, it: Array, tl: Array, sp: int,
    gr: Array, D_sel: Array, M_o: Array, I_dot: Array, mg: float, g_so: Array, V_so: Array,
    q: Array, qdot: Array, rates: Array, ref: Array, K_d: Array, kp: float, kv: float,
    h: float, arms: tuple, k: int,
) -> tuple[Array, bool]:  # fmt: skip
    """The toss law at the Euler look-ahead ``h`` [s] from the state with rates ``rates``
    (``[Vdot_so; qddot]``), the look-ahead's arm terms in slot ``k`` of ``arms``: the
    null-space reference ``tau_p + M_r (kp (q_p - q) + kv (qdot_p - qdot))`` there and
    :func:`toss_torques`; ``(tau, ok)``."""
    n = q.shape[0]
    g_m = euler_pose(g_so, V_so, h)  # predict_euler: g exp(h V), V + h Vdot, q + h qdot, ..
    V_m = V_so + h * rates[:6]
    q_m = q + h * qdot
    qd_m = qdot + h * rates[6 : 6 + n]
    arm_at(pl, ax, rv, ms, cm, it, tl, sp, gr, q_m, qd_m, arms, k)
    G, J, Jd, Mr, B = arms[0][k], arms[1][k], arms[2][k], arms[3][k], arms[4][k]
    Mm, Phim, Am, chim, phi_m = system_terms_bias(
        D_sel, M_o, I_dot, mg, Mr, B, J, Jd, G, g_m, V_m, qd_m
    )
    corr = kp * (ref[12 + n : 12 + 2 * n] - q_m) + kv * (ref[12 + 2 * n : 12 + 3 * n] - qd_m)
    tau_ref = np.empty(n)  # tau_p + M_r corr
    for i in range(n):
        s = ref[12 + i]
        for j in range(n):
            s += Mr[i, j] * corr[j]
        tau_ref[i] = s
    tau, _, _, _, ok = toss_torques(
        K_d, M_o, phi_m, V_m, ref[:6], ref[6:12], Mm, Phim, Am, chim, Mr, tau_ref
    )
    return tau, ok


@njit(cache=True)
def tick_from(
    pl: Array, ax: Array, rv: Array, ms: Array, cm: Array, it: Array, tl: Array, sp: int,
    gr: Array, D_sel: Array, M_o2: Array, I_dot2: Array, M_o_steps: Array, I_dot_steps: Array,
    mg: float, g_to: Array, Ad_ot: Array, g_so: Array, V_so: Array, q: Array, qdot: Array,
    tau_prev: Array, ref: Array, K_d: Array, kp: float, kv: float, dt: float, work: tuple,
    c: int,
) -> tuple[int, int, Array, Array, Array, Array, Array, Array]:  # fmt: skip
    """One control tick of :func:`tosscatch.planning.toss.track_motion` from the arm's terms
    at the state, slot ``c`` of :func:`tick_workspace`'s ``work``.

    The grasp DAE at the state with its constraint eliminated
    (:func:`~tosscatch.grasp.dynamics.attached_terms`: the reduced mass matrix factored once
    for its two solves, the Euler look-ahead ``h = dt/2`` under ``tau_prev`` and, under the
    new torques, the first RKMK4 stage and the fingers' wrench ``D_sel^T Lambda = M_o
    Vdot_so + phi_o``); :func:`_law_at_lookahead`;
    the ``S`` projected RKMK4 substeps (``M_o_steps`` (S, 3, 6, 6) and ``I_dot_steps`` (S, 3,
    3, 3) their stage inertias; ``M_o2``, ``I_dot2``: the dough's at the state and the
    look-ahead). ``ref`` = ``[V_so; Vdot_so; tau; q; qdot]`` of the plan at the tick's
    midpoint. The other two slots take the look-ahead's and stages' terms and the step's end.

    Returns:
        ``(status, slot, tau, F_o, g_so, V_so, q, qdot)`` at the end of the tick, the arm's
        terms there in ``slot``: status 0 (done), 1 (a reduced mass matrix not positive
        definite or a rank-deficient law: the caller redoes the tick by the NumPy path) or 2
        (a substep not finite); the rest undefined unless 0.
    """
    n = q.shape[0]
    arms, (H, r0) = work
    G, J, Jd, Mr, B = arms[0], arms[1], arms[2], arms[3], arms[4]
    M_o = M_o2[0]
    AdJ, acc0, phi_o, regular = attached_terms(
        M_o, I_dot2[0], mg, Mr[c], B[c], J[c], Jd[c], G[c], g_so, V_so, qdot, H, r0
    )
    e = np.empty(0)
    if not regular:
        return 1, c, e, e, g_so, V_so, q, qdot
    rates = np.empty(6 + n)  # [Vdot_so; qddot] at the state, under tau_prev
    attached_rates(H, r0, AdJ, acc0, tau_prev, rates[6:], rates[:6])
    scratch, end = (c + 1) % 3, (c + 2) % 3
    tau, ok = _law_at_lookahead(
        pl, ax, rv, ms, cm, it, tl, sp, gr, D_sel, M_o2[1], I_dot2[1], mg, g_so, V_so, q,
        qdot, rates, ref, K_d, kp, kv, 0.5 * dt, arms, scratch,
    )  # fmt: skip
    if not ok:
        return 1, c, e, e, g_so, V_so, q, qdot
    # under tau: the first substep's first stage (the state, its terms, tau), and the
    # fingers' wrench F_o = D_sel^T Lambda = M_o Vdot_so + phi_o
    first = np.empty(6 + 2 * n)
    attached_rates(H, r0, AdJ, acc0, tau, first[6 + n :], first[:6])
    first[6 : 6 + n] = qdot
    F_o = np.empty(6)
    for i in range(6):
        s = phi_o[i]
        for k in range(6):
            s += M_o[i, k] * first[k]
        F_o[i] = s
    g, V, qq, qd = g_so, V_so, q, qdot
    h_s = dt / M_o_steps.shape[0]
    y0 = np.empty(6 + 2 * n)
    for s in range(M_o_steps.shape[0]):
        y0[:6] = V
        y0[6 : 6 + n] = qq
        y0[6 + n :] = qd
        ok = True
        if s > 0:  # rkmk4_step's first stage (one call site of the step: it compiles once)
            ok = stage_rates(
                G[c], J[c], Jd[c], Mr[c], B[c], D_sel, M_o_steps[s, 0], I_dot_steps[s, 0], mg,
                g, y0, tau, first, H, r0,
            )  # fmt: skip
        st, g_raw, y1 = rkmk4_step_from(
            pl, ax, rv, ms, cm, it, tl, sp, gr, D_sel, M_o_steps[s], I_dot_steps[s], mg, g, y0,
            first, ok, tau, h_s, arms, scratch, H, r0,
        )  # fmt: skip
        if st != 0:
            return st, c, tau, F_o, g_raw, y1[:6].copy(), q, qdot
        qq, qd = y1[6 : 6 + n].copy(), y1[6 + n :].copy()
        arm_at(pl, ax, rv, ms, cm, it, tl, sp, gr, qq, qd, arms, end)
        g, V = project(G[end], J[end], qd, g_to, Ad_ot)
        c, scratch, end = end, c, scratch  # the end's terms are the next substep's start
    return 0, c, tau, F_o, g, V, qq, qd


#: :func:`track_ticks`' statuses: every tick before the motion's last done; the tick at the
#: returned index declined (the caller does it by the NumPy path); the state there not finite.
TICKS_DONE, TICK_DECLINED, TICK_NOT_FINITE = 0, 1, 3


@njit(cache=True)
def track_ticks(
    pl: Array, ax: Array, rv: Array, ms: Array, cm: Array, it: Array, tl: Array, sp: int,
    gr: Array, D_sel: Array, D_all: Array, M_o2: Array, I_dot2: Array, M_o_steps: Array,
    I_dot_steps: Array, mg: float, g_to: Array, Ad_ot: Array, g_so: Array, V_so: Array,
    q: Array, qdot: Array, tau_prev: Array, refs: Array, K_d: Array, kp: float, kv: float,
    dt: float, start: int, residuals: bool, log_q: Array, log_qdot: Array, log_V: Array,
    log_g_so: Array, log_g_st: Array, log_tau: Array, log_F: Array, log_res: Array,
) -> tuple[int, int, Array, Array, Array, Array, Array, Array, Array, Array, Array, Array, Array]:  # fmt: skip  # noqa: E501
    """The ticks ``start, start + 1, ...`` of :func:`tosscatch.planning.toss.track_motion`
    in one call: :func:`tick_from` on each (its workspace allocated once here, each tick's
    end terms the next one's start), its row of the log written in place.

    ``refs`` (N, 6 + 6 + 3n): the plan's ``[V_so; Vdot_so; tau; q; qdot]`` at every tick's
    midpoint; ``M_o2 .. I_dot_steps``: :func:`tick_from`'s dough inertias for every tick
    (leading axis N - 1) or for all ticks (a rigid dough's, leading axis 1); ``D_all`` (4k,
    6): all the grasp's rows, for the residual ``max(|A V|, pose error)`` of a tick's state
    (:func:`~tosscatch.grasp.dynamics.constraint_residuals`, logged when ``residuals``).
    Row ``i`` of ``log_q, log_qdot, log_V, log_g_so`` holds tick ``i``'s state, of
    ``log_g_st`` its tool pose, of ``log_tau``, ``log_F`` the torques and the fingers' wrench
    applied over it.

    Returns:
        ``(stop, status, g_so, V_so, q, qdot, tau, g_st, J, Jdot, M, C, N)``: ``stop`` the
        first tick not done (rows ``start .. stop - 1`` written), the state there and its arm
        terms (:func:`~tosscatch.robots.chain.dynamics_terms_unchecked`), the torques of the
        tick before it; ``status`` :data:`TICKS_DONE` (``stop`` is the motion's last tick,
        which has no step), :data:`TICK_DECLINED` (``stop`` needs the NumPy path: a reduced
        mass matrix not positive definite, a rank-deficient law, a step not finite) or
        :data:`TICK_NOT_FINITE` (the state at ``stop``).
    """
    rigid = M_o2.shape[0] == 1
    work = tick_workspace(q.shape[0])
    arms = work[0]
    # the slot typed int64 from the start: a literal 0 would have the type inference compile
    # tick_from once for it before the loop's int64 (twice the compile time)
    c: int = np.int64(0)  # type: ignore[assignment]
    arm_at(pl, ax, rv, ms, cm, it, tl, sp, gr, q, qdot, arms, c)
    status = TICKS_DONE
    i = start
    while i < refs.shape[0] - 1:
        finite = np.all(np.isfinite(q)) and np.all(np.isfinite(qdot))
        if not (finite and np.all(np.isfinite(V_so))):
            status = TICK_NOT_FINITE
            break
        log_g_st[i] = arms[0][c]  # the state's, before the tick reuses its slots
        if residuals:
            vel, pose = constraint_residuals(D_all, g_to, g_so, arms[0][c], arms[1][c], V_so, qdot)
            log_res[i] = max(vel, pose)
        k = 0 if rigid else i
        st, c1, tau, F_o, g1, V1, q1, qd1 = tick_from(
            pl, ax, rv, ms, cm, it, tl, sp, gr, D_sel, M_o2[k], I_dot2[k], M_o_steps[k],
            I_dot_steps[k], mg, g_to, Ad_ot, g_so, V_so, q, qdot, tau_prev, refs[i], K_d, kp,
            kv, dt, work, c,
        )  # fmt: skip
        if st != 0:
            status = TICK_DECLINED
            break
        log_q[i] = q
        log_qdot[i] = qdot
        log_V[i] = V_so
        log_g_so[i] = g_so
        log_tau[i] = tau
        log_F[i] = F_o
        g_so, V_so, q, qdot, tau_prev, c = g1, V1, q1, qd1, tau, c1
        i += 1
    g_st, J, Jdot, M_r, C, N = dynamics_terms_unchecked(pl, ax, rv, ms, cm, it, tl, sp, gr, q, qdot)
    return i, status, g_so, V_so, q, qdot, tau_prev, g_st, J, Jdot, M_r, C, N
