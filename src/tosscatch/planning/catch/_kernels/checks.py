r"""Compiled residual checks of the catch plan (numba, ``cache=True``; see :mod:`..residuals`).

Independent of the solver kernels: the rotation's right-hand side is written out with cross
products (not the bilinear table of the solver), and the translation's basis is evaluated
from its definition (not from the end-condition algebra), with its own factorial table (the
quaternion's matrix, :mod:`.quaternion`, is a Lie utility shared with the warm start).

Compilation and caching: see :mod:`tosscatch.planning.catch._kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tosscatch._validate import Array
from tosscatch.planning.catch._kernels.quaternion import frame_times_quaternion

__all__ = [
    "dense_rotation",
    "rotation_check",
    "rotation_residuals",
    "rotation_rhs_point",
    "translation_basis",
    "translation_check",
    "translation_residuals",
]

_INV_FACTORIAL = np.array([1.0 / math.factorial(n) for n in range(24)])  # 1/n!


@njit(cache=True)
def _rhs_into(X: Array, alpha: float, beta: float, out: Array) -> None:
    """:func:`rotation_rhs_point` into ``out`` (20,)."""
    for i in range(3):
        out[i] = X[3 + i]
        out[3 + i] = X[6 + i]
        out[6 + i] = (beta * X[3 + i] - X[9 + i]) / alpha
        out[9 + i] = -X[12 + i]
        out[12 + i] = 0.0
        out[16 + i] = 0.0
    # cross products u x v of the 3-blocks at (iu, iv), component i: u[i+1] v[i+2] - u[i+2] v[i+1]
    for iu, iv, row, s in ((0, 3, 3, -0.5), (0, 6, 6, -0.5), (3, 6, 9, 0.5 * alpha),
                           (0, 12, 12, -1.0), (16, 0, 16, 0.5)):  # fmt: skip
        for i in range(3):
            i1 = (i + 1) % 3
            i2 = (i + 2) % 3
            out[row + i] += s * (X[iu + i1] * X[iv + i2] - X[iu + i2] * X[iv + i1])
    for i in range(3):
        out[16 + i] += 0.5 * X[15] * X[i]
    out[15] = -0.5 * (X[16] * X[0] + X[17] * X[1] + X[18] * X[2])
    bb = X[6] * X[6] + X[7] * X[7] + X[8] * X[8]
    aa = X[3] * X[3] + X[4] * X[4] + X[5] * X[5]
    out[19] = alpha * bb + beta * aa


@njit(cache=True)
def rotation_rhs_point(X: Array, alpha: float, beta: float) -> Array:
    """X' (20,) of the rotation system at one state X (20,) (see ``catch.rotation``):
    ``w' = a, a' = b - w x a / 2, b' = (beta a - y) / alpha - w x b / 2, y' = alpha / 2 a x b
    - m, m' = -w x m, q' = q (0, w) / 2, J' = alpha |b|^2 + beta |a|^2``."""
    out = np.zeros(20)
    _rhs_into(X, alpha, beta, out)
    return out


@njit(cache=True)
def _step_of(t_steps: Array, t: float) -> int:
    """The step whose start is the last one <= t (the first step before 0)."""
    S = t_steps.shape[0]
    i = 0
    while i + 1 < S and t_steps[i + 1] <= t:  # (a few steps: a linear search)
        i += 1
    return i


@njit(cache=True)
def _dense_into(C: Array, i: int, tau: float, X: Array, dX: Array) -> None:
    """X(t), X'(t) (20,) each into X, dX from step i's Taylor polynomial at tau = t - t_i
    (Horner, all states side by side)."""
    _, p1, n = C.shape
    for s in range(n):
        X[s] = C[i, p1 - 1, s]
        dX[s] = (p1 - 1) * C[i, p1 - 1, s]
    for k in range(p1 - 2, 0, -1):  # (no branch in the loop over the states: it vectorises)
        for s in range(n):
            X[s] = X[s] * tau + C[i, k, s]
            dX[s] = dX[s] * tau + k * C[i, k, s]
    for s in range(n):
        X[s] = X[s] * tau + C[i, 0, s]


@njit(cache=True)
def dense_rotation(C: Array, t_steps: Array, t: float) -> tuple[Array, Array]:
    """(X(t), X'(t)) (20,) each from the per-step Taylor polynomials C (S, p + 1, 20) (the
    step whose start is the last one <= t; the first step before 0)."""
    n = C.shape[2]
    i = _step_of(t_steps, t)
    X = np.zeros(n)
    dX = np.zeros(n)
    _dense_into(C, i, t - t_steps[i], X, dX)
    return X, dX


@njit(cache=True)
def rotation_check(
    C: Array, t_steps: Array, h_steps: Array, dense: Array, T: float, alpha: float, beta: float
) -> tuple[float, float]:
    """ODE residual and quaternion norm of the dense output on ``len(dense)`` points per step.

    Returns:
        ``(ode, quaternion)``: the max over the blocks (w, a, b, y, m, q, J) of ``max |X' -
        f(X)|`` relative to ``max(|X'|, |X| / T)`` of the block, and ``max ||q|^2 - 1|``.
    """
    blocks = (0, 3, 6, 9, 12, 15, 19, 20)
    nb = 7
    err = np.zeros(nb)
    rate = np.zeros(nb)
    size = np.zeros(nb)
    X = np.empty(20)
    dX = np.empty(20)
    f = np.empty(20)
    quat = 0.0
    t_last = math.nan
    for s in range(t_steps.shape[0]):
        for d in dense:
            t = t_steps[s] + h_steps[s] * d
            if t == t_last:  # a step's end is the next one's start: the same point again
                continue
            t_last = t
            i = _step_of(t_steps, t)
            _dense_into(C, i, t - t_steps[i], X, dX)
            _rhs_into(X, alpha, beta, f)
            for b in range(nb):
                for j in range(blocks[b], blocks[b + 1]):
                    err[b] = max(err[b], abs(dX[j] - f[j]))
                    rate[b] = max(rate[b], abs(dX[j]))
                    size[b] = max(size[b], abs(X[j]))
            qq = X[15] * X[15] + X[16] * X[16] + X[17] * X[17] + X[18] * X[18]
            quat = max(quat, abs(qq - 1.0))
    ode = 0.0
    for b in range(nb):
        scale = max(rate[b], size[b] / T)
        ode = max(ode, err[b] / scale if scale > 0.0 else err[b])
    return ode, quat


@njit(cache=True)
def translation_basis(t: float, T: float, k: float, regime: int, order: int) -> Array:
    """Derivatives 0..order (<= 6) of the six basis functions at time t (order + 1, 6).

    ``{1, t, t^2, t^3, B4, B5}``; regime 0: ``B4 = t^4 G4(kt)``, ``B5 = t^5 G5(kt)`` (``B5' =
    B4``, ``B4'''' = cosh kt``); regime 1: ``B4 = e^(-kt) - 1 + kt - (kt)^2 / 2``, ``B5 =
    e^(-k(T-t)) - e^(-kT) (1 + kt + (kt)^2 / 2)`` (see ``catch.translation``).
    """
    out = np.zeros((order + 1, 6))
    for j in range(order + 1):
        for m in range(j, 4):
            c = 1.0
            for r in range(j):
                c *= m - r
            out[j, m] = c * t ** (m - j)
    x = k * t
    if regime == 0:
        # G4, G5 by their series summed forwards (not the solver's g_functions), x <= 1.5
        y = x * x
        g4 = 0.0
        g5 = 0.0
        ym = 1.0
        for m in range(10):
            g4 += ym * _INV_FACTORIAL[2 * m + 4]
            g5 += ym * _INV_FACTORIAL[2 * m + 5]
            ym *= y
        g3 = _INV_FACTORIAL[3] + y * g5
        g2 = _INV_FACTORIAL[2] + y * g4
        g1 = 1.0 + y * g3
        ch = math.cosh(x)
        chain = (
            t**5 * g5, t**4 * g4, t**3 * g3, t * t * g2, t * g1, ch, k * math.sinh(x), k * k * ch,
        )  # fmt: skip
        for j in range(order + 1):
            out[j, 4] = chain[j + 1]
            out[j, 5] = chain[j]
    else:
        e1 = math.exp(-x)
        e2 = math.exp(-k * (T - t))
        qT = math.exp(-k * T)
        kj = 1.0
        for j in range(order + 1):
            out[j, 4] = kj * (-1.0) ** j * e1
            out[j, 5] = kj * e2
            kj *= k
        out[0, 4] += -1.0 + x - 0.5 * x * x
        out[0, 5] -= qT * (1.0 + x + 0.5 * x * x)
        if order >= 1:
            out[1, 4] += k * (1.0 - x)
            out[1, 5] -= qT * k * (1.0 + x)
        if order >= 2:
            out[2, 4] += -k * k
            out[2, 5] -= qT * k * k
    return out


@njit(cache=True)
def translation_check(
    coefficients: Array, T: float, k: float, regime: int, alpha: float, beta: float, n: int
) -> tuple[Array, Array, float]:
    """Boundary jets and ODE residual of the translation ``p(t) = sum_b c_b B_b(t)``.

    Returns:
        ``(D0, DT, ode)``: (p, p', p'') at 0 and at T (3, 3) each, and ``max |beta p^(4) -
        alpha p^(6)|`` on n points of [0, T] relative to ``max(|beta p^(4)|, |alpha p^(6)|)``.
    """
    B0 = translation_basis(0.0, T, k, regime, 6)  # (one specialisation: always order 6)
    BT = translation_basis(T, T, k, regime, 6)
    D0 = np.zeros((3, 3))
    DT = np.zeros((3, 3))
    for j in range(3):
        for a in range(3):
            for b in range(6):
                D0[j, a] += B0[j, b] * coefficients[a, b]
                DT[j, a] += BT[j, b] * coefficients[a, b]
    err = 0.0
    scale = 1e-300
    for i in range(n):
        t = T * i / (n - 1)
        B = translation_basis(t, T, k, regime, 6)
        for a in range(3):
            d4 = 0.0
            d6 = 0.0
            for b in range(6):
                d4 += B[4, b] * coefficients[a, b]
                d6 += B[6, b] * coefficients[a, b]
            d4 *= beta
            d6 *= alpha
            err = max(err, abs(d4 - d6))
            scale = max(scale, abs(d4), abs(d6))
    return D0, DT, err / scale


@njit(cache=True)
def _distance(a: Array, b: Array, i0: int, j0: int, n: int) -> float:
    """``|a[i0:i0+n] - b[j0:j0+n]|`` (Euclidean)."""
    total = 0.0
    for i in range(n):
        d = a[i0 + i] - b[j0 + i]
        total += d * d
    return math.sqrt(total)


@njit(cache=True)
def translation_residuals(
    coefficients: Array, T: float, k: float, regime: int, alpha: float, beta: float, n: int,
    ends: Array,
) -> Array:  # fmt: skip
    """The translation's residuals (7,) ``bc0_p, bc0_v, bc0_a, bcf_p, bcf_v, bcf_a,
    ode_translation`` of :func:`translation_check`'s jets against ``ends`` (18,): the tool's
    p, p', p'' at 0, then the required p, p', p'' at T (zeros for a rest end)."""
    D0, DT, ode = translation_check(coefficients, T, k, regime, alpha, beta, n)
    out = np.empty(7)
    for j in range(3):
        a0 = 0.0
        aT = 0.0
        for i in range(3):
            d0 = D0[j, i] - ends[3 * j + i]
            dT = DT[j, i] - ends[9 + 3 * j + i]
            a0 += d0 * d0
            aT += dT * dT
        out[j] = math.sqrt(a0)
        out[3 + j] = math.sqrt(aT)
    out[6] = ode
    return out


@njit(cache=True)
def rotation_residuals(
    C: Array, t_steps: Array, h_steps: Array, dense: Array, T: float, alpha: float,
    beta: float, ref: Array, matched: bool,
) -> Array:  # fmt: skip
    """The rotation's residuals (9,) ``bc0_R, bc0_omega, bc0_omega_dot, bcf_normal,
    bcf_omega, bcf_omega_dot, natural_yaw, ode_rotation, quaternion_norm`` of the dense output
    (see ``catch.residuals``).

    ref (33,): R0 (9, row-major, the rotation the quaternion is relative to), the tool's R
    (9, row-major), omega and omega_dot (3 each, body) at 0, the normal n at T (3, world),
    the dough's angular velocity at T (3, world; read when ``matched``, else the end is at
    rest) and the solution's mu (3).
    """
    out = np.empty(9)
    X0, _ = dense_rotation(C, t_steps, 0.0)
    XT, dXT = dense_rotation(C, t_steps, T)
    R0 = ref[0:9]
    Ra = frame_times_quaternion(R0, X0)
    Rb = frame_times_quaternion(R0, XT)
    total = 0.0
    for i in range(3):
        for j in range(3):
            d = Ra[i, j] - ref[9 + 3 * i + j]
            total += d * d
    out[0] = math.sqrt(total)  # Frobenius
    out[1] = _distance(X0, ref, 0, 18, 3)
    out[2] = _distance(X0, ref, 3, 21, 3)
    n0, n1, n2 = ref[24], ref[25], ref[26]
    z0, z1, z2 = Rb[0, 2], Rb[1, 2], Rb[2, 2]
    c0, c1, c2 = z1 * n2 - z2 * n1, z2 * n0 - z0 * n2, z0 * n1 - z1 * n0
    out[3] = math.atan2(math.sqrt(c0 * c0 + c1 * c1 + c2 * c2), z0 * n0 + z1 * n1 + z2 * n2)
    w_world = np.empty(3)
    for i in range(3):
        w_world[i] = Rb[i, 0] * XT[0] + Rb[i, 1] * XT[1] + Rb[i, 2] * XT[2]
    if matched:  # the dough's angular velocity (world)
        out[4] = _distance(w_world, ref, 0, 27, 3)
    else:
        out[4] = math.sqrt(XT[0] * XT[0] + XT[1] * XT[1] + XT[2] * XT[2])
    out[5] = math.sqrt(XT[3] * XT[3] + XT[4] * XT[4] + XT[5] * XT[5])
    # natural condition: z(T) . e3 = 0 with z = -y' + alpha/2 a x b (y' from the dense output)
    a0, a1, a2, b0, b1, b2 = XT[3], XT[4], XT[5], XT[6], XT[7], XT[8]
    zz0 = -dXT[9] + 0.5 * alpha * (a1 * b2 - a2 * b1)
    zz1 = -dXT[10] + 0.5 * alpha * (a2 * b0 - a0 * b2)
    zz2 = -dXT[11] + 0.5 * alpha * (a0 * b1 - a1 * b0)
    mu = ref[30:33]
    zs = max(
        math.sqrt(zz0 * zz0 + zz1 * zz1 + zz2 * zz2),
        math.sqrt(mu[0] * mu[0] + mu[1] * mu[1] + mu[2] * mu[2]),
        math.sqrt(dXT[9] * dXT[9] + dXT[10] * dXT[10] + dXT[11] * dXT[11]),
    )
    out[6] = abs(zz2) / max(zs, 1e-300) if zs > 0.0 else 0.0
    out[7], out[8] = rotation_check(C, t_steps, h_steps, dense, T, alpha, beta)
    return out
