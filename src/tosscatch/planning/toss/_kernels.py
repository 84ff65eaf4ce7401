r"""Compiled arithmetic of the resolved rates and of the twist profile (numba, ``cache=True``).

:func:`~tosscatch.planning.toss.joint_motion.resolve_motion` evaluates the weighted rates
``qdot = W^-1 J^T (J W^-1 J^T)^-1 Ad_{g_to} V_so`` four times per RK4 step, each time at a
new ``q`` (the Pinocchio kinematics stay in Python); in NumPy that is eight small products
and a LAPACK solve whose dispatch costs far more than the arithmetic on a 6 x n Jacobian.
:func:`rk4_stage` does the same algebra in explicit loops, with the planned twist's
time-dependent parts read from a table filled once for all the RK4's times
(:class:`~tosscatch.planning.toss.joint_motion.TwistSamples`), and writes into the caller's
arrays (no array is returned, so none is boxed); :func:`rk4_combine` ends the step in place.
:func:`integrate_rates` is the whole RK4 loop in one call, the stages' poses and Jacobians
from the arm's compiled chain (:func:`~tosscatch.robots.chain.tool_kinematics_into`, equal
to Pinocchio's to rounding) instead of a Pinocchio call each; :func:`motion_torques` then
gives every sample's ``qddot`` (the exact derivative of the weighted rates, with the chain's
``Jdot``) and its RNEA torques from one forward pass per sample.

:func:`magnus_rotation` is the fourth-order Magnus integration of the launch's body angular
velocity (:meth:`~tosscatch.planning.toss.profile.TwistProfile.rotation_at_release`), 400
steps of Rodrigues' formula in one call. The tests compare both with NumPy and Pinocchio.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tosscatch._validate import Array
from tosscatch.robots.chain import (
    rnea_into,
    tool_kinematics_into,
    tool_velocity_into,
    weighted_gram_solve,
    weighted_velocity_into,
)

__all__ = [
    "RATES_NON_FINITE",
    "RATES_OK",
    "RATES_SINGULAR",
    "integrate_rates",
    "least_singular_sample",
    "magnus_rotation",
    "motion_torques",
    "rk4_combine",
    "rk4_stage",
]

_SQRT3 = math.sqrt(3.0)
_G1, _G2 = 0.5 - _SQRT3 / 6.0, 0.5 + _SQRT3 / 6.0  # Gauss points on [0, 1]


@njit(cache=True)
def rk4_stage(
    T: Array, J: Array, R_to: Array, Ad_to: Array, W_inv: Array, parts: Array, j: int,
    angular_world: bool, q: Array, c: float, qdot: Array, q_next: Array,
) -> bool:  # fmt: skip
    """Write the weighted resolved rates into ``qdot`` (n,) and the RK4's next stage point
    ``q + c qdot`` into ``q_next`` (n,) (``q_next`` may be ``q``), at tool pose ``T`` (4, 4)
    and body Jacobian ``J`` (6, n) for row ``j`` of ``parts`` (M, >= 6: the dough's world
    linear velocity, then its angular velocity, world or body); False (outputs undefined):
    ``J W^-1 J^T`` has a zero pivot."""
    n = J.shape[1]
    R = np.empty((3, 3))  # R_so = R_st R_to
    for a in range(3):
        for b in range(3):
            R[a, b] = T[a, 0] * R_to[0, b] + T[a, 1] * R_to[1, b] + T[a, 2] * R_to[2, b]
    V = np.empty((6, 1))  # V_so: R^T v_world, and w (body) or R^T w (world)
    for a in range(3):
        V[a, 0] = R[0, a] * parts[j, 0] + R[1, a] * parts[j, 1] + R[2, a] * parts[j, 2]
        if angular_world:
            V[3 + a, 0] = R[0, a] * parts[j, 3] + R[1, a] * parts[j, 4] + R[2, a] * parts[j, 5]
        else:
            V[3 + a, 0] = parts[j, 3 + a]
    X = np.empty((6, 1))  # V_t = Ad_to V_so
    for a in range(6):
        s = 0.0
        for b in range(6):
            s += Ad_to[a, b] * V[b, 0]
        X[a, 0] = s
    if not weighted_velocity_into(J, W_inv, X, qdot):
        return False
    for k in range(n):
        q_next[k] = q[k] + c * qdot[k]
    return True


@njit(cache=True)
def rk4_combine(q: Array, h: float, k1: Array, k2: Array, k3: Array, k4: Array) -> bool:
    """``q <- q + h/6 (k1 + 2 k2 + 2 k3 + k4)`` in place (the classical RK4 step's end);
    False: the result is not finite."""
    finite = True
    for k in range(q.size):
        q[k] = q[k] + (h / 6.0) * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k])
        finite = finite and math.isfinite(q[k])
    return finite


RATES_OK, RATES_SINGULAR, RATES_NON_FINITE = 0, 1, 2
""":func:`integrate_rates`' outcomes: done; ``J W^-1 J^T`` singular at a stage; ``q`` not
finite after a step."""


@njit(cache=True)
def integrate_rates(
    placements: Array, axes: Array, revolute: Array, mass: Array, com: Array,
    inertia: Array, tool: Array, support: int, gravity: Array, R_to: Array, Ad_to: Array,
    W_inv: Array, parts: Array, angular_world: bool, q0: Array, t: Array,
    q_all: Array, qd_all: Array, g_st: Array, J_all: Array,
) -> tuple[int, int]:  # fmt: skip
    """Classical RK4 on the resolved rates from ``q0`` (n,) over the samples ``t`` (N,),
    the chain's arrays first (``Chain.arrays()``; its dynamics fields unused) and ``parts``
    the table at the samples, every step's midpoint, then every step's end (3N - 2 rows).
    Fills ``q_all``, ``qd_all`` (N, n), ``g_st`` (N, 4, 4), ``J_all`` (N, 6, n) at the samples
    (the rate at a sample is the next step's first stage) and returns ``(outcome, i)``:
    :data:`RATES_OK`, or the failure and the sample where it happened (rows from ``i`` on
    undefined)."""
    n, N = q0.shape[0], t.shape[0]
    T, S, E = np.empty((n, 4, 4)), np.empty((n, 6)), np.empty((2, 4, 4))
    g, J = np.empty((4, 4)), np.empty((6, n))
    k = np.empty((4, n))  # k2, k3, k4 and the stage point
    q = q0.copy()
    tool_kinematics_into(placements, axes, revolute, tool, support, q, T, S, E, g, J)
    for i in range(N):
        h = t[i + 1] - t[i] if i + 1 < N else 0.0
        k1 = qd_all[i]  # the rate at the sample, the step's first stage
        if not rk4_stage(g, J, R_to, Ad_to, W_inv, parts, i, angular_world, q, 0.5 * h, k1, k[3]):
            return RATES_SINGULAR, i
        q_all[i] = q
        g_st[i] = g
        J_all[i] = J
        if i + 1 == N:
            break
        rows = (N + i, N + i, 2 * N + i - 1)  # the step's midpoint (twice) and end
        steps = (0.5 * h, h, 0.0)
        for s in range(3):
            tool_kinematics_into(placements, axes, revolute, tool, support, k[3], T, S, E, g, J)
            ok = rk4_stage(
                g, J, R_to, Ad_to, W_inv, parts, rows[s], angular_world, q, steps[s], k[s], k[3]
            )
            if not ok:
                return RATES_SINGULAR, i
        if not rk4_combine(q, h, k1, k[0], k[1], k[2]):
            return RATES_NON_FINITE, i + 1
        tool_kinematics_into(placements, axes, revolute, tool, support, q, T, S, E, g, J)
    return RATES_OK, N


@njit(cache=True)
def _weighted_acceleration(
    J: Array, Jdot: Array, W_inv: Array, qdot: Array, V: Array, Vdot: Array, qddot: Array
) -> bool:
    """``qddot = J# (Vdot - Jdot qdot - J z) + z``, ``z = W^-1 Jdot^T lambda``,
    ``lambda = (J W^-1 J^T)^-1 V`` (the module docstring of
    :mod:`~tosscatch.planning.toss.joint_motion`); False: a zero pivot."""
    n = J.shape[1]
    X = np.empty((6, 1))
    for a in range(6):
        X[a, 0] = V[a]
    if not weighted_gram_solve(J, W_inv, X):  # lambda
        return False
    z = np.empty(n)
    for c in range(n):
        s = 0.0
        for a in range(6):
            s += Jdot[a, c] * X[a, 0]
        z[c] = W_inv[c] * s
    for a in range(6):
        s = Vdot[a]
        for c in range(n):
            s -= Jdot[a, c] * qdot[c] + J[a, c] * z[c]
        X[a, 0] = s
    if not weighted_velocity_into(J, W_inv, X, qddot):
        return False
    for c in range(n):
        qddot[c] += z[c]
    return True


@njit(cache=True)
def motion_torques(
    placements: Array, axes: Array, revolute: Array, mass: Array, com: Array,
    inertia: Array, tool: Array, support: int, gravity: Array, W_inv: Array, q: Array,
    qdot: Array, V_t: Array, Vdot_t: Array, qddot: Array, tau: Array,
) -> int:  # fmt: skip
    """Fill ``qddot`` and the RNEA torques ``tau`` (N, n) (no load) of the weighted rates at
    the samples ``q``, ``qdot`` (N, n) with the tool's body twist ``V_t`` and its rate
    ``Vdot_t`` (N, 6), the chain's arrays first; returns the first sample whose
    ``J W^-1 J^T`` is singular, or N."""
    N, n = q.shape
    T, SV = np.empty((n, 4, 4)), np.empty((3, n, 6))
    g, J, Jdot = np.empty((4, 4)), np.empty((6, n)), np.empty((6, n))
    for i in range(N):
        tool_velocity_into(
            placements, axes, revolute, tool, support, q[i], qdot[i], T, SV[0], SV[1], SV[2],
            g, J, Jdot,
        )  # fmt: skip
        if not _weighted_acceleration(J, Jdot, W_inv, qdot[i], V_t[i], Vdot_t[i], qddot[i]):
            return i
        rnea_into(T, SV[0], SV[1], SV[2], mass, com, inertia, gravity, qdot[i], qddot[i], tau[i])
    return N


@njit(cache=True)
def _gram(J: Array, G: Array) -> None:
    """``G = J J^T`` (J: m <= n) or ``J^T J`` (m > n): the Gram of J's shorter side, (r, r)."""
    m, n = J.shape
    r = G.shape[0]
    for a in range(r):
        for b in range(a, r):
            s = 0.0
            if m <= n:
                for k in range(n):
                    s += J[a, k] * J[b, k]
            else:
                for k in range(m):
                    s += J[k, a] * J[k, b]
            G[a, b] = s
            G[b, a] = s


@njit(cache=True)
def _least_eigenvalue(G: Array) -> float:
    """The least eigenvalue of the symmetric ``G`` (r, r), overwritten, by cyclic Jacobi
    rotations until the off-diagonal part is below 1e-16 of the diagonal (each eigenvalue
    then within about 1e-16 of the largest)."""
    r = G.shape[0]
    for _ in range(60):
        off, diag = 0.0, 0.0
        for a in range(r):
            diag += G[a, a] * G[a, a]
            for b in range(a + 1, r):
                off += G[a, b] * G[a, b]
        if off <= 1e-32 * diag:
            break
        for p in range(r - 1):
            for q in range(p + 1, r):
                g = G[p, q]
                if abs(g) <= 1e-18 * math.sqrt(abs(G[p, p] * G[q, q])):
                    continue
                theta = (G[q, q] - G[p, p]) / (2.0 * g)  # tan of the rotation: the smaller root
                t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                t = -t if theta < 0.0 else t
                c = 1.0 / math.sqrt(t * t + 1.0)
                sn = t * c
                for k in range(r):
                    x, y = G[k, p], G[k, q]
                    G[k, p], G[k, q] = c * x - sn * y, sn * x + c * y
                for k in range(r):
                    x, y = G[p, k], G[q, k]
                    G[p, k], G[q, k] = c * x - sn * y, sn * x + c * y
    lo = G[0, 0]
    for a in range(1, r):
        lo = min(lo, G[a, a])
    return lo


@njit(cache=True)
def _exceeds(G: Array, shift: float) -> bool:
    """Is ``G - shift I`` positive definite (its Cholesky factorisation, in place, has
    positive pivots), i.e. every eigenvalue of the symmetric ``G`` above ``shift``?"""
    r = G.shape[0]
    for j in range(r):
        d = G[j, j] - shift
        for k in range(j):
            d -= G[j, k] * G[j, k]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        G[j, j] = d
        for i in range(j + 1, r):
            s = G[i, j]
            for k in range(j):
                s -= G[i, k] * G[j, k]
            G[i, j] = s / d
    return True


@njit(cache=True)
def least_singular_sample(J_all: Array, stride: int) -> int:
    """The sample of ``J_all`` (N, m, n) whose smallest singular value is least (-1 for
    N = 0): each ``stride``-th sample's by :func:`_least_eigenvalue` of its Gram, then a
    sample's only where the Gram shifted by the least so far is not positive definite (a
    Cholesky factorisation; a sample above the least cannot be the least). Ties within the
    Gram's rounding (relative ``1e-16`` times the squared condition number) may pick either."""
    N, m, n = J_all.shape
    G = np.empty((min(m, n), min(m, n)))
    least, at = math.inf, -1  # the least eigenvalue of the Grams so far, and its sample
    for i in range(0, N, stride):  # the strided samples first: a low least early skips most
        _gram(J_all[i], G)
        lam = _least_eigenvalue(G)
        if lam < least or at < 0:
            least, at = lam, i
    for i in range(N):
        if i % stride == 0:
            continue
        _gram(J_all[i], G)
        if _exceeds(G, least):
            continue
        _gram(J_all[i], G)
        lam = _least_eigenvalue(G)
        if lam < least:
            least, at = lam, i
    return at


@njit(cache=True)
def _smooth_step(x: float) -> float:
    """``S(x)`` of the quintic smooth step (as :func:`~.profile.smooth_step`)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    x2 = x * x
    return x2 * x * (10.0 - 15.0 * x + 6.0 * x2)


@njit(cache=True)
def _angular(w_f: Array, T_s: float, T_l: float, t: float) -> Array:
    """The profile's body angular velocity at ``t`` (as :meth:`~.profile.TwistProfile.angular`)."""
    s = _smooth_step(t / T_s)
    a = _smooth_step((t - T_s) / T_l)
    return np.array([w_f[0] * a, w_f[1] * a, w_f[2] * s])


@njit(cache=True)
def _exp_so3(w: Array) -> Array:
    """Rodrigues' formula ``I + a [w] + b [w]^2``; ``b = 2 sin^2(th/2) / th^2`` has no
    cancellation, and Taylor series of both below 1e-4 rad (truncation below 1e-25)."""
    th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    th = math.sqrt(th2)
    if th < 1e-4:
        a = 1.0 - th2 / 6.0 * (1.0 - th2 / 20.0)
        b = 0.5 - th2 / 24.0 * (1.0 - th2 / 30.0)
    else:
        a = math.sin(th) / th
        half = math.sin(0.5 * th) / (0.5 * th)
        b = 0.5 * half * half
    x, y, z = w[0], w[1], w[2]
    R = np.empty((3, 3))
    R[0, 0] = 1.0 - b * (y * y + z * z)
    R[1, 1] = 1.0 - b * (x * x + z * z)
    R[2, 2] = 1.0 - b * (x * x + y * y)
    R[0, 1] = -a * z + b * x * y
    R[1, 0] = a * z + b * x * y
    R[0, 2] = a * y + b * x * z
    R[2, 0] = -a * y + b * x * z
    R[1, 2] = -a * x + b * y * z
    R[2, 1] = a * x + b * y * z
    return R


@njit(cache=True)
def magnus_rotation(R_start: Array, w_f: Array, T_s: float, T_l: float, steps: int) -> Array:
    """``R(T_s + T_l)`` (3, 3) from ``R_start = R(T_s)`` by ``steps`` fourth-order Magnus
    steps (two Gauss points) of the launch's body angular velocity."""
    R = R_start.copy()
    h = T_l / steps
    for k in range(steps):
        t0 = T_s + k * h
        w1 = _angular(w_f, T_s, T_l, t0 + _G1 * h)
        w2 = _angular(w_f, T_s, T_l, t0 + _G2 * h)
        c = (_SQRT3 / 12.0) * h * h
        omega = np.empty(3)
        omega[0] = 0.5 * h * (w1[0] + w2[0]) + c * (w1[1] * w2[2] - w1[2] * w2[1])
        omega[1] = 0.5 * h * (w1[1] + w2[1]) + c * (w1[2] * w2[0] - w1[0] * w2[2])
        omega[2] = 0.5 * h * (w1[2] + w2[2]) + c * (w1[0] * w2[1] - w1[1] * w2[0])
        E = _exp_so3(omega)
        P = np.empty((3, 3))
        for a in range(3):
            for b in range(3):
                P[a, b] = R[a, 0] * E[0, b] + R[a, 1] * E[1, b] + R[a, 2] * E[2, b]
        R = P
    return R
