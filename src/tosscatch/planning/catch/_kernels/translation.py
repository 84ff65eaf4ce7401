r"""Compiled kernels of the translational catch plan (numba, ``cache=True``; :mod:`..translation`).

The closed-form cost and slope of the free final time (:func:`cost_slope`), its scan and
refinement (:func:`scan_interval`, :func:`refine_root`), the reach intervals of the
admissible window (:func:`reach_intervals`) and the solution's coefficients
(:func:`translation_solution`).

Compilation and caching: see :mod:`tosscatch.planning.catch._kernels`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from tosscatch._validate import Array

__all__ = [
    "axis_solution",
    "axis_solution_matched",
    "catch_target",
    "cost_slope",
    "end_matrix",
    "free_translation",
    "g_functions",
    "reach_intervals",
    "refine_root",
    "scan_interval",
    "solve_free",
    "target_axes",
    "translation_solution",
    "warm_translation",
]

_INV_FACTORIAL = np.array([1.0 / math.factorial(n) for n in range(24)])  # 1/n!


@njit(cache=True)
def g_functions(x: float) -> tuple[float, float, float, float, float]:
    """(G1, ..., G5)(x) for 0 <= x <= 1.5, ``G_j(x) = sum_m x^(2m) / (2m + j)!``: series for
    G4 and G5 (Horner in x^2, truncation < 1e-17 relative for x^2 <= 2.25), then the stable
    recursion ``G_j = 1/j! + x^2 G_(j+2)``."""
    F = _INV_FACTORIAL
    y = x * x
    g4 = F[22]
    g5 = F[23]
    for m in range(20, 2, -2):  # F[20], F[18], ..., F[4] (and the odd ones for G5)
        g4 = F[m] + y * g4
        g5 = F[m + 1] + y * g5
    g3 = F[3] + y * g5
    g2 = F[2] + y * g4
    return 1.0 + y * g3, g2, g3, g4, g5


@njit(cache=True)
def end_matrix(x: float, x_switch: float) -> tuple[float, ...]:
    """Inverse of the 3x3 end-condition matrix (row-major) and (G1, G2, q) for x = k T
    (see ``catch.translation._matrix``; q = -1 marks the G basis, used for x <= x_switch)."""
    if x <= x_switch:
        g1, g2, g3, g4, g5 = g_functions(x)
        q = -1.0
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


@njit(cache=True)
def axis_solution(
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
) -> tuple[float, float, float, float, float, float, float, float]:
    """One axis at fixed T: (cost, slope, u3, u4, u5, p'''(0), p^(4)(0), p^(5)(0)).

    ``mi`` from :func:`end_matrix`; cost and slope by the closed forms of
    ``catch.translation`` (``J = -c d - alpha p'''(0) a0 - (beta a0 - alpha p^(4)(0)) v0``,
    ``dJ/dT = -2 c g' - alpha p'''(T)^2`` with ``c = beta p''' - alpha p^(5)``).
    """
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
    return cost, slope, u3, u4, u5, p3_0, p4_0, p5_0


@njit(cache=True)
def axis_solution_matched(
    T: float,
    k: float,
    alpha: float,
    beta: float,
    mi: tuple[float, ...],
    v0: float,
    a0: float,
    d: float,
    dg: float,
    ddg: float,
    dddg: float,
) -> tuple[float, float, float, float, float, float, float, float]:
    """One axis at fixed T, matched end (``p(T) = g, p'(T) = g', p''(T) = g''``): (cost,
    slope, u3, u4, u5, p'''(0), p^(4)(0), p^(5)(0)); ``d = g(T) - p(0)``.

    Cost and slope by the closed forms of ``catch.translation`` (matched mode): ``J = -c d +
    alpha p'''(T) g'' + (beta g'' - alpha p^(4)(T)) g' - alpha p'''(0) a0 - (beta a0 - alpha
    p^(4)(0)) v0`` and ``dJ/dT = beta g''^2 - alpha p'''(T)^2 + 2 alpha p'''(T) g'''``.
    """
    i11, i12, i13, i21, i22, i23, i31, i32, i33, g1, g2, q = mi
    T2 = T * T
    T3 = T2 * T
    r0 = d - v0 * T - 0.5 * a0 * T2
    r1 = T * (dg - v0 - a0 * T)
    r2 = T2 * (ddg - a0)
    u3 = i11 * r0 + i12 * r1 + i13 * r2
    u4 = i21 * r0 + i22 * r1 + i23 * r2
    u5 = i31 * r0 + i32 * r1 + i33 * r2
    if q < 0.0:
        x = k * T
        p3_0 = 6.0 * u3 / T3
        p4_0 = u4 / (T3 * T)
        p5_0 = u5 / (T3 * T2)
        p3_T = (6.0 * u3 + u4 * g1 + u5 * g2) / T3
        p4_T = (u4 * (1.0 + x * x * g2) + u5 * g1) / (T3 * T)  # cosh x = 1 + x^2 G2(x)
    else:
        k3 = k * k * k
        p3_0 = 6.0 * u3 / T3 - k3 * (u4 - q * u5)
        p4_0 = k3 * k * (u4 + q * u5)
        p5_0 = k3 * k * k * (q * u5 - u4)
        p3_T = 6.0 * u3 / T3 + k3 * (u5 - q * u4)
        p4_T = k3 * k * (q * u4 + u5)
    c = beta * p3_0 - alpha * p5_0
    cost = (
        -c * d
        + alpha * p3_T * ddg
        + (beta * ddg - alpha * p4_T) * dg
        - alpha * p3_0 * a0
        - (beta * a0 - alpha * p4_0) * v0
    )
    slope = beta * ddg * ddg - alpha * p3_T * p3_T + 2.0 * alpha * p3_T * dddg
    return cost, slope, u3, u4, u5, p3_0, p4_0, p5_0


@njit(cache=True)
def _axis(
    T: float,
    k: float,
    alpha: float,
    beta: float,
    mi: tuple[float, ...],
    axes: Array,
    i: int,
    ct: float,
    st: float,
    rate: float,
    matched: bool,
) -> tuple[float, float, float, float, float, float, float, float]:
    """Axis i of the moving catch point (``axes`` as :func:`cost_slope`'s) at fixed T:
    :func:`axis_solution` (stop) or :func:`axis_solution_matched`."""
    c0, vi, nperp, ncross = axes[i, 0], axes[i, 1], axes[i, 2], axes[i, 3]
    v0, a0, gi = axes[i, 4], axes[i, 5], axes[i, 6]
    d = c0 + vi * T - nperp * ct - ncross * st - 0.5 * gi * T * T  # g(T) - p0
    dg = vi - rate * (ncross * ct - nperp * st) - gi * T
    if not matched:
        return axis_solution(T, k, alpha, beta, mi, 0.0, v0, a0, d, dg)
    r2 = rate * rate
    ddg = r2 * (nperp * ct + ncross * st) - gi
    dddg = r2 * rate * (ncross * ct - nperp * st)
    return axis_solution_matched(T, k, alpha, beta, mi, v0, a0, d, dg, ddg, dddg)


@njit(cache=True)
def cost_slope(
    T: float,
    k: float,
    alpha: float,
    beta: float,
    axes: Array,
    rate: float,
    x_switch: float,
    matched: bool,
) -> tuple[float, float]:
    """(J(T), dJ/dT) summed over the three axes for the moving catch point.

    axes: (3, 8) per axis ``(p_d0 - l_h n_par - p0, v_d0, n_perp, n_cross, v0, a0, gamma or
    0, p0)``, so that ``g(T) - p0 = c0 + v T - n_perp cos(rate T) - n_cross sin(rate T) - gamma
    T^2 / 2`` and ``g'(T)`` its derivative (the catch-point constants of the flight);
    ``matched``: the end conditions of the matched catch (else the rest of ``stop``).
    """
    ct = math.cos(rate * T)
    st = math.sin(rate * T)
    mi = end_matrix(k * T, x_switch)
    cost = 0.0
    slope = 0.0
    if matched:  # (a loop of its own: the stop loop below stays as fast as it was)
        for i in range(3):
            # ``matched`` (True here), not a literal: one compiled signature of _axis
            out = _axis(T, k, alpha, beta, mi, axes, i, ct, st, rate, matched)
            cost += out[0]
            slope += out[1]
        return cost, slope
    for i in range(3):
        c0, vi, nperp, ncross = axes[i, 0], axes[i, 1], axes[i, 2], axes[i, 3]
        v0, a0, gi = axes[i, 4], axes[i, 5], axes[i, 6]
        d = c0 + vi * T - nperp * ct - ncross * st - 0.5 * gi * T * T  # g(T) - p0
        dg = vi - rate * (ncross * ct - nperp * st) - gi * T
        out = axis_solution(T, k, alpha, beta, mi, 0.0, v0, a0, d, dg)
        cost += out[0]
        slope += out[1]
    return cost, slope


@njit(cache=True)
def refine_root(
    ta: float,
    ca: float,
    fa: float,
    tb: float,
    cb: float,
    fb: float,
    k: float,
    alpha: float,
    beta: float,
    axes: Array,
    rate: float,
    x_switch: float,
    matched: bool,
) -> tuple[float, float, float, int]:
    """Stationary point of J between ta and tb with slope fa < 0 <= fb: Illinois-modified
    regula falsi on dJ/dT (superlinear, always bracketed).

    Returns:
        ``(T, J(T), dJ/dT(T), evaluations)`` of the last evaluated point.
    """
    side = 0
    best_t, best_c, best_f = tb, cb, fb
    t_prev = math.inf
    count = 0
    for _ in range(80):
        t = (ta * fb - tb * fa) / (fb - fa)
        if not ta < t < tb:
            t = 0.5 * (ta + tb)
        c, fe = cost_slope(t, k, alpha, beta, axes, rate, x_switch, matched)
        count += 1
        best_t, best_c, best_f = t, c, fe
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
    return best_t, best_c, best_f, count


@njit(cache=True)
def scan_interval(
    lo: float,
    hi: float,
    n_scan: int,
    k: float,
    alpha: float,
    beta: float,
    axes: Array,
    rate: float,
    x_switch: float,
    matched: bool,
) -> tuple[float, float, float, int, int]:
    """Global minimiser of J on [lo, hi]: scan dJ/dT on a grid (denser near lo, where J varies
    fastest: J ~ T^-5 for small T), refine each - to + sign change (:func:`refine_root`) and
    compare with the interval ends.

    Returns:
        ``(T, J, dJ/dT, bound, evaluations)``, bound 1 for the lower end, 2 for the upper end,
        0 for an interior minimiser.
    """
    if hi - lo <= 1e-12 * max(1.0, hi):
        c, s = cost_slope(lo, k, alpha, beta, axes, rate, x_switch, matched)
        return lo, c, s, 1, 1
    ts = np.empty(n_scan + 1)
    cs = np.empty(n_scan + 1)
    ss = np.empty(n_scan + 1)
    for i in range(n_scan):
        r = i / n_scan
        ts[i] = lo + (hi - lo) * r * r
    ts[n_scan] = hi
    for i in range(n_scan + 1):
        cs[i], ss[i] = cost_slope(ts[i], k, alpha, beta, axes, rate, x_switch, matched)
    count = n_scan + 1
    best_t, best_c, best_s, bound = ts[0], cs[0], ss[0], 1
    if cs[n_scan] < best_c:
        best_t, best_c, best_s, bound = ts[n_scan], cs[n_scan], ss[n_scan], 2
    for i in range(n_scan):
        if ss[i] < 0.0 <= ss[i + 1]:
            t, c, s, n = refine_root(
                ts[i], cs[i], ss[i], ts[i + 1], cs[i + 1], ss[i + 1],
                k, alpha, beta, axes, rate, x_switch, matched,
            )  # fmt: skip
            count += n
            if c < best_c:
                best_t, best_c, best_s, bound = t, c, s, 0
    return best_t, best_c, best_s, bound, count


@njit(cache=True)
def _inside(
    tgt: Array, gam: float, rate: float, center: Array, r2: float, t: float
) -> float:  # fmt: skip
    """``r2 - |g(t) - center|^2`` of the catch point (see :func:`reach_intervals`)."""
    ct = math.cos(rate * t)
    st = math.sin(rate * t)
    total = r2
    for i in range(3):
        g = tgt[0, i] + tgt[1, i] * t
        if i == 2:
            g -= 0.5 * gam * t * t
        g = g - tgt[2, i] - tgt[3, i] * ct - tgt[4, i] * st
        d = g - center[i]
        total -= d * d
    return total


@njit(cache=True)
def _edge(
    a: float, b: float, fa: float, fb: float,
    tgt: Array, gam: float, rate: float, center: Array, r2: float,
) -> float:  # fmt: skip
    """The sign change of :func:`_inside` in [a, b] (fa, fb of opposite signs) by the Illinois
    method to a bracket of 1e-13 relative: the end of the final bracket on the inside."""
    side = 0
    for _ in range(100):
        if b - a <= 1e-13 * max(1.0, abs(b)):
            break
        m = (a * fb - b * fa) / (fb - fa)
        if not a < m < b:
            m = 0.5 * (a + b)
        fm = _inside(tgt, gam, rate, center, r2, m)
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


@njit(cache=True)
def reach_intervals(
    tgt: Array, gam: float, rate: float, lo: float, hi: float, center: Array, r2: float, n: int
) -> Array:
    """Sub-intervals (m, 2) of [lo, hi] where the catch point is in the ball ``|g(t) -
    center|^2 <= r2``: the sign of ``r2 - |g - center|^2`` on a grid of n + 1 points, each
    sign change refined by the Illinois method (bracketed, superlinear).

    tgt: (5, 3) rows ``p_d0, v_d0, l_h n_par, l_h n_perp, l_h n_cross`` of the catch point
    ``g(t) = p_d0 + v_d0 t - gam t^2 e3 / 2 - n_par - n_perp cos(rate t) - n_cross sin(rate
    t)``.
    """
    out = np.empty((n + 1, 2))
    m = 0
    ts = np.empty(n + 1)
    fs = np.empty(n + 1)
    for j in range(n + 1):
        ts[j] = lo + (hi - lo) * j / n if j < n else hi
        fs[j] = _inside(tgt, gam, rate, center, r2, ts[j])
    inside = fs[0] >= 0.0
    start = lo
    for j in range(n):
        f0, f1 = fs[j], fs[j + 1]
        if f0 < 0.0 <= f1:
            start = _edge(ts[j], ts[j + 1], f0, f1, tgt, gam, rate, center, r2)
            inside = True
        elif f0 >= 0.0 > f1 and inside:
            end = _edge(ts[j], ts[j + 1], f0, f1, tgt, gam, rate, center, r2)
            if end > start:
                out[m, 0] = start
                out[m, 1] = end
                m += 1
            inside = False
    if inside:
        out[m, 0] = start
        out[m, 1] = hi
        m += 1
    return out[:m]


@njit(cache=True)
def translation_solution(
    T: float,
    k: float,
    alpha: float,
    beta: float,
    axes: Array,
    rate: float,
    x_switch: float,
    matched: bool,
) -> tuple[Array, float, float, int, bool]:
    """The solution at catch time T: coefficients (3, 6) of ``{1, t, t^2, t^3, B4, B5}``
    (``B4, B5`` of the regime's basis, see ``catch.translation``), J(T), dJ/dT, the regime
    (0: G basis, 1: exponential basis) and whether all of them are finite.

    axes: (3, 8) as :func:`cost_slope`'s.
    """
    ct = math.cos(rate * T)
    st = math.sin(rate * T)
    mi = end_matrix(k * T, x_switch)
    regime = 0 if mi[11] < 0.0 else 1
    coeffs = np.empty((3, 6))
    cost = 0.0
    slope = 0.0
    T3 = T * T * T
    for i in range(3):
        v0, a0, p0 = axes[i, 4], axes[i, 5], axes[i, 7]
        out = _axis(T, k, alpha, beta, mi, axes, i, ct, st, rate, matched)
        cost += out[0]
        slope += out[1]
        coeffs[i, 0] = p0
        coeffs[i, 1] = v0
        coeffs[i, 2] = 0.5 * a0
        coeffs[i, 3] = out[2] / T3
        if regime == 0:
            coeffs[i, 4] = out[3] / (T3 * T)
            coeffs[i, 5] = out[4] / (T3 * T * T)
        else:
            coeffs[i, 4] = out[3]
            coeffs[i, 5] = out[4]
    finite = math.isfinite(cost) and math.isfinite(slope)
    for i in range(3):
        for j in range(6):
            finite = finite and math.isfinite(coeffs[i, j])
    return coeffs, cost, slope, regime, finite


@njit(cache=True)
def target_axes(p0: Array, v0: Array, a0: Array, target: Array) -> Array:
    """The per-axis constants (3, 8) of :func:`cost_slope` from the tool's p0, v0, a0 (3,) each
    and the catch point's constants ``target`` (16,): ``p_d0, v_d0`` (3 each), gamma, ``l_h
    n_par, l_h n_perp, l_h n_cross`` (3 each) and the precession rate (``CatchTarget``'s
    fields in order)."""
    axes = np.empty((3, 8))
    for i in range(3):
        axes[i, 0] = target[i] - target[7 + i] - p0[i]
        axes[i, 1] = target[3 + i]
        axes[i, 2] = target[10 + i]
        axes[i, 3] = target[13 + i]
        axes[i, 4] = v0[i]
        axes[i, 5] = a0[i]
        axes[i, 6] = target[6] if i == 2 else 0.0
        axes[i, 7] = p0[i]
    return axes


@njit(cache=True)
def catch_target(
    p0: Array,
    v0: Array,
    R0: Array,
    omega0: Array,
    gravity: float,
    a: float,
    c: float,
    l_h: float,
) -> tuple[Any, ...]:
    """The fields of ``catch.flight.CatchTarget`` (nested tuples: ``p0, v0, gravity, l_h
    n_par, l_h n_perp, l_h n_cross, rate``) of the flight ``p0, v0`` (3,), ``R0`` (3, 3),
    ``omega0`` (3,), gravity, inertias ``a`` (x, y) and ``c`` (z), ``l_h`` [m] below the
    centre of mass: the precession ``w = R0 diag(a, a, c) omega0 / a``, its rate ``|w|`` and
    the parts of ``n0 = R0 e3`` along ``u = w / |w|``, normal to it and ``u x n0``
    (``FlightPrediction.catch_target``; the same operations in the same order as its
    plain-float form in ``tests/planning/test_planning_kernels.py``)."""
    n0 = (R0[0, 2], R0[1, 2], R0[2, 2])
    L0, L1, L2 = a * omega0[0], a * omega0[1], c * omega0[2]  # body momentum
    w0 = (R0[0, 0] * L0 + R0[0, 1] * L1 + R0[0, 2] * L2) / a
    w1 = (R0[1, 0] * L0 + R0[1, 1] * L1 + R0[1, 2] * L2) / a
    w2 = (R0[2, 0] * L0 + R0[2, 1] * L1 + R0[2, 2] * L2) / a
    rate = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if rate > 0.0:
        u0, u1, u2 = w0 / rate, w1 / rate, w2 / rate
        un = u0 * n0[0] + u1 * n0[1] + u2 * n0[2]
        par = (u0 * un, u1 * un, u2 * un)
        perp = (n0[0] - par[0], n0[1] - par[1], n0[2] - par[2])
        cross = (u1 * n0[2] - u2 * n0[1], u2 * n0[0] - u0 * n0[2], u0 * n0[1] - u1 * n0[0])
    else:
        par, perp, cross = n0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    return (
        (p0[0], p0[1], p0[2]),
        (v0[0], v0[1], v0[2]),
        gravity,
        (l_h * par[0], l_h * par[1], l_h * par[2]),
        (l_h * perp[0], l_h * perp[1], l_h * perp[2]),
        (l_h * cross[0], l_h * cross[1], l_h * cross[2]),
        rate,
    )


@njit(cache=True)
def free_translation(
    axes: Array, window: Array, n_scan: int, k: float, alpha: float, beta: float,
    rate: float, x_switch: float, matched: bool,
) -> tuple[Array, float, float, float, int, bool, int, int]:  # fmt: skip
    """The free final time's global minimiser over the window's intervals (m, 2) (the lowest J
    of :func:`scan_interval` per interval, the first on a tie) and the solution there
    (:func:`translation_solution`).

    Returns:
        ``(coefficients, T, J, dJ/dT, regime, finite, bound, evaluations)``, bound as
        :func:`scan_interval`'s.
    """
    best_t = best_c = math.nan
    bound = 0
    count = 0
    for j in range(window.shape[0]):
        t, c, _, b, n = scan_interval(
            window[j, 0], window[j, 1], n_scan, k, alpha, beta, axes, rate, x_switch, matched
        )  # fmt: skip
        count += n
        if j == 0 or c < best_c:
            best_t, best_c, bound = t, c, b
    coeffs, cost, slope, regime, finite = translation_solution(
        best_t, k, alpha, beta, axes, rate, x_switch, matched
    )  # fmt: skip
    return coeffs, best_t, cost, slope, regime, finite, bound, count


@njit(cache=True)
def _window_end(
    lo: float, hi: float, k: float, alpha: float, beta: float, axes: Array, rate: float,
    x_switch: float, matched: bool,
) -> tuple[int, float]:  # fmt: skip
    """An interval end that is a local minimiser of J and beats the other end: (1, lo) or
    (2, hi), else (-1, nan) (see :func:`warm_translation`)."""
    c_lo, s_lo = cost_slope(lo, k, alpha, beta, axes, rate, x_switch, matched)
    c_hi, s_hi = cost_slope(hi, k, alpha, beta, axes, rate, x_switch, matched)
    if s_lo >= 0.0 and c_lo <= c_hi:
        return 1, lo
    if s_hi <= 0.0 and c_hi <= c_lo:
        return 2, hi
    return -1, math.nan


@njit(cache=True)
def warm_translation(
    lo: float, hi: float, t_guess: float, k: float, alpha: float, beta: float, axes: Array,
    rate: float, x_switch: float, matched: bool,
) -> tuple[int, float, int]:  # fmt: skip
    """The local minimiser of J on [lo, hi] from a previous catch time: ``(bound, T,
    evaluations)``, bound 0 for an interior minimiser, 1 or 2 for the lower or upper end, -1
    when the global scan must decide.

    Inside the interval: secant steps on dJ/dT from the guess until they bracket a - to +
    sign change (a local minimiser), refined and accepted if it beats both interval ends; a
    secant step out of the interval asks for the scan (its extrapolation may have jumped over
    the minimiser). When the guess is outside, on or within 2 % of an end (the previous plan
    caught at a window end, e.g. where the catch point enters the reach ball, and the end has
    moved a little), an end is accepted first if it is a local minimiser there (dJ/dT >= 0 at
    the lower end, <= 0 at the upper) and beats the other end."""
    if not lo < t_guess < hi:
        code, T = _window_end(lo, hi, k, alpha, beta, axes, rate, x_switch, matched)
        return code, T, 2
    count = 0
    if min(t_guess - lo, hi - t_guess) <= 0.02 * t_guess:  # near an end: most likely there
        code, T = _window_end(lo, hi, k, alpha, beta, axes, rate, x_switch, matched)
        count += 2
        if code > 0:
            return code, T, count
    h = 1e-3 * t_guess
    t0 = max(t_guess - h, lo)
    t1 = min(t_guess + h, hi)
    c0, s0 = cost_slope(t0, k, alpha, beta, axes, rate, x_switch, matched)
    c1, s1 = cost_slope(t1, k, alpha, beta, axes, rate, x_switch, matched)
    count += 2
    bracketed = False
    for _ in range(12):
        if s0 < 0.0 <= s1:
            bracketed = True
            break
        if s1 == s0:
            return -1, math.nan, count
        t2 = t1 - s1 * (t1 - t0) / (s1 - s0)
        if not lo < t2 < hi:
            return -1, math.nan, count
        c2, s2 = cost_slope(t2, k, alpha, beta, axes, rate, x_switch, matched)
        count += 1
        # a bracket when the secant step crosses the root, else keep the two latest points
        if s2 < 0.0 <= max(s0, s1):
            if s0 >= 0.0:
                t1, c1, s1 = t0, c0, s0
            t0, c0, s0 = t2, c2, s2
        elif s2 >= 0.0 > min(s0, s1):
            if s0 >= 0.0:
                t0, c0, s0 = t1, c1, s1
            t1, c1, s1 = t2, c2, s2
        elif t1 < t2:
            t0, c0, s0 = t1, c1, s1
            t1, c1, s1 = t2, c2, s2
        else:
            t0, c0, s0 = t2, c2, s2
    if not bracketed:
        return -1, math.nan, count
    t, c, _, n = refine_root(t0, c0, s0, t1, c1, s1, k, alpha, beta, axes, rate, x_switch, matched)
    count += n
    c_lo, _ = cost_slope(lo, k, alpha, beta, axes, rate, x_switch, matched)
    count += 1
    if c <= c_lo:
        c_hi, _ = cost_slope(hi, k, alpha, beta, axes, rate, x_switch, matched)
        count += 1
        if c <= c_hi:
            return 0, t, count
    return -1, math.nan, count


@njit(cache=True)
def solve_free(
    target: tuple[Any, ...], p0: Array, v0: Array, a0: Array, window: Array, t_min: float,
    t_max: float, t_guess: float, n_scan: int, k: float, alpha: float, beta: float,
    x_switch: float, matched: bool, coefficients: Array,
) -> tuple[int, float, float, float, int, int, int, float]:  # fmt: skip
    """The free final time from the tool's p0, v0, a0 (3,) and the catch point's constants
    ``target`` (``CatchTarget``'s fields as a plain tuple) in one call: :func:`target_axes`,
    then :func:`warm_translation` from ``t_guess`` (a previous catch time; nan for none) when
    the window is one interval, and where that declines (or without a guess)
    :func:`free_translation` over the window's intervals (m, 2), or, when ``window`` has no
    rows (no reach constraint), over the times in [t_min, t_max] at which the dough descends
    (``catch.translation.admissible_window``).

    Returns:
        ``(status, T, J, dJ/dT, regime, bound, evaluations, lo)`` with the coefficients
        written into ``coefficients`` (3, 6) (the caller's array: a returned one costs its
        boxing on every call); status 0 for a finite solution, 1 for a solution that is not
        finite, 2 for no admissible time (then nothing else is set); ``lo`` the lower end of
        the descent window (nan for a given window).
    """
    lo = math.nan
    w = window
    if window.shape[0] == 0:
        vz, gam = target[1][2], target[2]
        if gam > 0.0:
            lo = max(t_min, vz / gam)
        elif vz <= 0.0:
            lo = t_min
        if not lo <= t_max:  # (nan: a rising dough without gravity)
            return 2, math.nan, math.nan, math.nan, 0, 0, 0, lo
        w = np.empty((1, 2))
        w[0, 0] = lo
        w[0, 1] = t_max
    flat = np.empty(17)  # the target's fields in order, as target_axes takes them
    for i in range(3):
        flat[i] = target[0][i]
        flat[3 + i] = target[1][i]
        flat[7 + i] = target[3][i]
        flat[10 + i] = target[4][i]
        flat[13 + i] = target[5][i]
    flat[6] = target[2]
    flat[16] = target[6]
    axes = target_axes(p0, v0, a0, flat)
    rate = target[6]
    bound, T, count = -1, math.nan, 0
    if t_guess == t_guess and w.shape[0] == 1:
        bound, T, count = warm_translation(
            w[0, 0], w[0, 1], t_guess, k, alpha, beta, axes, rate, x_switch, matched
        )  # fmt: skip
    if bound < 0:
        out = free_translation(axes, w, n_scan, k, alpha, beta, rate, x_switch, matched)
        coeffs, T, cost, slope, regime, finite, bound, n = out
        count += n
    else:
        coeffs, cost, slope, regime, finite = translation_solution(
            T, k, alpha, beta, axes, rate, x_switch, matched
        )  # fmt: skip
    for i in range(3):
        for j in range(6):
            coefficients[i, j] = coeffs[i, j]
    return 0 if finite else 1, T, cost, slope, regime, bound, count, lo
