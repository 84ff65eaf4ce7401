r"""Optimal catch translation with free final time, in closed form (Satici Sec. V-B).

Problem. Minimise ``J = int_0^T alpha |p'''|^2 + beta |p''|^2 dt`` (``alpha + beta = 1``,
``alpha > 0``) from the tool's ``p(0) = p0, p'(0) = v0, p''(0) = a0`` to a rest catch
``p(T) = g(T), p'(T) = p''(T) = 0`` (``stop`` mode; the matched catch below) at the catch
point ``g(t) = p_d(t) - l_h n(t)`` (``l_h`` below the dough along its normal ``n = R_d e3``),
with ``T`` free in an admissible window.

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

Matched catch (``matched=True``, the palm moving with the dough at contact). The end
conditions become ``p(T) = g(T), p'(T) = g'(T), p''(T) = g''(T)``: the tool moves with the
dough's material point ``g`` (``l_h`` below the centre of mass along the normal; as ``l_h n``
is fixed in the dough, ``g' = v_d + omega_d x (-l_h n)`` is that point's velocity) to second
order, so that velocity and acceleration relative to the dough are zero at contact (no impact,
and no jump of the contact force). Derived here; the paper treats only the rest catch.

- Fixed T: the same basis and 3x3 end matrix, with the right-hand side ``(g - p0 - v0 T -
  a0 T^2/2, T (g' - v0 - a0 T), T^2 (g'' - a0))``.
- Cost: the same integration by parts with the end terms kept,
  ``J = -c.(g - p0) + alpha p'''(T).g'' + (beta g'' - alpha p^(4)(T)).g'
  - alpha p'''(0).a0 - (beta a0 - alpha p^(4)(0)).v0``.
- Free final time. With the state ``x = (p, p', p'')`` and the value function ``J(x_T, T)`` of
  the fixed-T problem, ``dJ/dx_T = (P1, P2, P3)`` (the momenta above) and ``dJ/dT|x_T =
  -H(T)``. Now all three end states move with T along the target: ``d x_T/dT = (g', g'',
  g''')``, so

      dJ/dT = -H(T) + P1.g' + P2.g'' + P3.g'''.

  At the end ``p' = g'`` and ``p'' = g''``, hence ``H = P1.g' + P2.g'' + P3.p''' - L`` and the
  P1, P2 terms cancel: ``dJ/dT = L(T) - P3.(p''' - g''')`` with ``L(T) = alpha |p'''|^2 +
  beta |g''|^2``, ``P3 = 2 alpha p'''``:

      dJ/dT = beta |g''(T)|^2 - alpha |p'''(T)|^2 + 2 alpha p'''(T).g'''(T).

  The transversality condition ``dJ/dT = 0`` therefore asks for the tool's jerk at contact
  ``alpha |p'''|^2 - 2 alpha p'''.g''' = beta |g''|^2`` (about ``|p'''(T)| = k gamma`` for a
  small ``l_h`` n''' term). The target terms are ``g'' = -gamma e3 - l_h n''`` and ``g''' =
  -l_h n'''`` with ``n' = Omega x n``, ``Omega = pi / a`` constant. The stop mode's formula
  is the special case of end states that do not move (``d x_T / dT = (g', 0, 0)``, ``p' =
  p'' = 0``). Checked in ``tests/planning/test_matched_catch.py``: J against an independent
  fixed-T solution (a 6x6 linear solve in ``{1, t, t^2, t^3, cosh kt, sinh kt}`` and Gauss
  quadrature of the integrand), dJ/dT against finite differences of it, and t_f against
  brute-force minimisation of it over T.

Final time. ``t_f`` is the minimiser of J over the admissible window (see
:func:`admissible_window`): scan dJ/dT on a grid per window interval, refine every - to +
sign change with a safeguarded secant (Illinois) method, compare J at those points and at the
interval ends. Window ends are legitimate minimisers (then dJ/dT != 0 there and
``active_bound`` says which end).

Implementation. The cost and slope, the scan, the refinement, the warm start, the reach
intervals and the assembly of the solution are compiled (:mod:`._kernels.translation`: plain
loops over the formulas above, each checked against a plain-float implementation in the
tests); a free final time is one compiled call from the tool state and the catch target's
constants (:func:`._kernels.translation.solve_free`: the descent window, the warm start, the
scan and the solution; a call's Python and numba's argument handling were most of its time).
This module keeps the problem set-up and the vectorised basis used for sampling and
verification.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tosscatch._validate import Array
from tosscatch.planning.catch._kernels.translation import (
    axis_solution,
    axis_solution_matched,
    cost_slope,
    end_matrix,
    g_functions,
    reach_intervals,
    refine_root,
    scan_interval,
    solve_free,
    target_axes,
    translation_solution,
)
from tosscatch.planning.catch.flight import CatchTarget
from tosscatch.planning.catch.problem import frozen_record

__all__ = [
    "X_SWITCH",
    "TranslationSolution",
    "admissible_window",
    "solve_translation",
    "translation_cost",
]

X_SWITCH = 1.5  # k T above which the exponential basis is used (conditioning, see above)


F = [1.0 / math.factorial(n) for n in range(24)]  # 1/n!


def _matrix(x: float) -> tuple[float, ...]:
    """Inverse of the 3x3 end-condition matrix (row-major) and (G1, G2, q) for x = k T.

    Rows are (value, T velocity, T^2 acceleration) at T of the basis functions 3..5 in the
    scaled unknowns ``u3 = c3 T^3`` and ``u4 = c4 T^4, u5 = c5 T^5`` (G basis, ``q = -1``) or
    ``u4 = c4, u5 = c5`` (exponential basis, ``q = exp(-x)``); the first column is (1, 3, 6)
    and the inverse is explicit (cofactors). Compiled (:func:`._kernels.translation.end_matrix`).
    """
    return end_matrix(x, X_SWITCH)


def _axes(
    p0: tuple[float, ...], v0: tuple[float, ...], a0: tuple[float, ...],
    consts: CatchTarget,
) -> Array:  # fmt: skip
    """Per-axis constants (3, 8) of the compiled cost (:func:`._kernels.translation.cost_slope`):
    ``(p_d0 - l_h n_par - p0, v_d0, n_perp, n_cross, v0, a0, gamma or 0, p0)``, gathered once
    per problem."""
    pp, vv, gam, npar, nperp, ncross, _ = consts
    return np.array(
        [
            (pp[i] - npar[i] - p0[i], vv[i], nperp[i], ncross[i], v0[i], a0[i],
             gam if i == 2 else 0.0, p0[i])
            for i in range(3)
        ]
    )  # fmt: skip


def _target(consts: CatchTarget, t: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Catch point g(t) and g'(t) from :meth:`FlightPrediction.catch_target` constants."""
    pp, vv, gam, npar, nperp, ncross, rate = consts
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
        active_bound: ``"lower"``/``"upper"`` when t_f is a window end, ``"fixed"`` when the
            caller held t_f (a committed catch time), else ``""``.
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
            _, g2, g3, g4, g5 = g_functions(x)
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
        # B4'''' = cosh(kt), ...; B5' = B4, so B5^(j) = B4^(j-1). G as in g_functions.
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
    ddg: Array | None = None,
    dddg: Array | None = None,
    mode: str = "stop",
) -> tuple[float, float]:
    """J(T) and dJ/dT of the optimal transfer to the end point ``g`` at time T.

    Args:
        T: final time [s] > 0.
        alpha, beta: weights (alpha > 0, beta >= 0).
        p0, v0, a0: initial position [m], velocity [m/s], acceleration [m/s^2] (3,).
        g: end point (3,) [m]; dg, ddg, dddg: its velocity (3,) [m/s], acceleration [m/s^2]
            and jerk [m/s^3] (zero if omitted).
        mode: ``"stop"`` (at rest at g) or ``"matched"`` (``p' = g', p'' = g''`` at T).

    Returns:
        (J, dJ/dT), dJ/dT including the motion of the end point (the transversality term).
    """
    k = math.sqrt(beta / alpha)
    dgv = np.zeros(3) if dg is None else np.asarray(dg, dtype=float)
    mi = _matrix(k * T)
    cost = slope = 0.0
    if mode == "matched":
        ddgv = np.zeros(3) if ddg is None else np.asarray(ddg, dtype=float)
        dddgv = np.zeros(3) if dddg is None else np.asarray(dddg, dtype=float)
        for i in range(3):
            c, s, *_ = axis_solution_matched(
                float(T), k, alpha, beta, mi, float(v0[i]), float(a0[i]), float(g[i] - p0[i]),
                float(dgv[i]), float(ddgv[i]), float(dddgv[i]),
            )  # fmt: skip
            cost += c
            slope += s
        return cost, slope
    for i in range(3):
        c, s, *_ = axis_solution(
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
    consts: CatchTarget,
    lo: float,
    hi: float,
    center: tuple[float, ...],
    r2: float,
    n: int = 48,
) -> list[tuple[float, float]]:
    """Sub-intervals of [lo, hi] where |g(t) - center|^2 <= r2.

    The sign of ``r2 - |g - center|^2`` on a grid of n + 1 points, then each sign change
    refined by the Illinois method (bracketed, superlinear) to a bracket of 1e-13 relative
    (compiled: :func:`._kernels.translation.reach_intervals`).
    """
    pp, vv, gam, npar, nperp, ncross, rate = consts
    tgt = np.array([pp, vv, npar, nperp, ncross], dtype=float)
    parts = reach_intervals(
        tgt, float(gam), float(rate), float(lo), float(hi), np.array(center, dtype=float),
        float(r2), n,
    )  # fmt: skip
    return [(float(a), float(b)) for a, b in parts.tolist()]


def admissible_window(
    consts: CatchTarget,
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
    vv, gam = consts.v0, consts.gravity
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


def intersect_intervals(
    a: list[tuple[float, float]], b: tuple[tuple[float, float], ...]
) -> list[tuple[float, float]]:
    """The intersection of two unions of closed intervals (each increasing, disjoint); a
    single point is dropped."""
    out = []
    for lo_a, hi_a in a:
        for lo_b, hi_b in b:
            lo, hi = max(lo_a, lo_b), min(hi_a, hi_b)
            if lo < hi:
                out.append((lo, hi))
    return out


_Eval = tuple[float, float, float]  # (T, J(T), dJ/dT)


_BOUNDS = ("", "lower", "upper")  # bound codes of :func:`._kernels.translation.scan_interval`


class _Cost:
    """T -> (T, J(T), dJ/dT) of one problem (compiled:
    :func:`._kernels.translation.cost_slope`), with the scan and the root refinement of the
    free final time, counting the evaluations."""

    __slots__ = ("args", "count")

    def __init__(
        self, k: float, alpha: float, beta: float, axes: Array, rate: float, matched: bool
    ) -> None:
        self.args = (k, alpha, beta, axes, rate, X_SWITCH, matched)
        self.count = 0

    def __call__(self, T: float) -> _Eval:
        self.count += 1
        cost, slope = cost_slope(T, *self.args)
        return T, cost, slope

    def refine(self, a: _Eval, b: _Eval) -> _Eval:
        """Stationary point of J between a and b with slope(a) < 0 <= slope(b):
        Illinois-modified regula falsi on dJ/dT (superlinear, always bracketed)."""
        t, c, s, n = refine_root(a[0], a[1], a[2], b[0], b[1], b[2], *self.args)
        self.count += n
        return t, c, s

    def scan(self, lo: float, hi: float, n_scan: int) -> tuple[_Eval, str]:
        """Global minimiser of J on [lo, hi]: scan dJ/dT on n_scan + 1 points (denser near lo,
        where J varies fastest: J ~ T^-5 for small T), refine each - to + sign change, and
        compare with the interval ends."""
        t, c, s, bound, n = scan_interval(lo, hi, n_scan, *self.args)
        self.count += n
        return (t, c, s), _BOUNDS[bound]


def solve_translation(
    alpha: float,
    beta: float,
    p0: Array,
    v0: Array,
    a0: Array,
    consts: CatchTarget,
    t_min: float = 1e-3,
    t_max: float = 3.0,
    workspace: tuple[tuple[float, ...], float] | None = None,
    warm_t_f: float | None = None,
    n_scan: int = 16,
    matched: bool = False,
    fixed_t_f: tuple[float, str] | None = None,
    reach: tuple[tuple[float, float], ...] | None = None,
) -> TranslationSolution:
    """The optimal translation with free final time (inputs assumed validated).

    Args:
        alpha, beta: weights, alpha > 0, beta >= 0, alpha + beta = 1.
        p0, v0, a0: tool position [m], velocity [m/s], acceleration [m/s^2] at t = 0 (3,).
        consts: catch-point constants from ``FlightPrediction.catch_target(l_h)``.
        t_min, t_max: time limits [s].
        workspace: ``(center, radius)`` reach ball or None.
        warm_t_f: previous catch time [s] on this plan's clock: refine locally from it (see
            :func:`._kernels.translation.warm_translation`), and fall back to the global scan
            unless the result is a local minimiser that beats the window ends (a distinct,
            better interior minimum would be missed: the cold plan is the global one).
        n_scan: grid points per window interval of the global scan.
        matched: the matched catch's end conditions (``p' = g', p'' = g''`` at t_f; see the
            module docstring), else the rest of ``stop``.
        fixed_t_f: ``(t_f, bound)``: the solution at that catch time (inside the window), with
            ``active_bound`` ``bound`` (the caller's constraint holds it there), no search.
        reach: intervals [s] the catch time must also lie in (the arm's joint reach), or
            None; an empty intersection is ``"unreachable"``.

    Returns:
        A :class:`TranslationSolution` (its status says whether there is a plan).
    """
    k = math.sqrt(beta / alpha)
    target = tuple(consts)  # (a plain tuple: numba types a NamedTuple's fields slowly)
    if type(p0) is _ND and type(v0) is _ND and type(a0) is _ND:  # float arrays: no copies
        p, v, a = (p0, v0, a0) if p0.dtype is v0.dtype is a0.dtype is _F8 else _vectors(p0, v0, a0)
    else:
        p, v, a = _vectors(p0, v0, a0)
    guess = math.nan if warm_t_f is None or not math.isfinite(warm_t_f) else warm_t_f
    if fixed_t_f is None and workspace is None and reach is None:  # the kernel's window
        # the hot path (a replan's translation): one compiled call, the record built here
        coeffs = np.empty((3, 6))
        code, T, cost, slope, regime, bound, n, lo = solve_free(
            target, p, v, a, _NO_WINDOW, t_min, t_max, guess, n_scan, k, alpha, beta,
            X_SWITCH, matched, coeffs,
        )  # fmt: skip
        if code == 2:
            return _solution("no_admissible_time", math.nan, k, alpha, beta, None, [], "", 0)
        record = _new_record(TranslationSolution)  # (frozen_record inlined: a tenth of it)
        _set_dict(record, "__dict__", {
            "status": "solver_failed" if code else "ok", "t_f": T, "k": k, "alpha": alpha,
            "beta": beta, "coefficients": coeffs, "regime": regime, "cost": cost,
            "slope": slope, "window": ((lo, t_max),), "active_bound": _BOUNDS[bound],
            "evaluations": n,
        })  # fmt: skip
        return record
    status, window = admissible_window(consts, t_min, t_max, workspace)
    if status == "ok" and reach is not None:
        window = intersect_intervals(window, reach)
        status = "ok" if window else "unreachable"
    if status != "ok":
        return _solution(status, math.nan, k, alpha, beta, None, window, "", 0)
    if fixed_t_f is None:
        return _compiled(
            target, p, v, a, window, t_min, t_max, guess, n_scan, k, alpha, beta, matched
        )
    f = _Cost(k, alpha, beta, target_axes(p, v, a, _flat_target(consts)), consts.rate, matched)
    return _solution("ok", fixed_t_f[0], k, alpha, beta, f, window, fixed_t_f[1], 0)


def _compiled(
    target: tuple[Any, ...], p: Array, v: Array, a: Array, window: list[tuple[float, float]],
    t_min: float, t_max: float, t_guess: float, n_scan: int, k: float, alpha: float,
    beta: float, matched: bool,
) -> TranslationSolution:  # fmt: skip
    """The free final time over ``window``, warm-started from ``t_guess`` (nan: none), in one
    compiled call (:func:`._kernels.translation.solve_free`)."""
    coeffs = np.empty((3, 6))
    code, T, cost, slope, regime, bound, n, _ = solve_free(
        target, p, v, a, np.array(window, dtype=float), t_min, t_max, t_guess, n_scan, k,
        alpha, beta, X_SWITCH, matched, coeffs,
    )  # fmt: skip
    return frozen_record(TranslationSolution, {
        "status": "solver_failed" if code else "ok", "t_f": T, "k": k, "alpha": alpha,
        "beta": beta, "coefficients": coeffs, "regime": regime, "cost": cost, "slope": slope,
        "window": tuple(window), "active_bound": _BOUNDS[bound], "evaluations": n,
    })  # fmt: skip


def _flat_target(consts: CatchTarget) -> Array:
    """The catch point's constants as one array (17,), in :class:`CatchTarget`'s order."""
    return np.array(
        consts.p0 + consts.v0 + (consts.gravity,) + consts.n_par + consts.n_perp
        + consts.n_cross + (consts.rate,)
    )  # fmt: skip


_NO_WINDOW = np.empty((0, 2))  # solve_free's window argument: the descent window


_F8 = np.dtype(float)
_ND = np.ndarray
_new_record = object.__new__
_set_dict = object.__setattr__


def _vectors(p: Array, v: Array, a: Array) -> tuple[Array, Array, Array]:
    """p, v, a as float arrays (no copy of one already)."""
    return tuple(
        x if type(x) is _ND and x.dtype is _F8 else np.asarray(x, dtype=float) for x in (p, v, a)
    )  # type: ignore[return-value]


def _new_solution(
    status: str, t_f: float, k: float, alpha: float, beta: float, coefficients: Array,
    regime: int, cost: float, slope: float, window: tuple[tuple[float, float], ...],
    active_bound: str, evaluations: int,
) -> TranslationSolution:  # fmt: skip
    """A :class:`TranslationSolution` of the solver's own values
    (:func:`.problem.frozen_record`)."""
    return frozen_record(TranslationSolution, {
        "status": status, "t_f": t_f, "k": k, "alpha": alpha, "beta": beta,
        "coefficients": coefficients, "regime": regime, "cost": cost, "slope": slope,
        "window": window, "active_bound": active_bound, "evaluations": evaluations,
    })  # fmt: skip


def _solution(
    status: str,
    T: float,
    k: float,
    alpha: float,
    beta: float,
    f: _Cost | None,
    window: list[tuple[float, float]],
    bound: str,
    evaluations: int,
) -> TranslationSolution:
    """Assemble the solution at catch time T (coefficients, cost, slope) of the problem of
    ``f`` (compiled: :func:`._kernels.translation.translation_solution`)."""
    coeffs = np.full((3, 6), math.nan)
    cost = slope = math.nan
    regime = 0
    if status == "ok" and f is not None:
        coeffs, cost, slope, regime, finite = translation_solution(T, *f.args)
        if not finite:
            status = "solver_failed"
    return _new_solution(
        status, T, k, alpha, beta, coeffs, regime, cost, slope, tuple(window), bound, evaluations
    )


def stationary_t_f(
    alpha: float,
    beta: float,
    p0: Array,
    v0: Array,
    a0: Array,
    consts: CatchTarget,
    t_min: float,
    t_max: float,
    n_scan: int = 64,
    matched: bool = False,
) -> float:
    """The catch time [s] where J(T) is stationary (a local minimum of lowest J) on [t_min,
    t_max], with the descent and reach constraints of the window left out; nan when dJ/dT has
    no - to + sign change there.

    A scan of dJ/dT on n_scan + 1 points (denser near t_min, as :meth:`_Cost.scan`), each sign
    change refined by the same bracketed root finder as the planner's.
    """
    k = math.sqrt(beta / alpha)
    pp = (float(p0[0]), float(p0[1]), float(p0[2]))
    vv = (float(v0[0]), float(v0[1]), float(v0[2]))
    aa = (float(a0[0]), float(a0[1]), float(a0[2]))
    f = _Cost(k, alpha, beta, _axes(pp, vv, aa, consts), consts.rate, matched)
    grid = [t_min + (t_max - t_min) * (i / n_scan) ** 2 for i in range(n_scan + 1)]
    evals = [f(t) for t in grid]
    best: _Eval | None = None
    for a, b in itertools.pairwise(evals):
        if a[2] < 0.0 <= b[2]:
            root = f.refine(a, b)
            if best is None or root[1] < best[1]:
                best = root
    return math.nan if best is None else best[0]
