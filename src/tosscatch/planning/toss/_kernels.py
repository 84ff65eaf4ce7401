r"""Compiled arithmetic of the resolved rates and of the twist profile (numba, ``cache=True``).

:func:`~tosscatch.planning.toss.joint_motion.resolve_motion` evaluates the weighted rates
``qdot = W^-1 J^T (J W^-1 J^T)^-1 Ad_{g_to} V_so`` four times per RK4 step, each time at a
new ``q`` (the Pinocchio kinematics stay in Python); in NumPy that is eight small products
and a LAPACK solve whose dispatch costs far more than the arithmetic on a 6 x n Jacobian.
:func:`rk4_stage` does the same algebra in explicit loops, with the planned twist's
time-dependent parts read from a table filled once for all the RK4's times
(:class:`~tosscatch.planning.toss.joint_motion.TwistSamples`), and writes into the caller's
arrays (no array is returned, so none is boxed); :func:`rk4_combine` ends the step in place.

:func:`magnus_rotation` is the fourth-order Magnus integration of the launch's body angular
velocity (:meth:`~tosscatch.planning.toss.profile.TwistProfile.rotation_at_release`), 400
steps of Rodrigues' formula in one call. The tests compare both with NumPy and Pinocchio.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tosscatch._gauss import solve_in_place
from tosscatch._validate import Array

__all__ = ["magnus_rotation", "rk4_combine", "rk4_stage"]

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
    JW = np.empty((6, n))
    for a in range(6):
        for k in range(n):
            JW[a, k] = J[a, k] * W_inv[k]
    S = np.empty((6, 6))  # J W^-1 J^T
    for a in range(6):
        for b in range(6):
            s = 0.0
            for k in range(n):
                s += JW[a, k] * J[b, k]
            S[a, b] = s
    if not solve_in_place(S, X):
        return False
    for k in range(n):
        s = 0.0
        for a in range(6):
            s += JW[a, k] * X[a, 0]
        qdot[k] = s
        q_next[k] = q[k] + c * s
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
