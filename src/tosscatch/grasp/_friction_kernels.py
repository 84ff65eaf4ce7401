r"""Compiled friction requirement of grasps whose wrench fixes the normal forces (numba).

The reduced problem and its optimality certificate are derived in
:mod:`tosscatch.grasp.friction`; here, per wrench ``F_o`` (6,):

- the normal forces are those of the least-norm forces ``Lambda_0 = (D^T)^+ F_o`` (every
  solution has them); the other forces are ``Lambda_0 + N y`` with ``N`` (4k, r) an
  orthonormal basis of the null space of ``D^T`` (its normal rows zero), so the equality
  holds for every ``y``;
- ``mu* = min t`` over ``(y, t)`` with ``|f_t,i| <= t f_z,i`` and ``|m_z,i| <= gamma f_z,i``
  is found by a log-barrier Newton method (:func:`fixed_normal_optimum`): minimise
  ``s t - sum_i log(t^2 - |u_i|^2) - sum_i log(1 - tau_i^2)`` (``u_i = f_t,i / f_z,i``,
  ``tau_i = m_z,i / (gamma f_z,i)``, barrier parameter 4k) for ``s`` growing by
  :data:`_GROWTH`, each centred by damped Newton steps;
- the lower bound is the dual point ``w = D_x^+ g`` of the barrier's gradient ``g`` (with
  respect to the tangential forces and the torsions) at the last centre, through
  ``mu* >= (w . F_o - sum_i f_z,i (c_z,i + gamma |c_m,i|)) / sum_i f_z,i |c_t,i|``,
  ``c = D w`` (valid for every ``w``).

:func:`fixed_normal_scan` runs the whole scan of a trajectory: the shifted-basis certificate
at the running maximum, else the optimum (stopped early once its forces meet the running
maximum), and stops at a sample it cannot decide (its Python caller then takes that sample
to the conic bisection). The tests compare the optimum with Clarabel's bisection.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tosscatch._gauss import solve_in_place
from tosscatch._validate import Array

__all__ = ["CLEARED", "OPTIMUM", "UNDECIDED", "fixed_normal_optimum", "fixed_normal_scan"]

OPTIMUM, CLEARED, UNDECIDED = 0, 1, 2
"""Outcomes of :func:`fixed_normal_optimum`: forces within :data:`GAP` of ``mu*``; forces
meeting the early-exit ``mu``; no answer (a normal force below ``f_min``, no strictly
feasible torsions, or no convergence)."""
GAP = 1e-9
"""Relative gap between the forces' ratio and the certified lower bound at an optimum [-]."""
GAP_ABS = 1e-12
"""Absolute gap that also counts as an optimum [-] (a requirement ``mu* ~ 0``, which no
relative gap resolves: tangential loads at the rounding of the forces)."""
_GROWTH = 16.0  # [-] barrier parameter's growth per centring (a few Newton steps each)
_CENTRED = 1e-14  # [-] squared Newton decrement at which a centring stops
_CENTRED_AFTER = 1e-8  # [-] squared decrement after whose full step a centring stops
_QUADRATIC = 0.25  # [-] squared decrement below which the full step is taken if inside
# (a self-concordant barrier's full Newton step stays inside for a decrement below 1)
_NEWTON = 400  # Newton steps at most per optimum (a default toss's need: about 40)
_CENTRINGS = 40  # centrings at most (16^40: far past any gap the rounding allows)
_INSIDE = 0.9  # [-] largest |tau_i| of a starting point (a start nearer the bound is pulled in)
_ROUNDING = 1e-12  # [-] relative slack of the lower bound's arithmetic
_EPS = 2.220446049250313e-16  # [-] float64's machine epsilon
_BOUNDED = 1e-6  # [-] barrier gap (relative) from which each centre's bounds are computed
_ACTIVE = 1e-5  # [-] relative slack of a constraint counted as active at a centre


@njit(cache=True)
def _matvec(A: Array, x: Array, out: Array) -> None:
    """``out = A x`` (loops: numba's ``@`` costs a BLAS binding's compile time)."""
    for a in range(A.shape[0]):
        s = 0.0
        for j in range(A.shape[1]):
            s += A[a, j] * x[j]
        out[a] = s


@njit(cache=True)
def _copy(src: Array, dst: Array) -> None:
    """``dst[:] = src`` (a loop: the slice assignment's shape check compiles its message)."""
    for a in range(src.shape[0]):
        dst[a] = src[a]


@njit(cache=True)
def _scale(F: Array) -> float:
    """``max(1, |F|_inf)``: the size the equality's tolerance is relative to."""
    big = 1.0
    for j in range(F.shape[0]):
        big = max(big, abs(F[j]))
    return big


@njit(cache=True)
def _forces(lam0: Array, N: Array, y: Array, out: Array) -> None:
    """``out`` (4k,) = ``lam0 + N y``."""
    for a in range(N.shape[0]):
        s = lam0[a]
        for j in range(N.shape[1]):
            s += N[a, j] * y[j]
        out[a] = s


@njit(cache=True)
def _barrier(
    x: Array, t: float, s: float, fz: Array, gamma: float
) -> float:  # fmt: skip
    """The barrier objective at forces ``x`` (4k,) and bound ``t``; inf outside."""
    k = fz.shape[0]
    if not t > 0.0:  # the cone's nappe t > |u| (t^2 > |u|^2 holds on the other one too)
        return math.inf
    value = s * t
    for i in range(k):
        ux = x[4 * i] / fz[i]
        uy = x[4 * i + 1] / fz[i]
        q = t * t - ux * ux - uy * uy
        tau = x[4 * i + 3] / (gamma * fz[i])
        if not (q > 0.0 and abs(tau) < 1.0):
            return math.inf
        value -= math.log(q) + math.log(1.0 - tau) + math.log(1.0 + tau)
    return value


@njit(cache=True)
def _newton_system(
    x: Array, t: float, s: float, fz: Array, gamma: float, N: Array, H: Array, g: Array
) -> None:
    """Gradient ``g`` (r + 1,) and Hessian ``H`` (r + 1, r + 1) of the barrier objective in
    ``(y, t)``: per finger the cone's ``-log(t^2 - |u|^2)`` and the torsion's
    ``-log(1 - tau^2)`` through ``u = N_t y / f_z``, ``tau = N_m y / (gamma f_z)``."""
    k, r = fz.shape[0], N.shape[1]
    H[:, :] = 0.0
    g[:] = 0.0
    g[r] = s
    for i in range(k):
        ux = x[4 * i] / fz[i]
        uy = x[4 * i + 1] / fz[i]
        q = t * t - ux * ux - uy * uy
        gu_x, gu_y = 2.0 * ux / q, 2.0 * uy / q  # d/du
        g[r] -= 2.0 * t / q
        H[r, r] += -2.0 / q + 4.0 * t * t / (q * q)
        tau = x[4 * i + 3] / (gamma * fz[i])
        d1 = 1.0 / (1.0 - tau) - 1.0 / (1.0 + tau)
        d2 = 1.0 / (1.0 - tau) ** 2 + 1.0 / (1.0 + tau) ** 2
        for a in range(r):
            bx = N[4 * i, a] / fz[i]  # du/dy_a
            by = N[4 * i + 1, a] / fz[i]
            e_a = N[4 * i + 3, a] / (gamma * fz[i])  # dtau/dy_a
            g[a] += gu_x * bx + gu_y * by + d1 * e_a
            H[a, r] += -4.0 * t * (ux * bx + uy * by) / (q * q)
            for b in range(a, r):
                cx = N[4 * i, b] / fz[i]
                cy = N[4 * i + 1, b] / fz[i]
                e_b = N[4 * i + 3, b] / (gamma * fz[i])
                uu = (ux * bx + uy * by) * (ux * cx + uy * cy)
                H[a, b] += 2.0 * (bx * cx + by * cy) / q + 4.0 * uu / (q * q) + d2 * e_a * e_b
    for a in range(r):
        H[r, a] = H[a, r]
        for b in range(a + 1, r):
            H[b, a] = H[a, b]


@njit(cache=True)
def _ratio(x: Array, fz: Array) -> float:
    """``max_i |f_t,i| / f_z,i`` of forces ``x`` (4k,), rounded up until every finger's
    ``|f_t,i| <= ratio f_z,i`` holds in floating point."""
    k = fz.shape[0]
    mu = 0.0
    for i in range(k):
        mu = max(mu, math.hypot(x[4 * i], x[4 * i + 1]) / fz[i])
    if not mu < math.inf:  # (and NaN): no finite ratio to round
        return math.inf
    ok = False
    while not ok:
        ok = True
        for i in range(k):
            if math.hypot(x[4 * i], x[4 * i + 1]) > mu * fz[i]:
                ok = False
        if not ok:
            mu += max(mu * _EPS, 5e-324)  # at least one ulp up
    return mu


@njit(cache=True)
def _lower_bound(
    F: Array, x: Array, t: float, fz: Array, gamma: float, Dt: Array, Wx: Array
) -> float:  # fmt: skip
    """:func:`_dual_bound` of the barrier's gradient ``g`` in the tangential forces and
    torsions at ``(x, t)`` (on the central path, a multiple of the optimal dual)."""
    k, n = fz.shape[0], Dt.shape[1]
    grad = np.zeros(n)
    for i in range(k):
        f2 = fz[i] * fz[i]
        q = t * t - (x[4 * i] ** 2 + x[4 * i + 1] ** 2) / f2
        grad[4 * i] = 2.0 * x[4 * i] / (f2 * q)
        grad[4 * i + 1] = 2.0 * x[4 * i + 1] / (f2 * q)
        tau = x[4 * i + 3] / (gamma * fz[i])
        grad[4 * i + 3] = (1.0 / (1.0 - tau) - 1.0 / (1.0 + tau)) / (gamma * fz[i])
    return _dual_bound(F, grad, fz, gamma, Dt, Wx)


@njit(cache=True)
def _dual_bound(F: Array, g: Array, fz: Array, gamma: float, Dt: Array, Wx: Array) -> float:
    """The certified lower bound on ``mu*`` of the dual point ``w = D_x^+ g`` (module
    docstring) for ``g`` (4k,) on the tangential and torsion entries; ``-inf`` when it
    proves nothing."""
    k = fz.shape[0]
    w = np.empty(6)
    _matvec(Wx, g, w)
    c = np.zeros(Dt.shape[1])  # the dual point seen by each contact, D w
    for j in range(6):
        for a in range(Dt.shape[1]):
            c[a] += Dt[j, a] * w[j]
    phi, psi = 0.0, 0.0
    size = 0.0  # magnitude of the terms, for the rounding slack
    for j in range(6):
        phi += w[j] * F[j]
        size += abs(w[j] * F[j])
    for i in range(k):
        term = fz[i] * (c[4 * i + 2] + gamma * abs(c[4 * i + 3]))
        phi -= term
        size += abs(term)
        psi += fz[i] * math.hypot(c[4 * i], c[4 * i + 1])
    if not (psi > 0.0 and math.isfinite(phi)):
        return -math.inf
    return (phi - _ROUNDING * size) / psi


@njit(cache=True)
def _active_set_bound(
    F: Array, x: Array, t: float, fz: Array, gamma: float, N: Array, Dt: Array, Wx: Array
) -> float:  # fmt: skip
    """The certified lower bound of the dual point that the active constraints of forces
    ``x`` (4k,) near their optimum ``t`` imply: ``c_t,i = sigma_i f_t,i / |f_t,i|`` on the
    cones within :data:`_ACTIVE` of ``t``, ``c_m,i = nu_i sign(m_i)`` on the torsions within
    it of ``gamma f_z,i``, zero elsewhere, with ``N^T c = 0`` (``c = D w``) in least squares
    at ``sum_i sigma_i f_z,i = 1``; ``-inf`` when no cone is active or the system is
    singular. (The barrier's own gradient carries the rounding of ``t^2 - |u|^2`` at large
    barrier parameters into the inactive entries; this point does not.)"""
    k, n, r = fz.shape[0], Dt.shape[1], N.shape[1]
    rows = np.empty(2 * k, dtype=np.int64)  # the entries of c each unknown sets
    p, cones = 0, 0
    for i in range(k):
        tangential = math.hypot(x[4 * i], x[4 * i + 1])
        if tangential > 0.0 and t * fz[i] - tangential <= _ACTIVE * t * fz[i]:
            rows[p] = i
            p += 1
            cones += 1
    for i in range(k):
        if gamma * fz[i] - abs(x[4 * i + 3]) <= _ACTIVE * gamma * fz[i]:
            rows[p] = k + i
            p += 1
    if cones == 0:
        return -math.inf
    E = np.zeros((n, p))  # columns: c per unit unknown
    for j in range(p):
        i = rows[j] % k
        if rows[j] < k:
            tangential = math.hypot(x[4 * i], x[4 * i + 1])
            E[4 * i, j] = x[4 * i] / tangential
            E[4 * i + 1, j] = x[4 * i + 1] / tangential
        else:
            E[4 * i + 3, j] = 1.0 if x[4 * i + 3] >= 0.0 else -1.0
    M = np.zeros((r, p))  # N^T E
    for a in range(n):
        for b in range(r):
            for j in range(p):
                M[b, j] += N[a, b] * E[a, j]
    K = np.zeros((p + 1, p + 1))  # min |M z|^2 at sum_cones sigma_i f_z,i = 1: its KKT system
    rhs = np.zeros((p + 1, 1))
    for j in range(p):
        for m in range(p):
            for b in range(r):
                K[j, m] += M[b, j] * M[b, m]
    for j in range(cones):
        K[j, p] = K[p, j] = fz[rows[j]]
    rhs[p, 0] = 1.0
    for j in range(p):
        K[j, j] += 1e-14 * (1.0 + K[j, j])  # the scale of a redundant active constraint
    if not solve_in_place(K, rhs) or r == 0:
        return -math.inf
    g = np.zeros(n)
    for a in range(n):
        for j in range(p):
            g[a] += E[a, j] * rhs[j, 0]
    return _dual_bound(F, g, fz, gamma, Dt, Wx)


@njit(cache=True)
def _start(
    lam0: Array, start: Array, N: Array, fz: Array, gamma: float, y: Array
) -> bool:  # fmt: skip
    """A starting ``y`` (r,) with every ``|tau_i| <= _INSIDE``: the start forces' ``y`` if
    inside, else moved towards the least-squares torsions ``tau = 0``; False when those are
    not inside either (no strictly feasible torsions found)."""
    k, r = fz.shape[0], N.shape[1]
    for a in range(r):  # N is orthonormal: y = N^T (start - lam0)
        s = 0.0
        for b in range(N.shape[0]):
            s += N[b, a] * (start[b] - lam0[b])
        y[a] = s if math.isfinite(s) else 0.0
    K = np.zeros((r, r))  # least squares tau(y) = 0, with a tiny ridge for the free directions
    rhs = np.zeros((r, 1))
    for i in range(k):
        scale = 1.0 / (gamma * fz[i])
        for a in range(r):
            e_a = N[4 * i + 3, a] * scale
            rhs[a, 0] -= e_a * lam0[4 * i + 3] * scale
            for b in range(r):
                K[a, b] += e_a * N[4 * i + 3, b] * scale
    for a in range(r):
        K[a, a] += 1e-12 * (1.0 + K[a, a])
    if not solve_in_place(K, rhs):
        return False
    tau_y = np.empty(k)
    tau_0 = np.empty(k)
    for i in range(k):
        s_y, s_0 = lam0[4 * i + 3], lam0[4 * i + 3]
        for a in range(r):
            s_y += N[4 * i + 3, a] * y[a]
            s_0 += N[4 * i + 3, a] * rhs[a, 0]
        tau_y[i], tau_0[i] = s_y / (gamma * fz[i]), s_0 / (gamma * fz[i])
    for i in range(k):
        if abs(tau_0[i]) > 0.5 * _INSIDE:
            return False
    beta = 0.0  # the least blend towards tau = 0 that brings every |tau| within _INSIDE
    for _ in range(60):
        inside = True
        for i in range(k):
            inside = inside and abs((1.0 - beta) * tau_y[i] + beta * tau_0[i]) <= _INSIDE
        if inside:
            break
        beta = 0.5 * (1.0 + beta)
    for a in range(r):
        y[a] = (1.0 - beta) * y[a] + beta * rhs[a, 0]
    return True


@njit(cache=True)
def _centre(
    lam0: Array, y: Array, t: float, s: float, fz: Array, gamma: float, N: Array,
    mu_exit: float, x: Array, budget: int,
) -> tuple[float, int, bool]:  # fmt: skip
    """Damped Newton steps on the barrier objective at ``s`` from ``(y, t)`` (``y`` updated
    in place, ``x`` the forces) until the squared decrement is below :data:`_CENTRED`, at
    most ``budget``; returns ``(t, steps, cleared)``, ``cleared`` as soon as the forces'
    ratio is at or below ``mu_exit``."""
    r = N.shape[1]
    H = np.empty((r + 1, r + 1))
    g = np.empty(r + 1)
    step = np.empty((r + 1, 1))
    trial = np.empty(r)
    x_trial = np.empty(x.shape[0])
    steps = 0
    value = _barrier(x, t, s, fz, gamma)
    while steps < budget:
        _newton_system(x, t, s, fz, gamma, N, H, g)
        for a in range(r + 1):
            step[a, 0] = -g[a]
        if not solve_in_place(H, step):
            return t, steps, False
        decrement = 0.0
        for a in range(r + 1):
            decrement -= g[a] * step[a, 0]
        if not decrement > _CENTRED:  # centred (or a NaN: the caller's bound decides)
            break
        alpha = 1.0
        for _ in range(60):  # backtracking: strictly inside, and an Armijo decrease outside
            for a in range(r):  # the quadratic region (there the value's rounding would
                trial[a] = y[a] + alpha * step[a, 0]  # hide the decrease)
            _forces(lam0, N, trial, x_trial)
            t_trial = t + alpha * step[r, 0]
            v = _barrier(x_trial, t_trial, s, fz, gamma)
            if v <= value - 0.25 * alpha * decrement or (decrement < _QUADRATIC and v < math.inf):
                break
            alpha *= 0.5
        else:
            break  # no decrease left at this precision
        _copy(trial, y)
        _copy(x_trial, x)
        t, value = t_trial, v
        steps += 1
        if mu_exit >= 0.0 and _ratio(x, fz) <= mu_exit:
            return t, steps, True
        if decrement < _CENTRED_AFTER:  # the full step squared it (quadratic convergence)
            break
    return t, steps, False


@njit(cache=True)
def fixed_normal_optimum(
    F: Array, start: Array, mu_exit: float, Dt: Array, P: Array, N: Array, Wx: Array,
    gamma: float, f_min: float, tol: float, out: Array,
) -> tuple[int, float, float, int]:  # fmt: skip
    """``(code, ratio, lower, steps)`` of the reduced problem of wrench ``F`` (6,) (module
    docstring): ``out`` (4k,) the forces, ``ratio`` their :func:`_ratio`, ``lower`` the
    certified bound of the last centre, ``steps`` the Newton steps; ``code`` :data:`OPTIMUM`,
    :data:`CLEARED` (``ratio <= mu_exit``; ``mu_exit < 0``: never) or :data:`UNDECIDED`.
    ``start`` (4k,): forces to start from (nan: none); ``tol``: the equality's tolerance
    relative to ``max(1, |F|_inf)``."""
    n, k = Dt.shape[1], Dt.shape[1] // 4
    lam0 = np.empty(n)
    _matvec(P, F, lam0)  # the least-norm forces realising F
    fz = np.empty(k)
    for i in range(k):
        fz[i] = lam0[4 * i + 2]
        if not (fz[i] >= f_min and fz[i] > 0.0):
            return UNDECIDED, math.inf, -math.inf, 0
    if not (gamma > 0.0 and _residual(lam0, F, Dt) <= tol * _scale(F)):
        return UNDECIDED, math.inf, -math.inf, 0
    y = np.empty(N.shape[1])
    if not _start(lam0, start, N, fz, gamma, y):
        return UNDECIDED, math.inf, -math.inf, 0
    _forces(lam0, N, y, out)
    ratio = _ratio(out, fz)
    if mu_exit >= 0.0 and ratio <= mu_exit:
        return CLEARED, ratio, -math.inf, 0
    nu = 4.0 * k  # the barrier's parameter: 2 per cone, 1 per torsion bound
    t = 1.25 * ratio + 1e-9
    s = nu / t
    steps, lower, converged = 0, 0.0, False  # mu* >= 0: the bound of t >= 0
    for _ in range(_CENTRINGS):
        t, used, cleared = _centre(lam0, y, t, s, fz, gamma, N, mu_exit, out, _NEWTON - steps)
        steps += used
        ratio = _ratio(out, fz)
        if cleared:
            return CLEARED, ratio, lower, steps
        if nu / s <= _BOUNDED * ratio + GAP_ABS or used == 0:
            lower = max(
                lower,
                _lower_bound(F, out, t, fz, gamma, Dt, Wx),
                _active_set_bound(F, out, t, fz, gamma, N, Dt, Wx),
            )
            if ratio - lower <= GAP * ratio + GAP_ABS:
                converged = True
                break
        if steps >= _NEWTON:
            break
        s *= _GROWTH
    if not converged:
        return UNDECIDED, ratio, lower, steps
    if not (lower <= ratio and _residual(out, F, Dt) <= tol * _scale(F)):
        return UNDECIDED, ratio, lower, steps
    return OPTIMUM, ratio, lower, steps


@njit(cache=True)
def _residual(x: Array, F: Array, Dt: Array) -> float:
    """``|D^T x - F|`` (2-norm)."""
    total = 0.0
    for j in range(6):
        s = -F[j]
        for a in range(Dt.shape[1]):
            s += Dt[j, a] * x[a]
        total += s * s
    return math.sqrt(total)


@njit(cache=True)
def _shift_meets(
    basis: Array, F: Array, mu: float, Dt: Array, P: Array, gamma: float, f_min: float,
    tol: float, shifted: Array,
) -> bool:  # fmt: skip
    """``shifted`` = ``basis`` shifted by the least-norm correction ``P (F - D^T basis)``;
    whether it meets ``P(mu)`` (equality within ``tol``, the cones exactly)."""
    n, k = Dt.shape[1], Dt.shape[1] // 4
    miss = np.empty(6)
    for j in range(6):
        s = F[j]
        for a in range(n):
            s -= Dt[j, a] * basis[a]
        miss[j] = s
    for a in range(n):
        s = basis[a]
        for j in range(6):
            s += P[a, j] * miss[j]
        shifted[a] = s
    if not (_residual(shifted, F, Dt) <= tol * _scale(F)):
        return False
    for i in range(k):
        fz = shifted[4 * i + 2]
        if not (fz >= f_min and fz > 0.0 and abs(shifted[4 * i + 3]) <= gamma * fz):
            return False
        if not math.hypot(shifted[4 * i], shifted[4 * i + 1]) <= mu * fz:
            return False
    return True


@njit(cache=True)
def fixed_normal_scan(
    W: Array, first: int, mu: float, worst: int, basis: Array, worst_lam: Array,
    Dt: Array, P: Array, N: Array, Wx: Array, gamma: float, f_min: float, tol: float,
) -> tuple[int, float, int, int]:  # fmt: skip
    """The running maximum of the requirement over the wrenches ``W[first:]`` (N, 6) (module
    docstring), ``mu < 0`` before any sample; returns ``(stop, mu, worst, solves)`` with
    ``stop = N`` when done, else the first sample :func:`fixed_normal_optimum` left
    undecided. ``basis`` and ``worst_lam`` (4k,) are updated in place: the forces the next
    sample starts from, the worst sample's forces."""
    n = Dt.shape[1]
    shifted = np.empty(n)
    out = np.empty(n)
    solves = 0
    for i in range(first, W.shape[0]):
        F = W[i]
        has_basis = True
        for a in range(n):
            has_basis = has_basis and math.isfinite(basis[a])
        if has_basis and mu >= 0.0:
            if _shift_meets(basis, F, mu, Dt, P, gamma, f_min, tol, shifted):
                _copy(shifted, basis)
                continue
        else:
            _copy(basis, shifted)
        code, ratio, _, _ = fixed_normal_optimum(
            F, shifted, mu, Dt, P, N, Wx, gamma, f_min, tol, out
        )
        solves += 1
        if code == UNDECIDED:
            return i, mu, worst, solves
        _copy(out, basis)
        if code == OPTIMUM and ratio > mu:
            mu, worst = ratio, i
            _copy(out, worst_lam)
    return W.shape[0], mu, worst, solves
