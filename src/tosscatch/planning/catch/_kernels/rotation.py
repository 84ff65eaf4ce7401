r"""Compiled kernels of the rotational catch plan (numba, ``cache=True``; see :mod:`..rotation`).

The quadratic system ``X' = L X + S_q (X[ia] * X[ib])`` (20 states; the cost row is filled in
afterwards) has the Taylor recursion

    X_(k+1) = (L X_k + sum_r S_q[row_r, r] sum_(i <= k) X_i[ia_r] X_(k-i)[ib_r]) / (k + 1).

A dual state has K = 9 columns: the nominal solution (column 0) and its derivatives along
the 8 shooting unknowns. Those obey the same recursion with the product rule ``(a b)_j =
a db_j + da_j b`` (the nominal column is the plain product), optionally to a lower Taylor
order than the nominal column (a Jacobian needs less accuracy). :func:`integrate_rotation`
runs the adaptive Taylor integrator (Jorba-Zou step control on the last two coefficients of
the nominal column) from 0 to T entirely in compiled code; :func:`shoot_rotation` is one
evaluation of the shooting map (initial state, integration, end conditions and their
Jacobian), :func:`fill_cost_row` the cost row, :func:`linear_guess` the initial guess.

Compilation and caching: see :mod:`tosscatch.planning.catch._kernels`.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from tosscatch._gauss import solve_in_place
from tosscatch._validate import Array
from tosscatch.lie.fast import cross_xyz
from tosscatch.planning.catch._kernels.dual_sums import dual_sums
from tosscatch.planning.catch._kernels.quaternion import frame_times_quaternion
from tosscatch.planning.catch._kernels.translation import axis_solution, end_matrix

IntArray = npt.NDArray[np.intp]

__all__ = [
    "co_rotating_tilt_jet",
    "end_residual",
    "fill_cost_row",
    "free_axis_jet",
    "integrate_rotation",
    "linear_guess",
    "newton_rotation",
    "shift_unknowns",
    "shoot_rotation",
    "taylor_rotation",
]


@njit(cache=True, fastmath={"contract"})
def _dual_terms(C: Array, k: int, quad: IntArray, quad_coef: Array) -> None:
    """The quadratic terms of order k + 1 of a dual state (all 9 columns) into C[k + 1]: the
    product rule, the 8 derivative columns as one vector (:mod:`.dual_sums`). (A function of
    its own: inlined, it slowed the nominal column's loop of :func:`taylor_rotation`.)"""
    nxt = C[k + 1]
    for r in range(quad.shape[0]):
        row, ia, ib = quad[r, 0], quad[r, 1], quad[r, 2]
        c = quad_coef[r]
        s0, s1, s2, s3, s4, s5, s6, s7, s8 = dual_sums(C, k, ia, ib)
        out = nxt[row]
        out[0] += c * s0
        out[1] += c * s1
        out[2] += c * s2
        out[3] += c * s3
        out[4] += c * s4
        out[5] += c * s5
        out[6] += c * s6
        out[7] += c * s7
        out[8] += c * s8


@njit(cache=True, fastmath={"contract"})
def taylor_rotation(
    X0: Array,
    order: int,
    quad: IntArray,
    quad_coef: Array,
    lin: IntArray,
    lin_coef: Array,
    dual_order: int = -1,
) -> Array:
    """Taylor coefficients (order + 1, N, K) of the solution through X0 (N, K).

    Args:
        X0: state (N, K), K = 1 (the plain solution) or K = 9 (column 0 the nominal solution,
            columns 1..8 its directional derivatives).
        order: Taylor order p.
        quad: (R, 3) int64 rows (state row, factor a, factor b) of the quadratic products.
        quad_coef: (R,) their coefficients.
        lin: (L, 2) int64 rows (state row, state column) of the linear terms.
        lin_coef: (L,) their coefficients.
        dual_order: the derivative columns' Taylor order (<= p; -1: p). Their coefficients
            of order k <= dual_order are those of order p (the recursion of order k needs
            orders below k only), those above are zero; the nominal column keeps order p.

    Fused multiply-adds are allowed (``fastmath={"contract"}``: rounding only, no assumption
    on non-finite values).
    """
    n, K = X0.shape  # K = 1 or 9 (the callers' contract: no message formatting to compile)
    top = order if dual_order < 0 else min(dual_order, order)
    R = quad.shape[0]
    C = np.zeros((order + 1, n, K))
    for s in range(n):  # (element loops: a slice assignment costs seconds of compilation)
        for j in range(K):
            C[0, s, j] = X0[s, j]
    for k in range(order):
        nxt = C[k + 1]
        Kk = K if k < top else 1  # the columns this order fills
        if Kk == 1:
            # four terms side by side, each summed over i in the same order as one at a time:
            # four independent chains of additions instead of one (the same rounding)
            for r0 in range(0, R, 4):
                m = min(4, R - r0)  # (a short last block repeats its last term)
                r1, r2, r3 = r0 + min(1, m - 1), r0 + min(2, m - 1), r0 + min(3, m - 1)
                a0, a1, a2, a3 = quad[r0, 1], quad[r1, 1], quad[r2, 1], quad[r3, 1]
                b0, b1, b2, b3 = quad[r0, 2], quad[r1, 2], quad[r2, 2], quad[r3, 2]
                s0 = s1 = s2 = s3 = 0.0
                for i in range(k + 1):
                    x = C[i, :, 0]
                    y = C[k - i, :, 0]
                    s0 += x[a0] * y[b0]
                    s1 += x[a1] * y[b1]
                    s2 += x[a2] * y[b2]
                    s3 += x[a3] * y[b3]
                sums = (s0, s1, s2, s3)
                for j in range(m):
                    nxt[quad[r0 + j, 0], 0] += quad_coef[r0 + j] * sums[j]
        if Kk > 1:
            _dual_terms(C, k, quad, quad_coef)
        for r in range(lin.shape[0]):
            row, col = lin[r, 0], lin[r, 1]
            c = lin_coef[r]
            for j in range(Kk):
                nxt[row, j] += c * C[k, col, j]
        inv = 1.0 / (k + 1)
        for s in range(n):
            for j in range(Kk):
                nxt[s, j] *= inv
    return C


_BLOCKS = (0, 3, 6, 9, 12, 15, 19)  # w, a, b, y, m, q (the cost row 19 is not integrated)


@njit(cache=True)
def _step_size(C: Array, eps: float, T: float) -> float:
    """Jorba-Zou step from the last two Taylor coefficients of the nominal column, block by
    block (w, a, b, y, m, q, and the squares that feed the cost row).

    Each block's error is controlled relative to its own size over the horizon, ``max(|C_0|,
    |C_1| T, |C_2| T^2)`` (which stays meaningful where the block passes through zero, as w
    does at T). One scale for the whole state let a block much smaller than the unit
    quaternion (a rotation of 1e-5 rad) be integrated to an absolute 1e-12, a relative 1e-6.
    A block that is identically zero sets no limit. The cost row, filled in afterwards from
    ``|a|^2`` and ``|b|^2``, varies twice as fast as a and b (``exp(2 k t)`` against ``exp(k
    t)``), so the series of ``|a|^2 + |b|^2`` limits the step too.
    """
    p = C.shape[0] - 1
    h = math.inf
    for b in range(len(_BLOCKS) + 1):
        ck0 = ck1 = 0.0  # the block's last two coefficients (scalars: no array per block)
        scale = 0.0
        if b < len(_BLOCKS) - 1:
            lo, hi = _BLOCKS[b], _BLOCKS[b + 1]
            Tk = 1.0
            for k in range(3):
                for s in range(lo, hi):
                    scale = max(scale, abs(C[k, s, 0]) * Tk)
                Tk *= T
            for s in range(lo, hi):
                ck0 = max(ck0, abs(C[p - 1, s, 0]))
            for s in range(lo, hi):
                ck1 = max(ck1, abs(C[p, s, 0]))
        elif b == len(_BLOCKS) - 1:  # coefficients k + 1 of |a|^2 + |b|^2 (Cauchy products)
            Tk = T
            for j, k in enumerate((0, 1, p - 1, p)):
                total = 0.0
                for i in range(k + 1):
                    for s in range(3, 9):
                        total += C[i, s, 0] * C[k - i, s, 0]
                total = abs(total) / (k + 1)
                if j < 2:
                    scale = max(scale, total * Tk)
                    Tk *= T
                elif j == 2:
                    ck0 = total
                else:
                    ck1 = total
        else:
            break
        if scale == 0.0:
            continue
        top = p if b == len(_BLOCKS) - 1 else p - 1  # the squares' pair is of order p, p + 1
        ck = ck0 / scale
        if ck > 0.0:
            h = min(h, (eps / ck) ** (1.0 / top))
        ck = ck1 / scale
        if ck > 0.0:
            h = min(h, (eps / ck) ** (1.0 / (top + 1)))
    return h


@njit(cache=True)
def integrate_rotation(
    X0: Array,
    T: float,
    eps: float,
    order: int,
    max_steps: int,
    quad: IntArray,
    quad_coef: Array,
    lin: IntArray,
    lin_coef: Array,
    dual_order: int = -1,
) -> tuple[int, Array, Array, Array, Array]:
    """Adaptive Taylor integration of X0 (N, K) from 0 to T (``dual_order``: the derivative
    columns' Taylor order, see :func:`taylor_rotation`; the step is the nominal column's).

    Returns:
        ``(steps, t, h, C, X_end)``: the number of steps S (0 when the step budget is
        exhausted or a value is not finite), the step starts and lengths (S,), the Taylor
        coefficients of the nominal column per step (S, order + 1, N) and the end state
        (N, K).
    """
    n, K = X0.shape
    top = order if dual_order < 0 else min(dual_order, order)  # the derivative columns' order
    cap = min(max_steps, 16)  # step records, doubled when full (not max_steps up front)
    ts = np.empty(cap)
    hs = np.empty(cap)
    Cs = np.empty((cap, order + 1, n))
    X = X0.copy()
    t = 0.0
    for step in range(max_steps):
        C = taylor_rotation(X, order, quad, quad_coef, lin, lin_coef, dual_order)
        h = min(_step_size(C, eps, T), T - t)
        if not (0.0 < h < math.inf):
            break
        if step == cap:
            cap = min(2 * cap, max_steps)
            ts, hs, Cs = _grown(ts, cap), _grown(hs, cap), _grown_coefficients(Cs, cap)
        ts[step] = t
        hs[step] = h
        for k in range(order + 1):
            for s in range(n):
                Cs[step, k, s] = C[k, s, 0]
        # X(t + h) = sum_k h^k C_k (Horner; a derivative column's coefficients above its
        # order are zero, so its Horner starts there: the same sum)
        total = 0.0
        for s in range(n):
            for j in range(K):
                start = order if j == 0 else top
                v = C[start, s, j]
                for k in range(start - 1, -1, -1):
                    v = v * h + C[k, s, j]
                X[s, j] = v
                total += v
        if not math.isfinite(total):  # inf or nan when any entry is (or overflows)
            break
        t += h
        if t >= T * (1.0 - 1e-15):
            m = step + 1
            return m, ts[:m].copy(), hs[:m].copy(), Cs[:m].copy(), X
    return 0, ts[:0].copy(), hs[:0].copy(), Cs[:0].copy(), X


@njit(cache=True)
def _grown(a: Array, cap: int) -> Array:
    """The step records a (S,) enlarged to cap rows, the S rows kept (element loops: no
    slice assignment to compile)."""
    out = np.empty(cap)
    for i in range(a.shape[0]):
        out[i] = a[i]
    return out


@njit(cache=True)
def _grown_coefficients(a: Array, cap: int) -> Array:
    """The per-step coefficients a (S, p + 1, N) enlarged to cap steps, the S kept."""
    out = np.empty((cap, a.shape[1], a.shape[2]))
    for i in range(a.shape[0]):
        for k in range(a.shape[1]):
            for s in range(a.shape[2]):
                out[i, k, s] = a[i, k, s]
    return out


@njit(cache=True)
def end_residual(
    X: Array, T: float, q0: Array, e1: Array, e2: Array, w_end: Array
) -> tuple[Array, Array]:
    """Scaled end conditions F (8,) of the shooting map and dF/dX . X[:, 1:] (8, K - 1).

    ``F = (T (w(T) - w_end), T^2 a(T), chart e1 . z, chart e2 . z)`` (``w_end`` (3,) the end
    angular velocity, body: zero to stop, the dough's spin about e3 to match) with the states
    X (20, K) at T
    (quaternion q in rows 15..18): ``z = N(q) / |q|^2`` is the third column of the rotation of
    q (the body z-axis at T in the frame at 0), ``N = (2 (qx qz + qw qy), 2 (qy qz - qw qx),
    qw^2 - qx^2 - qy^2 + qz^2)``, and the chart factor ``2 / (1 + q0 . z)`` (stereographic
    chart from -q0) makes the residual vanish only at ``z = q0``, not at the anti-aligned
    ``-q0``. The derivative is forward mode on these formulas (``dz = (dN - z d|q|^2) /
    |q|^2``, ``d chart = -chart (q0 . dz) / (1 + q0 . z)``): exact to rounding.
    """
    K = X.shape[1]
    F = np.empty(8)
    J = np.empty((8, K - 1))
    T2 = T * T
    for i in range(3):
        F[i] = T * (X[i, 0] - w_end[i])
        F[3 + i] = T2 * X[3 + i, 0]
        for j in range(1, K):
            J[i, j - 1] = T * X[i, j]
            J[3 + i, j - 1] = T2 * X[3 + i, j]
    qw, qx, qy, qz = X[15, 0], X[16, 0], X[17, 0], X[18, 0]
    s = qw * qw + qx * qx + qy * qy + qz * qz
    z0 = 2.0 * (qx * qz + qw * qy) / s
    z1 = 2.0 * (qy * qz - qw * qx) / s
    z2 = (qw * qw - qx * qx - qy * qy + qz * qz) / s
    den = 1.0 + q0[0] * z0 + q0[1] * z1 + q0[2] * z2
    chart = 2.0 / den
    t1 = e1[0] * z0 + e1[1] * z1 + e1[2] * z2
    t2 = e2[0] * z0 + e2[1] * z1 + e2[2] * z2
    F[6] = chart * t1
    F[7] = chart * t2
    for j in range(1, K):
        dw, dx, dy, dz = X[15, j], X[16, j], X[17, j], X[18, j]
        ds = 2.0 * (qw * dw + qx * dx + qy * dy + qz * dz)
        dz0 = (2.0 * (dx * qz + qx * dz + dw * qy + qw * dy) - z0 * ds) / s
        dz1 = (2.0 * (dy * qz + qy * dz - dw * qx - qw * dx) - z1 * ds) / s
        dz2 = (2.0 * (qw * dw - qx * dx - qy * dy + qz * dz) - z2 * ds) / s
        dchart = -chart * (q0[0] * dz0 + q0[1] * dz1 + q0[2] * dz2) / den
        J[6, j - 1] = dchart * t1 + chart * (e1[0] * dz0 + e1[1] * dz1 + e1[2] * dz2)
        J[7, j - 1] = dchart * t2 + chart * (e2[0] * dz0 + e2[1] * dz1 + e2[2] * dz2)
    return F, J


@njit(cache=True)
def shoot_rotation(
    u: Array,
    w0: Array,
    dw0: Array,
    q0: Array,
    e1: Array,
    e2: Array,
    w_end: Array,
    T: float,
    eps: float,
    jacobian: bool,
    order: int,
    max_steps: int,
    quad: IntArray,
    quad_coef: Array,
    lin: IntArray,
    lin_coef: Array,
    dual_order: int = -1,
) -> tuple[int, Array, Array, Array, Array, Array, Array]:
    """One evaluation of the shooting map at the unknowns u = (b0, y0, s1, s2) (8,).

    The initial state ``(w0, w0', b0, y0, s1 e1 + s2 e2, q = 1, J = 0)`` (with its derivatives
    along u as 8 more columns when ``jacobian``), integrated to T
    (:func:`integrate_rotation`), and the end conditions (:func:`end_residual`).

    Returns:
        ``(steps, t, h, C, X_end, F, dF/du)`` (steps = 0: the integration failed; dF/du is
        (8, 0) without ``jacobian``).
    """
    K = 9 if jacobian else 1
    X0 = np.zeros((20, K))
    for i in range(3):
        X0[i, 0] = w0[i]
        X0[3 + i, 0] = dw0[i]
        X0[6 + i, 0] = u[i]
        X0[9 + i, 0] = u[3 + i]
        X0[12 + i, 0] = u[6] * e1[i] + u[7] * e2[i]
    X0[15, 0] = 1.0
    if jacobian:  # d X0 / d u
        for i in range(3):
            X0[6 + i, 1 + i] = 1.0
            X0[9 + i, 4 + i] = 1.0
            X0[12 + i, 7] = e1[i]
            X0[12 + i, 8] = e2[i]
    steps, ts, hs, Cs, X = integrate_rotation(
        X0, T, eps, order, max_steps, quad, quad_coef, lin, lin_coef, dual_order
    )
    if steps == 0:
        F = np.empty(8)
        for i in range(8):
            F[i] = np.nan
        return steps, ts, hs, Cs, X, F, np.zeros((8, K - 1))
    F, J = end_residual(X, T, q0, e1, e2, w_end)
    return steps, ts, hs, Cs, X, F, J


@njit(cache=True)
def fill_cost_row(C: Array, h: Array, alpha: float, beta: float, a0: int, b0: int, j: int) -> float:
    """Fill the cost row ``J' = alpha |b|^2 + beta |a|^2`` of the Taylor coefficients; J(T).

    C: (S, p + 1, N) per-step coefficients with ``a`` in rows a0..a0+2, ``b`` in b0..b0+2 and
    the cost in row j (overwritten); h: (S,) step lengths. Order k + 1 of ``J`` is the
    truncated Cauchy product ``sum_(i + l = k) (alpha b_i . b_l + beta a_i . a_l) / (k + 1)``
    (what the recursion would form), order 0 the cost accumulated over the previous steps.
    """
    S, p1, _ = C.shape
    total = 0.0
    for s in range(S):
        C[s, 0, j] = total
        incr = 0.0
        hk = 1.0
        for k in range(p1 - 1):
            acc = 0.0
            for i in range(k + 1):
                m = k - i
                for c in range(3):
                    acc += alpha * C[s, i, b0 + c] * C[s, m, b0 + c]
                    acc += beta * C[s, i, a0 + c] * C[s, m, a0 + c]
            C[s, k + 1, j] = acc / (k + 1)
            hk *= h[s]
            incr += hk * C[s, k + 1, j]
        total += incr
    return total


@njit(cache=True)
def free_axis_jet(
    T: float, k: float, w0: float, w1: float, w_end: float = 0.0
) -> tuple[float, float, float]:
    """(w''(0), w'''(0), w''''(0)) of one axis whose end angle is free: w(0) = w0,
    w'(0) = w1, w(T) = w_end, w'(T) = 0 and the natural condition ``beta w'' = alpha w''''``
    (k^2 = beta / alpha; ``c = 0`` in the translation's notation).

    ``w = w0 + w1 t + c2 g2(t) + c3 g3(t)`` with ``g2 = (cosh kt - 1) / k^2`` and ``g3 =
    (sinh kt - kt) / k^3`` (t^2/2 and t^3/6 as k -> 0). With ``x = kT``, ``C2 = c2 T^2`` and
    ``C3 = c3 T^3`` the end conditions read ``G2 C2 + G3 C3 = -(w0 + w1 T)`` and ``S1 C2 + G2
    C3 = -w1 T``, where ``G2 = (cosh x - 1) / x^2``, ``G3 = (sinh x - x) / x^3``, ``S1 = sinh x
    / x`` and the determinant is ``G2^2 - G3 S1 = (x sinh x - 2 cosh x + 2) / x^4``. Below
    x = 1 the four are summed as series (the closed forms cancel there); ``w'''' = k^2 w''``.
    """
    x = k * T
    x2 = x * x
    if x < 1.0:
        G2 = 0.0
        G3 = 0.0
        S1 = 1.0
        det = 0.0
        xn = 1.0  # x^(2n - 2)
        xd = 1.0 / x2 if x2 > 0.0 else 0.0  # x^(2n - 4) (its n = 1 term has weight 0)
        f = 1.0  # (2n - 1)!
        for n in range(1, 12):
            f2 = f * (2 * n)  # (2n)!
            f3 = f2 * (2 * n + 1)  # (2n + 1)!
            G2 += xn / f2
            G3 += xn / f3
            S1 += xn * x2 / f3
            if n >= 2:
                det += (2 * n - 2) * xd / f2
            xd = xn
            xn *= x2
            f = f3
    else:
        ch = math.cosh(x)
        sh = math.sinh(x)
        G2 = (ch - 1.0) / x2
        G3 = (sh - x) / (x2 * x)
        S1 = sh / x
        det = (x * sh - 2.0 * ch + 2.0) / (x2 * x2)
    r0 = -(w0 + w1 * T)
    if w_end != 0.0:  # (kept apart: the rest end's arithmetic stays as it was)
        r0 = r0 + w_end
    r1 = -w1 * T
    c2 = (r0 * G2 - G3 * r1) / det / (T * T)
    c3 = (G2 * r1 - S1 * r0) / det / (T * T * T)
    return c2, c3, k * k * c2


@njit(cache=True)
def co_rotating_tilt_jet(
    T: float,
    k: float,
    alpha: float,
    beta: float,
    mi: tuple[float, ...],
    w0: Array,
    dw0: Array,
    tilt: tuple[float, float],
    wz: tuple[float, float, float, float, float],
) -> Array:
    """(w'', w''', w'''') (3, 2) at 0 of the body tilt rates of a tool whose yaw rate follows
    ``wz = (w_z, w_z', ..., w_z'''')(0)`` while it tilts by ``tilt`` (x, y of the rotation vector).

    The tilt is planned per axis in a frame that does not turn with the yaw (``nu(t)``, the
    translation's closed form from ``nu(0) = w_xy(0)``, ``nu'(0) = w_xy'(0) + w_z J w_xy(0)``
    to rest at ``tilt``), and seen in the body frame, turned by the yaw angle ``psi`` with
    ``psi' = w_z``: ``w_xy(t) = Rz(-psi(t)) nu(t)`` (``J`` the quarter turn). Without this the
    guess of a tool that spins up (a matched catch: to 49 rad/s) plans the tilt in a frame
    that turns by about ten radians over the catch. Taylor series to order 4: ``psi_j`` from
    the yaw jet, ``cos psi, sin psi`` by ``c' = -s psi'``, ``s' = c psi'``, then the product.
    """
    nu1 = (dw0[0] - wz[0] * w0[1], dw0[1] + wz[0] * w0[0])  # nu' = w' + w_z J w
    nu = np.zeros((5, 2))  # Taylor coefficients nu^(j)(0) / j!
    fact = (1.0, 1.0, 2.0, 6.0, 24.0)
    for i in range(2):
        out = axis_solution(T, k, alpha, beta, mi, 0.0, w0[i], nu1[i], tilt[i], 0.0)
        nu[0, i], nu[1, i] = w0[i], nu1[i]
        nu[2, i], nu[3, i], nu[4, i] = out[5] / 2.0, out[6] / 6.0, out[7] / 24.0
    p = np.zeros(5)  # psi_j, psi(0) = 0; psi^(j) = w_z^(j - 1)
    for j in range(1, 5):
        p[j] = wz[j - 1] / fact[j]
    c = np.zeros(5)
    s = np.zeros(5)
    c[0] = 1.0
    for n in range(1, 5):  # n c_n = -sum j psi_j s_(n-j), n s_n = sum j psi_j c_(n-j)
        for j in range(1, n + 1):
            c[n] -= j * p[j] * s[n - j] / n
            s[n] += j * p[j] * c[n - j] / n
    out2 = np.zeros((3, 2))
    for n in range(2, 5):
        wx = 0.0
        wy = 0.0
        for j in range(n + 1):  # Rz(-psi) nu = (c nu_x + s nu_y, -s nu_x + c nu_y)
            wx += c[j] * nu[n - j, 0] + s[j] * nu[n - j, 1]
            wy += c[j] * nu[n - j, 1] - s[j] * nu[n - j, 0]
        out2[n - 2, 0] = wx * fact[n]
        out2[n - 2, 1] = wy * fact[n]
    return out2


@njit(cache=True)
def linear_guess(
    q0: Array, w0: Array, dw0: Array, e1: Array, e2: Array, T: float, alpha: float, beta: float,
    x_switch: float, w_end_z: float = 0.0,
) -> Array:  # fmt: skip
    """Shooting unknowns (b0, y0, s1, s2) (8,) from the linearised rotation problem.

    The same functional per axis of the rotation vector. Its x and y components go from 0 to
    those of ``angle(e3, q0) axis`` (the translation's closed form, :func:`axis_solution`,
    with the jet ``w'' .. w''''`` at 0); the z component, the yaw about the normal, has a free
    end (its rate ``w_end_z`` at T) and its natural condition (:func:`free_axis_jet`), so that
    a spinning tool is guessed
    to spin down, not to unwind its yaw (which the linearisation used to ask for: the source
    of most cold-start failures at 50 rad/s). A tool that must spin up (``w_end_z != 0``, a
    matched catch) gets its tilt planned in a frame that does not turn with the yaw
    (:func:`co_rotating_tilt_jet`). The jet is mapped to ``b = w'' + w x w' / 2``,
    ``y = beta w' - alpha D(b)`` and ``m = z`` by their definitions (see ``catch.rotation``).
    """
    c = min(max(q0[2], -1.0), 1.0)
    s = math.sqrt(q0[0] * q0[0] + q0[1] * q0[1])  # |e3 x q0|, e3 x q0 = (-q0y, q0x, 0)
    angle = math.atan2(s, c)
    ax = (-q0[1] / s, q0[0] / s, 0.0) if s > 1e-12 else (1.0, 0.0, 0.0)
    k = math.sqrt(beta / alpha)
    mi = end_matrix(k * T, x_switch)
    w2 = np.empty(3)
    w3 = np.empty(3)
    w4 = np.empty(3)
    w2[2], w3[2], w4[2] = free_axis_jet(T, k, w0[2], dw0[2], w_end_z)
    if w_end_z == 0.0:
        for i in range(2):
            out = axis_solution(T, k, alpha, beta, mi, 0.0, w0[i], dw0[i], angle * ax[i], 0.0)
            w2[i], w3[i], w4[i] = out[5], out[6], out[7]
    else:  # a tool that spins up: the tilt planned in a frame that does not turn with it
        wz = (w0[2], dw0[2], w2[2], w3[2], w4[2])
        jet = co_rotating_tilt_jet(
            T, k, alpha, beta, mi, w0, dw0, (angle * ax[0], angle * ax[1]), wz
        )  # fmt: skip
        for i in range(2):
            w2[i], w3[i], w4[i] = jet[0, i], jet[1, i], jet[2, i]
    u = np.empty(8)
    m0 = np.empty(3)
    w = (w0[0], w0[1], w0[2])
    w1 = (dw0[0], dw0[1], dw0[2])
    v2 = (w2[0], w2[1], w2[2])
    v3 = (w3[0], w3[1], w3[2])
    ww1 = cross_xyz(*w, *w1)
    ww2 = cross_xyz(*w, *v2)
    w_ww1 = cross_xyz(*w, *ww1)
    w_ww2 = cross_xyz(*w, *ww2)
    ww3 = cross_xyz(*w, *v3)
    w1w2 = cross_xyz(*w1, *v2)
    w1_ww1 = cross_xyz(*w1, *ww1)
    for i in range(3):
        u[i] = v2[i] + 0.5 * ww1[i]  # b0 = w'' + w x w' / 2
        Db = v3[i] + ww2[i] + 0.25 * w_ww1[i]
        u[3 + i] = beta * w1[i] - alpha * Db  # y0 = beta w' - alpha D(b)
        m0[i] = -beta * v2[i] + alpha * (
            w4[i] + ww3[i] + 1.5 * w1w2[i] + 0.5 * w1_ww1[i] + 0.25 * w_ww2[i]
        )
    u[6] = e1[0] * m0[0] + e1[1] * m0[1] + e1[2] * m0[2]
    u[7] = e2[0] * m0[0] + e2[1] * m0[1] + e2[2] * m0[2]
    return u


@njit(cache=True)
def _plane_basis(q0: Array) -> tuple[Array, Array]:
    """(e1, e2): an orthonormal basis of the plane normal to the unit vector q0 (the shooting
    problem's, ``catch.rotation_shooting.shooting_problem``)."""
    h = (0.0, 0.0, 1.0) if abs(q0[2]) < 0.9 else (1.0, 0.0, 0.0)
    e1 = np.empty(3)
    e1[0], e1[1], e1[2] = cross_xyz(q0[0], q0[1], q0[2], h[0], h[1], h[2])
    s = math.sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2])
    for i in range(3):
        e1[i] /= s
    e2 = np.empty(3)
    e2[0], e2[1], e2[2] = cross_xyz(q0[0], q0[1], q0[2], e1[0], e1[1], e1[2])
    return e1, e2


@njit(cache=True)
def shift_unknowns(
    C: Array, tau: float, frames: Array, n_prev: Array, T_rest: float, w_end_z_prev: float,
    q0: Array, w0: Array, dw0: Array, e1: Array, e2: Array, T: float, alpha: float,
    beta: float, x_switch: float, w_end_z: float,
) -> Array:  # fmt: skip
    """Warm-start unknowns (8,) of a new problem from a previous solution (see
    ``catch.rotation.shifted_unknowns``): ``u = u_prev(elapsed) + lin(new) - lin(rest)``.

    Args:
        C: the previous solution's Taylor coefficients (p + 1, 20) of the step holding
            ``elapsed``, tau = elapsed minus that step's start [s].
        frames: (18,) the previous problem's R0, then the new one's (row-major each).
        n_prev: the previous target normal (3,), world; T_rest: its catch time minus
            ``elapsed`` [s]; w_end_z_prev: its end rate about the tool's z-axis [rad/s].
        q0, w0, dw0, e1, e2, T, w_end_z: the new shooting problem's (``ShootingProblem``).
    """
    p1, n = C.shape
    X = np.zeros(n)
    tk = 1.0
    for k in range(p1):  # X(tau) = sum_k tau^k C_k
        for s in range(n):
            X[s] += tk * C[k, s]
        tk *= tau
    R_el = frame_times_quaternion(frames, X)  # the previous plan's rotation at elapsed
    # the remainder's problem, from the plan's own (valid) state at elapsed
    q_old = np.zeros(3)
    for i in range(3):
        for m in range(3):
            q_old[i] += R_el[m, i] * n_prev[m]
    qn = math.sqrt(q_old[0] * q_old[0] + q_old[1] * q_old[1] + q_old[2] * q_old[2])
    for i in range(3):
        q_old[i] /= qn
    e1_old, e2_old = _plane_basis(q_old)
    lin_old = linear_guess(
        q_old, X[0:3].copy(), X[3:6].copy(), e1_old, e2_old, T_rest, alpha, beta, x_switch,
        w_end_z_prev,
    )  # fmt: skip
    lin_new = linear_guess(q0, w0, dw0, e1, e2, T, alpha, beta, x_switch, w_end_z)
    R_rel = np.zeros((3, 3))  # previous body frame at elapsed to the new one: R0_new^T R_el
    for i in range(3):
        for j in range(3):
            for m in range(3):
                R_rel[i, j] += frames[9 + 3 * m + i] * R_el[m, j]
    d_b = np.empty(3)
    d_y = np.empty(3)
    d_m = np.empty(3)
    for i in range(3):
        d_b[i] = X[6 + i] - lin_old[i]
        d_y[i] = X[9 + i] - lin_old[3 + i]
        d_m[i] = X[12 + i] - lin_old[6] * e1_old[i] - lin_old[7] * e2_old[i]
    u = np.empty(8)
    m_new = np.empty(3)
    for i in range(3):
        b = 0.0
        yy = 0.0
        mm = 0.0
        for j in range(3):
            b += R_rel[i, j] * d_b[j]
            yy += R_rel[i, j] * d_y[j]
            mm += R_rel[i, j] * d_m[j]
        u[i] = b + lin_new[i]
        u[3 + i] = yy + lin_new[3 + i]
        m_new[i] = mm + lin_new[6] * e1[i] + lin_new[7] * e2[i]
    u[6] = e1[0] * m_new[0] + e1[1] * m_new[1] + e1[2] * m_new[2]
    u[7] = e2[0] * m_new[0] + e2[1] * m_new[1] + e2[2] * m_new[2]
    return u


@njit(cache=True)
def _lu_solve(A: Array, b: Array) -> tuple[Array, bool]:
    """x with ``A x = b`` (n x n) by :func:`tosscatch._gauss.solve_in_place` on copies
    (LAPACK dgesv's partial pivoting, unblocked); False when a pivot is exactly zero."""
    X = np.empty((b.shape[0], 1))
    X[:, 0] = b
    ok = solve_in_place(A.copy(), X)
    return X[:, 0].copy(), ok


@njit(cache=True)
def _step(J: Array, F: Array) -> Array:
    """The Newton step ``-J^-1 F``; for an exactly singular J the least-squares step of the
    slightly regularised normal equations ``(J^T J + 1e-14 tr(J^T J) I) du = -J^T F``."""
    n = F.shape[0]
    rhs = np.empty(n)
    for i in range(n):
        rhs[i] = -F[i]
    du, ok = _lu_solve(J, rhs)
    if ok:
        return du
    N = np.zeros((n, n))  # J^T J and J^T rhs (element loops: no BLAS to compile)
    g = np.zeros(n)
    for i in range(n):
        for j in range(n):
            for m in range(n):
                N[i, j] += J[m, i] * J[m, j]
            g[i] += J[j, i] * rhs[j]
    tr = 0.0
    for i in range(n):
        tr += N[i, i]
    for i in range(n):
        N[i, i] += 1e-14 * tr if tr > 0.0 else 1e-300
    du, _ = _lu_solve(N, g)
    return du


@njit(cache=True)
def _max_abs(F: Array) -> float:
    """max |F| (nan when any entry is nan, as numpy's)."""
    r = 0.0
    for f in F:
        if f != f:
            return math.nan
        r = max(r, abs(f))
    return r


@njit(cache=True)
def _shoot(
    u: Array, P: tuple, eps: float, jacobian: bool, tab: tuple
) -> tuple[int, Array, Array, Array, Array, Array, Array]:  # fmt: skip
    """:func:`shoot_rotation` with the problem ``P = (w0, dw0, q0, e1, e2, w_end, T)`` and
    the table ``tab = (order, max_steps, quad, quad_coef, lin, lin_coef, dual_order)``."""
    return shoot_rotation(
        u, P[0], P[1], P[2], P[3], P[4], P[5], P[6], eps, jacobian,
        tab[0], tab[1], tab[2], tab[3], tab[4], tab[5], tab[6],
    )  # fmt: skip


@njit(cache=True)
def newton_rotation(
    u0: Array, w0: Array, dw0: Array, q0: Array, e1: Array, e2: Array, w_end: Array,
    T: float, tol: float, max_iter: int, cold: bool, chord_first: bool, eps_full: float,
    eps_loose: float, loose_floor: float, stall_tol: float, stagnation: int, order: int,
    max_steps: int, quad: IntArray, quad_coef: Array, lin: IntArray, lin_coef: Array,
    dual_order: int,
) -> tuple[Array, bool, int, float, int, Array, Array, Array, Array, int]:  # fmt: skip
    """Damped inexact Newton on the shooting map (``catch.rotation_shooting.newton``: the
    same iteration, step for step), each evaluation one :func:`shoot_rotation`.

    Returns:
        ``(u, converged, iterations, residual, steps, t, h, C, X_end, dual_evaluations)``:
        the trajectory (``steps`` > 0, else none) is the one of the last evaluation the
        iteration looked at, ``dual_evaluations`` the number of integrations with the
        Jacobian.
    """
    args = (w0, dw0, q0, e1, e2, w_end, T)
    tab = (order, max_steps, quad, quad_coef, lin, lin_coef, dual_order)
    u = np.empty(8)
    x = np.empty(8)
    for i in range(8):
        u[i] = u0[i]
    du = np.zeros(8)
    converged = False
    res = math.inf
    it = 0
    duals = 0
    rate, have_rate = 0.0, chord_first  # c in res_new ~ c res^2 (0: the first trial cheap)
    jac = np.zeros((8, 8))  # the Jacobian of the latest dual evaluation
    have_jac = False
    chord = False  # the latest accepted step contracted enough to keep its Jacobian
    newton = False
    history = np.empty(max(max_iter, 1))
    lam, tries = 1.0, 0
    trial = False  # the pending evaluation: a trial step (else a new evaluation at u)
    eps, with_jacobian = (eps_loose if cold else eps_full), True
    # the evaluated iterate E: its trajectory, F, dF/du, step tolerance and residual
    steps, ts, hs, Cs, X = 0, np.zeros(0), np.zeros(0), np.zeros((0, 0, 0)), np.zeros((0, 0))
    F, J = np.zeros(0), np.zeros((0, 0))
    has_jac, E_eps, res_E = False, eps, math.nan
    traj = (0, ts, hs, Cs, X)
    while True:  # one integration per pass (a single call site keeps compilation short)
        for i in range(8):
            x[i] = u[i] + lam * du[i] if trial else u[i]
        s2, t2, h2, C2, X2, F2, J2 = _shoot(x, args, eps, with_jacobian, tab)
        duals += 1 if with_jacobian else 0
        r2 = _max_abs(F2) if s2 > 0 else math.nan
        if trial and not (s2 > 0 and r2 < (1.0 - 1e-4 * lam) * res):
            lam *= 0.5
            tries += 1
            # the step model failed: full-accuracy residual-only trials
            eps, with_jacobian = eps_full, False
            if tries < 10:
                continue
            # no decrease: at the integration's noise floor (the end map amplifies rounding
            # by up to exp(k T)) a residual below the plan's tolerance is a solution
            if E_eps == eps_full and res <= stall_tol * min(1.0, T):
                converged = True
            break
        if trial:  # accepted
            if lam == 1.0 and newton and res > 0.0:
                rate, have_rate = r2 / (res * res), True
            chord = lam == 1.0 and r2 <= 1e-2 * res
            for i in range(8):
                u[i] = x[i]
            trial = False
        steps, ts, hs, Cs, X, F, J = s2, t2, h2, C2, X2, F2, J2
        has_jac, E_eps, res_E = with_jacobian, eps, r2
        # -- one Newton iteration on E
        if it == max_iter:
            break
        it += 1
        if steps == 0:
            break
        traj = (steps, ts, hs, Cs, X)
        res = res_E
        history[it - 1] = res
        if it > stagnation and res > 0.5 * history[it - 1 - stagnation]:
            break  # damped steps that barely move: outside the basin (the caller continues)
        if E_eps != eps_full and res <= loose_floor:  # within reach of the loose error
            eps, with_jacobian = eps_full, True
            continue
        if res <= tol:
            converged = True
            break
        newton = has_jac
        if newton:
            jac = J  # (E's own array: a later evaluation makes new ones)
            have_jac = True
        elif not chord or not have_jac:  # a fresh Jacobian at u
            eps, with_jacobian = eps_full, True
            continue
        du = _step(jac, F)
        predicted = (rate if have_rate else 1.0) * res * res
        eps = eps_full if predicted < 1e-3 or not newton else eps_loose
        with_jacobian = newton and predicted > 1e-6
        lam, tries, trial = 1.0, 0, True
    n_steps, ts, hs, Cs, X = traj
    return u, converged, it, res, n_steps, ts, hs, Cs, X, duals
