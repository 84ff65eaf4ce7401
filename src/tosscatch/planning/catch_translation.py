r"""Optimal catch translation with free final time, in closed form (Satici Sec. V-B).

Problem. Minimise ``J = int_0^T alpha |p'''|^2 + beta |p''|^2 dt`` (``alpha + beta = 1``,
``alpha > 0``) from the tool's ``p(0) = p0, p'(0) = v0, p''(0) = a0`` to a rest catch
``p(T) = g(T), p'(T) = p''(T) = 0`` at the catch point ``g(t) = p_d(t) - l_h n(t)`` (``l_h``
below the dough along its normal ``n = R_d e3``), with ``T`` free in an admissible window.

Fixed T (per axis, all three axes share one matrix). The Euler-Lagrange equation of
``alpha p'''^2 + beta p''^2`` is ``-alpha p^(6) + beta p^(4) = 0`` (Satici Sec. V-B,
checked), whose general solution is a cubic plus ``cosh(k t), sinh(k t)``, ``k = sqrt(beta /
alpha)``. We use two equivalent bases of that space that are well conditioned where used
(``x = k T``):

- ``x <= 1.5``: ``{1, t, t^2, t^3, t^4 G4(k t), t^5 G5(k t)}`` with the entire functions
  ``G_j(x) = sum_m x^(2m) / (2m + j)!`` (``G1 = sinh x / x``, ``G2 = (cosh x - 1)/x^2``, ...),
  so ``beta -> 0`` (minimum jerk, quintic) is a regular limit;
- ``x > 1.5``: ``{1, t, t^2, t^3, E1, E2}``, ``E1 = e^(-kt) - 1 + kt - (kt)^2/2`` and
  ``E2 = e^(-k(T-t)) - e^(-kT)(1 + kt + (kt)^2/2)``, decaying exponentials from each end, so
  ``alpha -> 0`` does not overflow.

Both extra basis functions vanish with their first two derivatives at ``t = 0``, so the
initial conditions give ``c0 = p0, c1 = v0, c2 = a0 / 2`` and only a 3x3 system (value,
velocity, acceleration at T) remains, solved by its explicit inverse.

Cost in closed form. Integrating by parts three times along an extremal,

    J = [alpha p''' p'' + (beta p'' - alpha p^(4)) p' - c p]_0^T,   c = beta p''' - alpha p^(5),

where ``c`` is constant because ``c' = beta p^(4) - alpha p^(6) = 0``. With the rest
conditions at T this is ``J = -c.(g(T) - p0) - alpha p'''(0).a0 - (beta a0 - alpha p^(4)(0)).v0``.

Free final time (transversality), derived here because the paper's is garbled. The total
variation of J with respect to T, moving the end point along the target, is

    dJ/dT = P1(T) . g'(T) - H(T),     P1 = 2 alpha p^(5) - 2 beta p''' = -2 c,

with the Hamiltonian ``H = P1 p' + P2 p'' + P3 p''' - L`` (Ostrogradsky momenta
``P2 = 2 beta p'' - 2 alpha p^(4)``, ``P3 = 2 alpha p'''``), which at a rest end point is
``H(T) = alpha |p'''(T)|^2``. Hence

    dJ/dT = -2 c . g'(T) - alpha |p'''(T)|^2,   g'(T) = v_d(T) - l_h n'(T).

Halved, the stationarity condition reads ``(alpha p^(5) - beta p''').g' - alpha/2 |p'''|^2 =
0``. Satici eq. (14) has ``+ alpha/2 |D^2 V|^2``: the sign of the Hamiltonian term is wrong
(for a target at rest it would make J increase with T, although waiting longer can never cost
more). The Sec. V-B form ``p(t_f) . p_d'(t_f) + 1/2 p'''(t_f) . p'''(t_f) = 0`` is
dimensionally inconsistent ([m^2/s] + [m^2/s^6]) and not invariant under a translation of the
world frame. Both claims are checked numerically in ``tests/planning/test_catch_translation.py``
(finite differences of J(T), brute-force minimisation of J(T)).

Final time. ``t_f`` is the minimiser of J over the admissible window (see
:func:`admissible_window`): scan dJ/dT on a grid per window interval, refine every - to +
sign change with a safeguarded secant (Illinois) method, compare J at those points and at the
interval ends. Window ends are legitimate minimisers (then dJ/dT != 0 there and
``active_bound`` says which end).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array

__all__ = [
    "TranslationSolution",
    "admissible_window",
    "solve_translation",
    "translation_cost",
]

_X_SWITCH = 1.5  # k T above which the exponential basis is used (conditioning, see above)


def _g_functions(x: float) -> tuple[float, float, float, float, float]:
    """(G1, ..., G5)(x) for 0 <= x <= 1.5: series for G4 and G5 (Horner in x^2, truncation
    < 1e-17 relative for x^2 <= 2.25), then the stable recursion G_j = 1/j! + x^2 G_(j+2)."""
    y = x * x
    g4 = F[4] + y * (
        F[6]
        + y
        * (
            F[8]
            + y
            * (
                F[10]
                + y * (F[12] + y * (F[14] + y * (F[16] + y * (F[18] + y * (F[20] + y * F[22])))))
            )
        )
    )
    g5 = F[5] + y * (
        F[7]
        + y
        * (
            F[9]
            + y
            * (
                F[11]
                + y * (F[13] + y * (F[15] + y * (F[17] + y * (F[19] + y * (F[21] + y * F[23])))))
            )
        )
    )
    g3 = F[3] + y * g5
    g2 = F[2] + y * g4
    return 1.0 + y * g3, g2, g3, g4, g5


F = [1.0 / math.factorial(n) for n in range(24)]  # 1/n!


def _matrix(x: float) -> tuple[float, ...]:
    """Inverse of the 3x3 end-condition matrix (row-major) and (G1, G2, q) for x = k T.

    Rows are (value, T velocity, T^2 acceleration) at T of the basis functions 3..5 in the
    scaled unknowns ``u3 = c3 T^3`` and ``u4 = c4 T^4, u5 = c5 T^5`` (G basis) or
    ``u4 = c4, u5 = c5`` (exponential basis).
    """
    if x <= _X_SWITCH:
        g1, g2, g3, g4, g5 = _g_functions(x)
        q = -1.0  # marks the G basis
        m12, m13, m22, m23, m32, m33 = g4, g5, g3, g4, g2, g3
    else:
        g1 = g2 = 0.0
        q = math.exp(-x)
        x2 = x * x
        m12, m13 = q - 1.0 + x - 0.5 * x2, 1.0 - q * (1.0 + x + 0.5 * x2)
        m22, m23 = x * (1.0 - q - x), x * (1.0 - q * (1.0 + x))
        m32, m33 = x2 * (q - 1.0), x2 * (1.0 - q)
    # first column is (1, 3, 6); explicit inverse by cofactors
    c11 = m22 * m33 - m23 * m32
    c12 = m23 * 6.0 - 3.0 * m33
    c13 = 3.0 * m32 - m22 * 6.0
    inv = 1.0 / (c11 + m12 * c12 + m13 * c13)
    return (
        c11 * inv,
        (m13 * m32 - m12 * m33) * inv,
        (m12 * m23 - m13 * m22) * inv,
        c12 * inv,
        (m33 - m13 * 6.0) * inv,
        (m13 * 3.0 - m23) * inv,
        c13 * inv,
        (m12 * 6.0 - m32) * inv,
        (m22 - m12 * 3.0) * inv,
        g1,
        g2,
        q,
    )


def _axis(
    T: float,
    k: float,
    alpha: float,
    beta: float,
    mi: tuple[float, ...],
    p0: float,
    v0: float,
    a0: float,
    g: float,
    dg: float,
) -> tuple[float, float, float, float, float]:
    """One axis at fixed T: (cost, slope, u3, u4, u5)."""
    i11, i12, i13, i21, i22, i23, i31, i32, i33, g1, g2, q = mi
    T2 = T * T
    T3 = T2 * T
    d = g - p0
    r0 = d - v0 * T - 0.5 * a0 * T2
    r1 = -T * (v0 + a0 * T)
    r2 = -T2 * a0
    u3 = i11 * r0 + i12 * r1 + i13 * r2
    u4 = i21 * r0 + i22 * r1 + i23 * r2
    u5 = i31 * r0 + i32 * r1 + i33 * r2
    if q < 0.0:
        p3_0 = 6.0 * u3 / T3
        p4_0 = u4 / (T3 * T)
        p5_0 = u5 / (T3 * T2)
        p3_T = (6.0 * u3 + u4 * g1 + u5 * g2) / T3
    else:
        k3 = k * k * k
        p3_0 = 6.0 * u3 / T3 - k3 * (u4 - q * u5)
        p4_0 = k3 * k * (u4 + q * u5)
        p5_0 = k3 * k * k * (q * u5 - u4)
        p3_T = 6.0 * u3 / T3 + k3 * (u5 - q * u4)
    c = beta * p3_0 - alpha * p5_0  # conserved along the extremal: beta p''' - alpha p^(5)
    cost = -c * d - alpha * p3_0 * a0 - (beta * a0 - alpha * p4_0) * v0
    slope = -2.0 * c * dg - alpha * p3_T * p3_T
    return cost, slope, u3, u4, u5


def _cost_slope_fn(
    k: float,
    alpha: float,
    beta: float,
    p0: tuple[float, ...],
    v0: tuple[float, ...],
    a0: tuple[float, ...],
    consts: tuple[tuple[float, ...], ...],
) -> Callable[[float], tuple[float, float]]:
    """T -> (J(T), dJ/dT) for the catch point of ``consts``.

    The hot path of the planner: the same algebra as :func:`_target`, :func:`_matrix` and
    :func:`_axis`, inlined on plain floats (function calls and tuples dominate in CPython),
    with the per-axis constants gathered once per problem.
    """
    pp, vv, (gam,), npar, nperp, ncross, (rate,) = consts
    axes = tuple(
        (pp[i] - npar[i] - p0[i], vv[i], nperp[i], ncross[i], v0[i], a0[i], gam if i == 2 else 0.0)
        for i in range(3)
    )
    k3 = k * k * k
    k4 = k3 * k
    k5 = k4 * k

    def f(T: float) -> tuple[float, float]:
        ct = math.cos(rate * T)
        st = math.sin(rate * T)
        i11, i12, i13, i21, i22, i23, i31, i32, i33, g1, g2, q = _matrix(k * T)
        T2 = T * T
        T3 = T2 * T
        poly = q < 0.0
        cost = 0.0
        slope = 0.0
        for c0, vi, nperp_i, ncross_i, v0i, a0i, gi in axes:
            d = c0 + vi * T - nperp_i * ct - ncross_i * st - 0.5 * gi * T2  # g(T) - p0
            dg = vi - rate * (ncross_i * ct - nperp_i * st) - gi * T
            r0 = d - v0i * T - 0.5 * a0i * T2
            r1 = -T * (v0i + a0i * T)
            r2 = -T2 * a0i
            u3 = i11 * r0 + i12 * r1 + i13 * r2
            u4 = i21 * r0 + i22 * r1 + i23 * r2
            u5 = i31 * r0 + i32 * r1 + i33 * r2
            if poly:
                p3_0 = 6.0 * u3 / T3
                p4_0 = u4 / (T3 * T)
                p5_0 = u5 / (T3 * T2)
                p3_T = (6.0 * u3 + u4 * g1 + u5 * g2) / T3
            else:
                p3_0 = 6.0 * u3 / T3 - k3 * (u4 - q * u5)
                p4_0 = k4 * (u4 + q * u5)
                p5_0 = k5 * (q * u5 - u4)
                p3_T = 6.0 * u3 / T3 + k3 * (u5 - q * u4)
            c = beta * p3_0 - alpha * p5_0
            cost += -c * d - alpha * p3_0 * a0i - (beta * a0i - alpha * p4_0) * v0i
            slope += -2.0 * c * dg - alpha * p3_T * p3_T
        return cost, slope

    return f


def _target(
    consts: tuple[tuple[float, ...], ...], t: float
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Catch point g(t) and g'(t) from :meth:`FlightPrediction._catch_target` constants."""
    pp, vv, (gam,), npar, nperp, ncross, (rate,) = consts
    ct = math.cos(rate * t)
    st = math.sin(rate * t)
    g = (
        pp[0] + vv[0] * t - npar[0] - nperp[0] * ct - ncross[0] * st,
        pp[1] + vv[1] * t - npar[1] - nperp[1] * ct - ncross[1] * st,
        pp[2] + vv[2] * t - 0.5 * gam * t * t - npar[2] - nperp[2] * ct - ncross[2] * st,
    )
    dg = (
        vv[0] - rate * (ncross[0] * ct - nperp[0] * st),
        vv[1] - rate * (ncross[1] * ct - nperp[1] * st),
        vv[2] - gam * t - rate * (ncross[2] * ct - nperp[2] * st),
    )
    return g, dg


@dataclass(frozen=True)
class TranslationSolution:
    """The optimal catch translation (Satici Sec. V-B) for one problem.

    Attributes:
        status: ``"ok"``, ``"no_admissible_time"`` (the dough never descends inside the
            time limits), ``"unreachable"`` (the catch point never enters the workspace in
            the descending part of the flight), ``"solver_failed"`` (a refinement did not
            converge or the recomputed residuals are too large).
        t_f: catch time [s] (nan when there is no plan).
        k: sqrt(beta / alpha) [1/s].
        alpha, beta: the weights.
        coefficients: (3, 6) per-axis coefficients of ``{1, t, t^2, t^3, B4, B5}`` in the
            basis of ``regime`` (see module docstring) [m, m/s, ...].
        regime: 0 for the ``G`` basis, 1 for the exponential basis.
        cost: J(t_f) [m^2/s^5 weighted].
        slope: dJ/dT at t_f [cost/s] (0 at an interior minimiser).
        window: admissible intervals [(lo, hi), ...] [s].
        active_bound: ``"lower"``/``"upper"`` when t_f is a window end, else ``""``.
        evaluations: number of J(T) evaluations used.
    """

    status: str
    t_f: float
    k: float
    alpha: float
    beta: float
    coefficients: Array
    regime: int
    cost: float
    slope: float
    window: tuple[tuple[float, float], ...]
    active_bound: str
    evaluations: int

    def derivatives(self, t: Array | float, order: int = 3) -> Array:
        """p^(j)(t) for j = 0..order (order + 1, N, 3) at times t in [0, t_f] [m, m/s, ...]."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        basis = _basis(tt, self.t_f, self.k, self.regime, order)  # (order+1, N, 6)
        return np.einsum("jnb,ib->jni", basis, self.coefficients)

    def jet(self, t: float) -> Array:
        """(p, p', p'') at one time t in [0, t_f] (3, 3) [m, m/s, m/s^2].

        The same basis as :meth:`derivatives` on plain floats (the hot path of sampling at
        the control rate).
        """
        k, T = self.k, self.t_f
        t2 = t * t
        x = k * t
        if self.regime == 0:
            _, g2, g3, g4, g5 = _g_functions(x)
            b4 = (t2 * t2 * g4, t2 * t * g3, t2 * g2)
            b5 = (t2 * t2 * t * g5, b4[0], b4[1])
        else:
            e1 = math.exp(-x)
            e2 = math.exp(-k * (T - t))
            qT = math.exp(-k * T)
            kk = k * k
            b4 = (e1 - 1.0 + x - 0.5 * x * x, k * (1.0 - x - e1), kk * (e1 - 1.0))
            b5 = (
                e2 - qT * (1.0 + x + 0.5 * x * x),
                k * (e2 - qT * (1.0 + x)),
                kk * (e2 - qT),
            )
        B = np.array(
            [
                [1.0, t, t2, t2 * t, b4[0], b5[0]],
                [0.0, 1.0, 2.0 * t, 3.0 * t2, b4[1], b5[1]],
                [0.0, 0.0, 2.0, 6.0 * t, b4[2], b5[2]],
            ]
        )
        return B @ self.coefficients.T


_POLY_EXPO = np.maximum(np.arange(4)[None, :] - np.arange(7)[:, None], 0)  # (7, 4)
_POLY_COEF = np.array(
    [[float(math.perm(m, j)) if m >= j else 0.0 for m in range(4)] for j in range(7)]
)  # d^j/dt^j t^m = m!/(m-j)! t^(m-j)
_G4_SERIES = np.array(F[4:24:2])  # G4(x) = sum_m x^(2m) / (2m + 4)!, m < 10
_G5_SERIES = np.array(F[5:24:2])


def _basis(t: Array, T: float, k: float, regime: int, order: int) -> Array:
    """Derivatives 0..order (<= 6) of the six basis functions at times t (order+1, N, 6)."""
    n = t.size
    out = np.empty((order + 1, n, 6))
    powers = t[:, None] ** np.arange(4)[None, :]  # (N, 4)
    expo, coef = _POLY_EXPO[: order + 1], _POLY_COEF[: order + 1]
    out[:, :, :4] = coef[:, None, :] * np.moveaxis(powers[:, expo], 0, 1)
    x = k * t
    if regime == 0:
        # B4 = t^4 G4(kt), B5 = t^5 G5(kt): B4' = t^3 G3, B4'' = t^2 G2, B4''' = t G1,
        # B4'''' = cosh(kt), ...; B5' = B4, so B5^(j) = B4^(j-1). G as in _g_functions.
        y = x * x
        V = y[:, None] ** np.arange(10)[None, :]
        g4, g5 = V @ _G4_SERIES, V @ _G5_SERIES
        g3 = F[3] + y * g5
        g2 = F[2] + y * g4
        g1 = 1.0 + y * g3
        ch = np.cosh(x)
        chain = np.stack(
            [t**5 * g5, t**4 * g4, t**3 * g3, t * t * g2, t * g1, ch, k * np.sinh(x), k * k * ch]
        )  # B5, then B4 and its derivatives
        out[:, :, 4] = chain[1 : order + 2]
        out[:, :, 5] = chain[: order + 1]
    else:
        e1 = np.exp(-x)
        e2 = np.exp(-k * (T - t))
        qT = math.exp(-k * T)
        kj = k ** np.arange(order + 1)
        out[:, :, 4] = (kj * (-1.0) ** np.arange(order + 1))[:, None] * e1[None, :]
        out[:, :, 5] = kj[:, None] * e2[None, :]
        poly1 = [-1.0 + x - 0.5 * x * x, k * (1.0 - x), np.full(n, -k * k)]
        poly2 = [1.0 + x + 0.5 * x * x, k * (1.0 + x), np.full(n, k * k)]
        for j in range(min(order + 1, 3)):
            out[j, :, 4] += poly1[j]
            out[j, :, 5] -= qT * poly2[j]
    return out


def translation_cost(
    T: float,
    alpha: float,
    beta: float,
    p0: Array,
    v0: Array,
    a0: Array,
    g: Array,
    dg: Array | None = None,
) -> tuple[float, float]:
    """J(T) and dJ/dT of the optimal transfer to a rest at the end point ``g`` at time T.

    Args:
        T: final time [s] > 0.
        alpha, beta: weights (alpha > 0, beta >= 0).
        p0, v0, a0: initial position [m], velocity [m/s], acceleration [m/s^2] (3,).
        g: end point (3,) [m]; dg: its velocity (3,) [m/s] (zero if omitted).

    Returns:
        (J, dJ/dT), dJ/dT including the motion of the end point (the transversality term).
    """
    k = math.sqrt(beta / alpha)
    dgv = np.zeros(3) if dg is None else np.asarray(dg, dtype=float)
    mi = _matrix(k * T)
    cost = slope = 0.0
    for i in range(3):
        c, s, *_ = _axis(
            float(T),
            k,
            alpha,
            beta,
            mi,
            float(p0[i]),
            float(v0[i]),
            float(a0[i]),
            float(g[i]),
            float(dgv[i]),
        )
        cost += c
        slope += s
    return cost, slope


def _reach_intervals(
    consts: tuple[tuple[float, ...], ...],
    lo: float,
    hi: float,
    center: tuple[float, ...],
    r2: float,
    n: int = 48,
) -> list[tuple[float, float]]:
    """Sub-intervals of [lo, hi] where |g(t) - center|^2 <= r2.

    The sign of ``r2 - |g - center|^2`` on a grid of n + 1 points (one vectorised evaluation),
    then each sign change refined by the Illinois method (bracketed, superlinear) to a
    bracket of 1e-13 relative.
    """
    pp, vv, (gam,), npar, nperp, ncross, (rate,) = consts

    def inside(t: float) -> float:
        gg, _ = _target(consts, t)
        d0, d1, d2 = gg[0] - center[0], gg[1] - center[1], gg[2] - center[2]
        return r2 - (d0 * d0 + d1 * d1 + d2 * d2)

    def edge(a: float, b: float, fa: float, fb: float) -> float:
        """The sign change of inside() in [a, b] (fa, fb of opposite signs): the end of the
        final bracket on the inside (inside() >= 0)."""
        side = 0
        for _ in range(100):
            if b - a <= 1e-13 * max(1.0, abs(b)):
                break
            m = (a * fb - b * fa) / (fb - fa)
            if not a < m < b:
                m = 0.5 * (a + b)
            fm = inside(m)
            if fm == 0.0:
                return m
            if (fm >= 0.0) == (fa >= 0.0):
                a, fa = m, fm
                if side == -1:
                    fb *= 0.5
                side = -1
            else:
                b, fb = m, fm
                if side == 1:
                    fa *= 0.5
                side = 1
        return a if fa >= 0.0 else b

    ts = np.linspace(lo, hi, n + 1)
    c, s_ = np.cos(rate * ts), np.sin(rate * ts)
    dist2 = np.zeros(n + 1)
    for i in range(3):
        gi = pp[i] + vv[i] * ts - npar[i] - nperp[i] * c - ncross[i] * s_
        if i == 2:
            gi -= 0.5 * gam * ts * ts
        dist2 += (gi - center[i]) ** 2
    fs = (r2 - dist2).tolist()
    tl = ts.tolist()
    out: list[tuple[float, float]] = []
    start = lo if fs[0] >= 0.0 else None
    for i in range(n):
        f0, f1 = fs[i], fs[i + 1]
        if f0 < 0.0 <= f1:
            start = edge(tl[i], tl[i + 1], f0, f1)
        elif f0 >= 0.0 > f1 and start is not None:
            end = edge(tl[i], tl[i + 1], f0, f1)
            if end > start:
                out.append((start, end))
            start = None
    if start is not None:
        out.append((start, hi))
    return out


def admissible_window(
    consts: tuple[tuple[float, ...], ...],
    t_min: float,
    t_max: float,
    workspace: tuple[tuple[float, ...], float] | None,
) -> tuple[str, list[tuple[float, float]]]:
    """The admissible catch times as a union of closed intervals.

    A catch time ``T`` is admissible when ``t_min <= T <= t_max``, the dough descends
    (``v_d,z(T) <= 0``: it falls towards the hand) and, if a workspace ball is given, the
    catch point ``g(T)`` lies in it.

    Returns:
        ``(status, intervals)`` with status ``"ok"``, ``"no_admissible_time"`` or
        ``"unreachable"``.
    """
    _, vv, (gam,), *_ = consts
    vz = vv[2]
    if gam > 0.0:
        lo = max(t_min, vz / gam)
    elif vz <= 0.0:
        lo = t_min
    else:
        return "no_admissible_time", []
    if lo > t_max:
        return "no_admissible_time", []
    if workspace is None:
        return "ok", [(lo, t_max)]
    center, radius = workspace
    parts = _reach_intervals(consts, lo, t_max, center, radius * radius)
    return ("ok", parts) if parts else ("unreachable", [])


_Eval = tuple[float, float, float]  # (T, J(T), dJ/dT)


def _refine_root(f: Callable[[float], _Eval], a: _Eval, b: _Eval, lo: float, hi: float) -> _Eval:
    """Stationary point of J between a and b with slope(a) < 0 <= slope(b).

    Illinois-modified regula falsi (superlinear, always bracketed) on dJ/dT.
    """
    ta, fa = a[0], a[2]
    tb, fb = b[0], b[2]
    side = 0
    best = b
    t_prev = math.inf
    for _ in range(80):
        t = (ta * fb - tb * fa) / (fb - fa)
        if not ta < t < tb:
            t = 0.5 * (ta + tb)
        e = f(t)
        best = e
        fe = e[2]
        if fe < 0.0:
            ta, fa = t, fe
            if side == -1:
                fb *= 0.5
            side = -1
        elif fe > 0.0:
            tb, fb = t, fe
            if side == 1:
                fa *= 0.5
            side = 1
        else:
            break
        if tb - ta <= 1e-13 * tb or abs(t - t_prev) <= 1e-14 * t:
            break
        t_prev = t
    return best


def _scan_interval(
    f: Callable[[float], _Eval], lo: float, hi: float, n_scan: int
) -> tuple[_Eval, str]:
    """Global minimiser of J on [lo, hi]: scan dJ/dT, refine each - to + sign change, and
    compare with the interval ends."""
    if hi - lo <= 1e-12 * max(1.0, hi):
        return f(lo), "lower"
    # denser near lo, where J varies fastest (J ~ T^-5 for small T)
    evals = [f(lo + (hi - lo) * (i / n_scan) ** 2) for i in range(n_scan)] + [f(hi)]
    best, bound = evals[0], "lower"
    if evals[-1][1] < best[1]:
        best, bound = evals[-1], "upper"
    for e0, e1 in itertools.pairwise(evals):
        if e0[2] < 0.0 <= e1[2]:
            cand = _refine_root(f, e0, e1, lo, hi)
            if cand[1] < best[1]:
                best, bound = cand, ""
    return best, bound


def _warm(
    f: Callable[[float], _Eval], window: list[tuple[float, float]], t_guess: float
) -> tuple[_Eval, str] | None:
    """Local solution from a previous catch time; None asks for the global scan.

    Inside a single window interval: secant steps on dJ/dT from the guess until they bracket a
    - to + sign change (a local minimiser), refined and accepted if it beats both interval
    ends; a secant step out of the interval asks for the scan (its extrapolation may have
    jumped over the minimiser). When the guess is outside, on or within 2 % of an end (the
    previous plan caught at a window end, e.g. where the catch point enters the reach ball,
    and the end has moved a little), an end is accepted first if it is a local minimiser
    there (dJ/dT >= 0 at the lower end, <= 0 at the upper) and beats the other end.
    """
    if len(window) != 1:
        return None
    lo, hi = window[0]

    def end() -> tuple[_Eval, str] | None:
        e_lo, e_hi = f(lo), f(hi)
        if e_lo[2] >= 0.0 and e_lo[1] <= e_hi[1]:
            return e_lo, "lower"
        if e_hi[2] <= 0.0 and e_hi[1] <= e_lo[1]:
            return e_hi, "upper"
        return None

    if not lo < t_guess < hi:
        return end()
    if min(t_guess - lo, hi - t_guess) <= 0.02 * t_guess:  # near an end: most likely caught there
        at_end = end()
        if at_end is not None:
            return at_end
    h = 1e-3 * t_guess
    e0 = f(max(t_guess - h, lo))
    e1 = f(min(t_guess + h, hi))
    for _ in range(12):
        if e0[2] < 0.0 <= e1[2]:
            break
        if e1[2] == e0[2]:
            return None
        t2 = e1[0] - e1[2] * (e1[0] - e0[0]) / (e1[2] - e0[2])
        if not lo < t2 < hi:
            return None
        e2 = f(t2)
        # a bracket when the secant step crosses the root, else keep the two latest points
        if e2[2] < 0.0 <= max(e0[2], e1[2]):
            e0, e1 = e2, (e0 if e0[2] >= 0.0 else e1)
        elif e2[2] >= 0.0 > min(e0[2], e1[2]):
            e0, e1 = (e0 if e0[2] < 0.0 else e1), e2
        else:
            e0, e1 = (e1, e2) if e1[0] < e2[0] else (e2, e1)
    else:
        return None
    best = _refine_root(f, e0, e1, lo, hi)
    if best[1] <= f(lo)[1] and best[1] <= f(hi)[1]:
        return best, ""
    return None


def solve_translation(
    alpha: float,
    beta: float,
    p0: Array,
    v0: Array,
    a0: Array,
    consts: tuple[tuple[float, ...], ...],
    t_min: float = 1e-3,
    t_max: float = 3.0,
    workspace: tuple[tuple[float, ...], float] | None = None,
    warm_t_f: float | None = None,
    n_scan: int = 16,
) -> TranslationSolution:
    """The optimal translation with free final time (inputs assumed validated).

    Args:
        alpha, beta: weights, alpha > 0, beta >= 0, alpha + beta = 1.
        p0, v0, a0: tool position [m], velocity [m/s], acceleration [m/s^2] at t = 0 (3,).
        consts: catch-point constants from ``FlightPrediction._catch_target(l_h)``.
        t_min, t_max: time limits [s].
        workspace: ``(center, radius)`` reach ball or None.
        warm_t_f: previous catch time [s] on this plan's clock: refine locally from it (see
            :func:`_warm`), and fall back to the global scan unless the result is a local
            minimiser that beats the window ends (a distinct, better interior minimum would be
            missed: the cold plan is the global one).
        n_scan: grid points per window interval of the global scan.

    Returns:
        A :class:`TranslationSolution` (its status says whether there is a plan).
    """
    k = math.sqrt(beta / alpha)
    pp = (float(p0[0]), float(p0[1]), float(p0[2]))
    vv = (float(v0[0]), float(v0[1]), float(v0[2]))
    aa = (float(a0[0]), float(a0[1]), float(a0[2]))
    status, window = admissible_window(consts, t_min, t_max, workspace)
    count = [0]
    cost_slope = _cost_slope_fn(k, alpha, beta, pp, vv, aa, consts)

    def f(T: float) -> _Eval:
        count[0] += 1
        cost, slope = cost_slope(T)
        return T, cost, slope

    if status != "ok":
        return _solution(status, math.nan, k, alpha, beta, pp, vv, aa, consts, window, "", 0)
    best: _Eval | None = None
    bound = ""
    if warm_t_f is not None and math.isfinite(warm_t_f):
        warm = _warm(f, window, warm_t_f)
        if warm is not None:
            best, bound = warm
    if best is None:
        for lo, hi in window:
            cand, cand_bound = _scan_interval(f, lo, hi, n_scan)
            if best is None or cand[1] < best[1]:
                best, bound = cand, cand_bound
    assert best is not None
    return _solution("ok", best[0], k, alpha, beta, pp, vv, aa, consts, window, bound, count[0])


def _solution(
    status: str,
    T: float,
    k: float,
    alpha: float,
    beta: float,
    pp: tuple[float, ...],
    vv: tuple[float, ...],
    aa: tuple[float, ...],
    consts: tuple[tuple[float, ...], ...],
    window: list[tuple[float, float]],
    bound: str,
    evaluations: int,
) -> TranslationSolution:
    """Assemble the solution at catch time T (coefficients, cost, slope)."""
    coeffs = np.full((3, 6), math.nan)
    cost = slope = math.nan
    regime = 0
    if status == "ok":
        g, dg = _target(consts, T)
        mi = _matrix(k * T)
        regime = 0 if mi[-1] < 0.0 else 1
        cost = slope = 0.0
        for i in range(3):
            c, s, u3, u4, u5 = _axis(T, k, alpha, beta, mi, pp[i], vv[i], aa[i], g[i], dg[i])
            cost += c
            slope += s
            if regime == 0:
                coeffs[i] = (pp[i], vv[i], 0.5 * aa[i], u3 / T**3, u4 / T**4, u5 / T**5)
            else:
                coeffs[i] = (pp[i], vv[i], 0.5 * aa[i], u3 / T**3, u4, u5)
        if not (math.isfinite(cost) and math.isfinite(slope) and np.all(np.isfinite(coeffs))):
            status = "solver_failed"
    return TranslationSolution(
        status=status,
        t_f=T,
        k=k,
        alpha=alpha,
        beta=beta,
        coefficients=coeffs,
        regime=regime,
        cost=cost,
        slope=slope,
        window=tuple(window),
        active_bound=bound,
        evaluations=evaluations,
    )


def initial_jet(
    T: float, alpha: float, beta: float, p0: Array, v0: Array, a0: Array, pf: Array
) -> Array:
    """(p''', p^(4), p^(5)) at t = 0 (3, 3) of the fixed-time extremal to a rest at ``pf``.

    Used as the linearised initial guess of the rotational problem (per axis, the same
    functional without the cross-product terms).
    """
    k = math.sqrt(beta / alpha)
    mi = _matrix(k * T)
    q = mi[-1]
    out = np.empty((3, 3))
    T3 = T**3
    for i in range(3):
        *_, u3, u4, u5 = _axis(
            T, k, alpha, beta, mi, float(p0[i]), float(v0[i]), float(a0[i]), float(pf[i]), 0.0
        )
        if q < 0.0:
            out[:, i] = (6.0 * u3 / T3, u4 / (T3 * T), u5 / (T3 * T * T))
        else:
            out[:, i] = (
                6.0 * u3 / T3 - k**3 * (u4 - q * u5),
                k**4 * (u4 + q * u5),
                k**5 * (q * u5 - u4),
            )
    return out
