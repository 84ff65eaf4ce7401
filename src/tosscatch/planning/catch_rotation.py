r"""Optimal catch rotation: the jerk/acceleration functional on SO(3) as a BVP (Satici Sec. V).

Functional. With the bi-invariant metric ``<<R w1^, R w2^>> = w1 . w2`` and the body angular
velocity ``w`` (``R' = R w^``), the Levi-Civita covariant derivative of a vector field
``R x^`` along the curve is ``D/dt (R x^) = R (x' + w x x / 2)^``. Hence (Satici eq. (12))
``DV/dt <-> w'`` (as ``w x w = 0``) and ``D^2V/dt^2 <-> b = w'' + w x w' / 2``, and

    J = int_0^T alpha |w'' + w x w' / 2|^2 + beta |w'|^2 dt.

Note the ``w x w' / 2`` term: it is not ``int alpha |w''|^2 + ...``.

Euler-Lagrange equation (derived here). Vary ``R_s = R exp(s eta^)``; then
``delta w = eta' + w x eta``. Integrating by parts with ``a = w'``, ``D(x) = x' + w x x / 2``,

    y = beta a - alpha D(b),     z = -y' + (alpha / 2) a x b,
    delta J / 2 = [alpha b . delta a + y . delta w + z . eta]_0^T - int (z' + w x z) . eta dt,

so the necessary condition is ``z' + w x z = 0``: ``mu = R z`` is a conserved spatial vector
(Noether's theorem for the left invariance of J). Expanded in ``w`` and its derivatives
``w1..w5`` (``u v`` written for ``u x v``):

    alpha (w5 + 2 w w4 + 5/2 w1 w3 + 5/4 w (w w3) + 1/2 w2 (w w1) + 3/4 w1 (w w2)
           + 7/4 w (w1 w2) + 1/2 w (w1 (w w1)) + 1/4 w (w (w w2))) - beta (w3 + w w2) = 0.

Comparison with Satici's printed fifth-order equation, term by term: the ``w5, w w4,
w1 w3, w (w w3), w (w (w w2))`` terms agree; the paper's ``3/2 w (w1 w2) - (w w2) w1
- 1/4 (w w1) w2`` equals our ``1/2 w2 (w w1) + 3/4 w1 (w w2) + 7/4 w (w1 w2)`` by the Jacobi
identity (both are ``5/2 A - 5/4 B`` with ``A = w1 (w w2)``, ``B = w2 (w w1)``); the paper's
``-3/8 w ((w w1) w1) - 1/8 (w (w w1)) w1`` equals our ``1/2 w (w1 (w w1))`` (Jacobi again).
So the paper's equation is right (with the overall sign ``-alpha (...) + beta (...) = 0``);
both forms are checked on random jets and on the solved BVP in the tests, and the solution is
checked against a direct minimisation of the discretised functional on SO(3).

Boundary conditions. At 0: ``R = R0, w = w0, w' = w0'`` (the tool's state). At T:
``R(T) e3 = n`` (the tool's z-axis along the dough's normal; 2 conditions), ``w = w' = 0``,
and the yaw about the normal is free: the admissible ``eta(T)`` are multiples of ``e3``, so the
boundary term gives the natural condition ``z(T) . e3 = mu . n = 0``. T is the catch time of
the translation (the paper's split, Sec. V-B: translation first, then rotation at that T).

First-order form and solver ("own fast method"). With ``m = R^T mu`` (so ``m' = -w x m``)
and the quaternion ``q`` of ``R0^T R``, the system in ``X = (w, a, b, y, m, q, J)`` (20 states)
is *quadratic*:

    w' = a,  a' = b - w x a / 2,  b' = (beta a - y) / alpha - w x b / 2,
    y' = (alpha / 2) a x b - m,   m' = -w x m,   q' = q (0, w) / 2,
    J' = alpha |b|^2 + beta |a|^2,

and ``mu . n = 0`` becomes ``m(0) . q0 = 0`` with ``q0 = R0^T n``: an initial condition. The
unknowns are ``b(0)``, ``y(0)`` and ``m(0)`` in the plane normal to ``q0`` (8 numbers); the
end conditions ``w(T) = a(T) = 0`` and the two tangential components of ``R(T) e3 - n`` are 8
equations. We solve them by Newton's method (single shooting) with

- an adaptive-step Taylor series integrator of order 16: for a quadratic ODE the Taylor
  coefficients follow from the recursion ``X_(k+1) = (L X_k + S sum_i X_i[A] * X_(k-i)[B]) /
  (k + 1)`` (a Cauchy product), vectorised with numpy. Its polynomials are also the dense
  output used for sampling and the ODE-residual check;
- the Jacobian by the complex step (the eight unknown directions are integrated in one
  complex batch; exact to rounding because the system is polynomial);
- the initial guess from the linearised problem (the same functional per axis of the
  rotation vector, solved in closed form by :mod:`.catch_translation`);
- a backtracking line search on the scaled end residual.

Single shooting is limited by the ``exp(k t)`` modes (``k = sqrt(beta/alpha)``): the status
is ``"solver_failed"`` when Newton does not converge (typically ``k T`` beyond ~30).
:func:`solve_rotation_bvp` solves the same problem with ``scipy.integrate.solve_bvp`` (the
counterpart of MATLAB's bvp4c used in the paper) as the reference of tests and benchmarks.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tosscatch._validate import Array
from tosscatch.planning.catch_translation import initial_jet

__all__ = [
    "RotationSolution",
    "el_residual",
    "el_residual_paper",
    "rotation_rhs",
    "solve_rotation",
    "solve_rotation_bvp",
]

logger = logging.getLogger(__name__)

IntArray = npt.NDArray[np.intp]

_N = 20  # states
_W, _A, _B, _Y, _M, _Q, _J = (
    slice(0, 3),
    slice(3, 6),
    slice(6, 9),
    slice(9, 12),
    slice(12, 15),
    slice(15, 19),
    19,
)
_ORDER = 20  # Taylor order
_EPS = 1e-12  # local truncation tolerance (relative to the state's size) of the step control
_MAX_STEPS = 400
_H_CS = 1e-30  # complex-step size (exact derivatives: the system is polynomial)
_E3 = np.array([0.0, 0.0, 1.0])


def _bilinear_structure(alpha: float, beta: float) -> tuple[Array, IntArray, IntArray]:
    """(S, ia, ib) with ``X' = S (X[ia] * X[ib])`` for the system above.

    State 20 is the constant 1, so the linear terms are products with it.
    """
    one = _N
    terms: list[tuple[int, int, int, float]] = []  # (row, i, j, coefficient)
    for i in range(3):
        terms.append((0 + i, 3 + i, one, 1.0))  # w' = a
        terms.append((3 + i, 6 + i, one, 1.0))  # a' = b ...
        terms.append((6 + i, 3 + i, one, beta / alpha))  # b' = (beta a - y) / alpha ...
        terms.append((6 + i, 9 + i, one, -1.0 / alpha))
        terms.append((9 + i, 12 + i, one, -1.0))  # y' = ... - m

    def cross(row: int, u: int, v: int, coef: float) -> None:  # rows += coef * (u x v)
        for c, a, b, sign in ((0, 1, 2, 1), (0, 2, 1, -1), (1, 2, 0, 1), (1, 0, 2, -1)):
            terms.append((row + c, u + a, v + b, coef * sign))
        for c, a, b, sign in ((2, 0, 1, 1), (2, 1, 0, -1)):
            terms.append((row + c, u + a, v + b, coef * sign))

    cross(3, 0, 3, -0.5)  # a' += -w x a / 2
    cross(6, 0, 6, -0.5)  # b' += -w x b / 2
    cross(9, 3, 6, 0.5 * alpha)  # y' += alpha/2 a x b
    cross(12, 0, 12, -1.0)  # m' += -w x m
    for i in range(3):  # q' = q (0, w) / 2: qw' = -qv.w/2, qv' = (qw w + qv x w)/2
        terms.append((15, 16 + i, i, -0.5))
        terms.append((16 + i, 15, i, 0.5))
        terms.append((19, 6 + i, 6 + i, alpha))  # J' = alpha |b|^2 + beta |a|^2
        terms.append((19, 3 + i, 3 + i, beta))
    cross(16, 16, 0, 0.5)
    S = np.zeros((_N, len(terms)))
    ia = np.empty(len(terms), dtype=np.intp)
    ib = np.empty(len(terms), dtype=np.intp)
    for r, (row, i, j, coef) in enumerate(terms):
        S[row, r] = coef
        ia[r] = i
        ib[r] = j
    return S, ia, ib


def rotation_rhs(X: Array, alpha: float, beta: float) -> Array:
    """The first-order system written out with ``np.cross`` (independent of the bilinear
    table; used to check it). X: (20, ...) states, returns X' of the same shape."""
    w, a, b, y, m, q = X[_W], X[_A], X[_B], X[_Y], X[_M], X[_Q]
    out = np.empty_like(X)
    out[_W] = a
    out[_A] = b - 0.5 * np.cross(w, a, axis=0)
    out[_B] = (beta * a - y) / alpha - 0.5 * np.cross(w, b, axis=0)
    out[_Y] = 0.5 * alpha * np.cross(a, b, axis=0) - m
    out[_M] = -np.cross(w, m, axis=0)
    out[15] = -0.5 * np.sum(q[1:] * w, axis=0)
    out[16:19] = 0.5 * (q[0] * w + np.cross(q[1:], w, axis=0))
    out[_J] = alpha * np.sum(b * b, axis=0) + beta * np.sum(a * a, axis=0)
    return out


def _quat_z_axis(q: Array) -> Array:
    """Third column of the rotation of the (not necessarily unit) quaternion q = (w, x, y, z)."""
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    s = qw * qw + qx * qx + qy * qy + qz * qz
    return (
        np.stack(
            [
                2.0 * (qx * qz + qw * qy),
                2.0 * (qy * qz - qw * qx),
                qw * qw - qx * qx - qy * qy + qz * qz,
            ]
        )
        / s
    )


def _quat_to_R(q: Array) -> Array:
    """Rotation matrices (..., 3, 3) of quaternions q (4, ...) (normalised first)."""
    q = q / np.sqrt(np.sum(q * q, axis=0))
    w, x, y, z = q[0], q[1], q[2], q[3]
    R = np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)]),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)]),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]),
        ]
    )
    return np.moveaxis(R, (0, 1), (-2, -1))


@dataclass(frozen=True)
class _Problem:
    R0: Array
    w0: Array
    dw0: Array
    n: Array  # target normal, world
    T: float
    alpha: float
    beta: float
    q0: Array  # R0^T n
    e1: Array  # orthonormal basis of the plane normal to q0 (body frame at t = 0)
    e2: Array
    S_k: list[Array]  # S / (k + 1), complex, k = 0..ORDER-1
    ia: IntArray
    ib: IntArray
    idx: IntArray  # concatenate(ia, ib)


def _taylor_coefficients(P: _Problem, X0: Array) -> Array:
    """Taylor coefficients (ORDER + 1, 21, K) of the solution through X0 (21, K).

    Row 20 is the constant 1 (coefficients 1, 0, 0, ...), which turns the linear terms into
    products, so that one Cauchy product and one matrix product give each order.
    """
    p = _ORDER
    C = np.zeros((p + 1, *X0.shape), dtype=X0.dtype)
    G = np.empty((p + 1, P.idx.size, *X0.shape[1:]), dtype=X0.dtype)
    C[0] = X0
    r = P.ia.size
    for k in range(p):
        G[k] = C[k][P.idx]
        conv = np.einsum("irk,irk->rk", G[: k + 1, :r], G[k::-1, r:])
        np.matmul(P.S_k[k], conv, out=C[k + 1, :_N])
    return C


def _step_size(C: Array) -> float:
    """Jorba-Zou step control from the last two Taylor coefficients (nominal = real part)."""
    scale = max(1.0, float(np.max(np.abs(C[0].real))))
    h = math.inf
    for k in (_ORDER - 1, _ORDER):
        ck = float(np.max(np.abs(C[k].real))) / scale
        if ck > 0.0:
            h = min(h, (_EPS / ck) ** (1.0 / k))
    return h


@dataclass(frozen=True)
class _Trajectory:
    t: Array  # step starts (S,)
    h: Array  # step lengths (S,)
    C: Array  # Taylor coefficients (S, ORDER + 1, 20), real
    X_end: Array  # (20, K)


def _integrate(P: _Problem, X0: Array, keep: bool) -> _Trajectory | None:
    """Integrate from 0 to T; None when the step budget is exhausted or a value blows up."""
    t = 0.0
    X = X0
    ts: list[float] = []
    hs: list[float] = []
    Cs: list[Array] = []
    powers = np.arange(_ORDER + 1, dtype=float)
    for _ in range(_MAX_STEPS):
        C = _taylor_coefficients(P, X)
        h = min(_step_size(C), P.T - t)
        if not (0.0 < h < math.inf):
            return None
        if keep:
            ts.append(t)
            hs.append(h)
            Cs.append(C[:, :, 0].real.copy())
        X = np.tensordot(h**powers, C, axes=(0, 0))
        if not np.all(np.isfinite(X)):
            return None
        t += h
        if t >= P.T * (1.0 - 1e-15):
            return _Trajectory(np.array(ts), np.array(hs), np.array(Cs) if keep else np.empty(0), X)
    return None


def _initial_state(P: _Problem, u: Array) -> Array:
    """X(0) (20,) for the unknowns u = (b0, y0, s1, s2)."""
    X0 = np.zeros(_N + 1, dtype=u.dtype)
    X0[_W] = P.w0
    X0[_A] = P.dw0
    X0[_B] = u[0:3]
    X0[_Y] = u[3:6]
    X0[_M] = u[6] * P.e1 + u[7] * P.e2
    X0[15] = 1.0
    X0[_N] = 1.0  # the constant
    return X0


def _end_residual(P: _Problem, X: Array) -> Array:
    """Scaled end conditions (8, K): T w(T), T^2 a(T), tangential parts of R(T) e3 - n."""
    z = _quat_z_axis(X[_Q])  # R0^T R(T) e3
    # stereographic chart from -q0: zero only at z = q0 (the tangential components alone
    # also vanish at the anti-aligned z = -q0, a spurious root)
    chart = 2.0 / (1.0 + P.q0 @ z)
    return np.concatenate(
        [
            P.T * X[_W],
            P.T * P.T * X[_A],
            (chart * (P.e1 @ z))[None],
            (chart * (P.e2 @ z))[None],
        ]
    )


def _residual_and_jacobian(P: _Problem, u: Array) -> tuple[Array, Array] | None:
    """F(u) (8,) and dF/du (8, 8) by the complex step on one batched integration."""
    U = u[:, None] + 1j * _H_CS * np.eye(8)
    X0 = np.stack([_initial_state(P, U[:, j]) for j in range(8)], axis=1)
    traj = _integrate(P, X0, keep=False)
    if traj is None:
        return None
    F = _end_residual(P, traj.X_end)
    return F[:, 0].real.copy(), F.imag / _H_CS


def _linear_guess(P: _Problem) -> Array:
    """Unknowns from the linearised problem (rotation vector per axis, closed form)."""
    c = float(np.clip(P.q0[2], -1.0, 1.0))
    axis = np.cross(_E3, P.q0)
    s = float(np.linalg.norm(axis))
    angle = math.atan2(s, c)
    axis = axis / s if s > 1e-12 else np.array([1.0, 0.0, 0.0])
    theta_f = angle * axis
    w, w1 = P.w0, P.dw0
    w2, w3, w4 = initial_jet(P.T, P.alpha, P.beta, np.zeros(3), w, w1, theta_f)
    al, be = P.alpha, P.beta
    b0 = w2 + 0.5 * np.cross(w, w1)
    Db = w3 + np.cross(w, w2) + 0.25 * np.cross(w, np.cross(w, w1))
    y0 = be * w1 - al * Db
    m0 = -be * w2 + al * (
        w4
        + np.cross(w, w3)
        + 1.5 * np.cross(w1, w2)
        + 0.5 * np.cross(w1, np.cross(w, w1))
        + 0.25 * np.cross(w, np.cross(w, w2))
    )
    return np.concatenate([b0, y0, [P.e1 @ m0, P.e2 @ m0]])


@dataclass(frozen=True)
class RotationSolution:
    """The optimal catch rotation for one catch time.

    Attributes:
        status: ``"ok"`` (converged, recomputed residuals below tolerance) or
            ``"solver_failed"``.
        T: catch time [s].
        alpha, beta: weights.
        R0: initial rotation tool-to-world (3, 3).
        n: the target normal (3,), world.
        mu: the conserved spatial vector ``R z`` (3,) [rad/s^4 weighted].
        unknowns: (b0, y0, s1, s2) (8,) solved initial data.
        cost: J_rot [rad^2/s^5 weighted].
        iterations: Newton iterations.
        end_residual: max scaled end residual of the last Newton iterate.
        t_steps, h_steps: step starts and lengths [s] (S,).
        coefficients: Taylor coefficients (S, ORDER + 1, 20) of the states per step.
    """

    status: str
    T: float
    alpha: float
    beta: float
    R0: Array
    n: Array
    mu: Array
    unknowns: Array
    cost: float
    iterations: int
    end_residual: float
    t_steps: Array
    h_steps: Array
    coefficients: Array

    def _locate(self, t: Array) -> tuple[IntArray, Array]:
        idx = np.clip(np.searchsorted(self.t_steps, t, side="right") - 1, 0, len(self.t_steps) - 1)
        return idx, t - self.t_steps[idx]

    def states(self, t: Array | float, derivative: int = 0) -> Array:
        """d^j X / dt^j (j = derivative) at times t in [0, T], (N, 20) from the dense output."""
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        idx, tau = self._locate(tt)
        k = np.arange(_ORDER + 1)
        fac = np.ones(_ORDER + 1)
        for i in range(derivative):
            fac = fac * np.maximum(k - i, 0)
        expo = np.maximum(k - derivative, 0)
        weights = fac[None, :] * tau[:, None] ** expo[None, :]
        return np.einsum("nk,nkj->nj", weights, self.coefficients[idx, :, :_N])

    def rotation(self, t: Array | float) -> Array:
        """R(t) tool-to-world (N, 3, 3)."""
        X = self.states(t)
        return self.R0[None] @ _quat_to_R(X[:, _Q].T)

    def omega_derivatives(self, t: float, order: int = 5) -> Array:
        """w^(j)(t) for j = 0..order (order + 1, 3) [rad/s^(j+1)] from the dense output."""
        return np.stack([self.states(t, j)[0, _W] for j in range(order + 1)])


def _setup(
    R0: Array, w0: Array, dw0: Array, n: Array, T: float, alpha: float, beta: float
) -> _Problem:
    q0 = R0.T @ n
    q0 = q0 / np.linalg.norm(q0)
    helper = _E3 if abs(q0[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(q0, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(q0, e1)
    S, ia, ib = _bilinear_structure(alpha, beta)
    S_k = [(S / (k + 1)).astype(complex) for k in range(_ORDER)]
    return _Problem(
        R0, w0, dw0, n, T, alpha, beta, q0, e1, e2,
        S_k, ia, ib, np.concatenate([ia, ib]),
    )  # fmt: skip


def solve_rotation(
    R0: Array,
    omega0: Array,
    omega_dot0: Array,
    n: Array,
    T: float,
    alpha: float,
    beta: float,
    warm_unknowns: Array | None = None,
    tol: float = 1e-12,
    max_iter: int = 30,
) -> RotationSolution:
    """Solve the rotational BVP for a fixed catch time (inputs assumed validated).

    Args:
        R0: tool rotation at t = 0 (3, 3), tool-to-world.
        omega0, omega_dot0: body angular velocity [rad/s] and acceleration [rad/s^2] (3,).
        n: dough normal at the catch (3,), world (unit).
        T: catch time [s] > 0.
        alpha, beta: weights (alpha > 0).
        warm_unknowns: (b0, y0, s1, s2) from a previous plan (8,), else the linear guess.
        tol: Newton tolerance on the scaled end residual (rad).
        max_iter: Newton iteration limit.

    Returns:
        A :class:`RotationSolution`.
    """
    P = _setup(R0, omega0, omega_dot0, n, T, alpha, beta)
    u = _linear_guess(P) if warm_unknowns is None else np.asarray(warm_unknowns, float).copy()
    u, status, it, res = _newton(P, u, tol, max_iter)
    if status != "ok":
        # continuation: scale the initial rates and the alignment angle from 0 to 1
        logger.debug("rotation: Newton failed from the initial guess, trying continuation")
        u, status, it2, res = _continuation(P, tol, max_iter)
        it += it2
    return _finish(P, u, status, it, res)


def _continuation(P: _Problem, tol: float, max_iter: int) -> tuple[Array, str, int, float]:
    """Solve the problem family lambda in (0, 1]: rates lambda w0, lambda w0', target normal
    rotated from the initial z-axis by lambda times the alignment angle."""
    c = float(np.clip(P.q0[2], -1.0, 1.0))
    axis = np.cross(_E3, P.q0)
    s = float(np.linalg.norm(axis))
    axis = axis / s if s > 1e-12 else np.array([1.0, 0.0, 0.0])
    angle = math.atan2(s, c)
    total = 0
    u: Array | None = None
    status, res = "solver_failed", math.inf
    for lam in (0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0):
        n_lam = P.R0 @ _rodrigues(axis, lam * angle, _E3)
        Q = _setup(P.R0, lam * P.w0, lam * P.dw0, n_lam, P.T, P.alpha, P.beta)
        guess = _linear_guess(Q) if u is None else _rebase(u, P, Q)
        u, status, it, res = _newton(Q, guess, tol, max_iter)
        total += it
        if status != "ok":
            break
    assert u is not None
    return _rebase(u, Q, P), status, total, res


def _rodrigues(axis: Array, angle: float, v: Array) -> Array:
    return (
        v * math.cos(angle)
        + np.cross(axis, v) * math.sin(angle)
        + axis * (axis @ v) * (1.0 - math.cos(angle))
    )


def _rebase(u: Array, P: _Problem, Q: _Problem) -> Array:
    """Unknowns of problem P expressed in the (e1, e2) plane basis of problem Q."""
    m = u[6] * P.e1 + u[7] * P.e2
    return np.concatenate([u[:6], [Q.e1 @ m, Q.e2 @ m]])


def _newton(P: _Problem, u: Array, tol: float, max_iter: int) -> tuple[Array, str, int, float]:
    """Damped Newton on the end residual; (u, status, iterations, residual)."""
    status = "solver_failed"
    res = math.inf
    it = 0
    FJ = _residual_and_jacobian(P, u)
    for it in range(1, max_iter + 1):  # noqa: B007 (iterations are reported)
        if FJ is None:
            break
        F, Jac = FJ
        res = float(np.max(np.abs(F)))
        if res <= tol:
            status = "ok"
            break
        try:
            du = np.linalg.solve(Jac, -F)
        except np.linalg.LinAlgError:
            du = np.linalg.lstsq(Jac, -F, rcond=None)[0]
        lam = 1.0
        for _ in range(10):
            trial = _residual_and_jacobian(P, u + lam * du)
            if trial is not None and float(np.max(np.abs(trial[0]))) < (1.0 - 1e-4 * lam) * res:
                u = u + lam * du
                FJ = trial
                break
            lam *= 0.5
        else:
            break
    return u, status, it, res


def _finish(P: _Problem, u: Array, status: str, iterations: int, res: float) -> RotationSolution:
    X0 = _initial_state(P, u.astype(complex))[:, None]
    traj = _integrate(P, X0, keep=True)
    if traj is None:
        status = "solver_failed"
        t_steps, h_steps, C = np.zeros(1), np.array([P.T]), np.zeros((1, _ORDER + 1, _N))
        cost = math.nan
    else:
        t_steps, h_steps, C = traj.t, traj.h, traj.C
        cost = float(traj.X_end[_J, 0].real)
        # the z-axis must be aligned, not anti-aligned, with the normal
        if float(P.q0 @ _quat_z_axis(traj.X_end[_Q, 0].real)) <= 0.0:
            status = "solver_failed"
    mu = P.R0 @ (u[6] * P.e1 + u[7] * P.e2)
    return RotationSolution(
        status=status,
        T=P.T,
        alpha=P.alpha,
        beta=P.beta,
        R0=P.R0,
        n=P.n,
        mu=mu,
        unknowns=u,
        cost=cost,
        iterations=iterations,
        end_residual=res,
        t_steps=t_steps,
        h_steps=h_steps,
        coefficients=C,
    )


# -- the Euler-Lagrange operator in w, ours and the paper's (for the checks) -------------


def el_residual(jet: Array, alpha: float, beta: float) -> Array:
    """Our Euler-Lagrange operator z' + w x z at a jet (w, w1, ..., w5) (6, 3) (expanded)."""
    w, w1, w2, w3, w4, w5 = jet
    x = np.cross
    return alpha * (
        w5
        + 2 * x(w, w4)
        + 2.5 * x(w1, w3)
        + 1.25 * x(w, x(w, w3))
        + 0.5 * x(w2, x(w, w1))
        + 0.75 * x(w1, x(w, w2))
        + 1.75 * x(w, x(w1, w2))
        + 0.5 * x(w, x(w1, x(w, w1)))
        + 0.25 * x(w, x(w, x(w, w2)))
    ) - beta * (w3 + x(w, w2))


def el_residual_paper(jet: Array, alpha: float, beta: float) -> Array:
    """Satici's printed fifth-order equation in w (left-hand side) at a jet (6, 3)."""
    w, w1, w2, w3, w4, w5 = jet
    x = np.cross
    return -alpha * (
        w5
        + 2 * x(w, w4)
        + 1.25 * x(w, x(w, w3))
        + 2.5 * x(w1, w3)
        + 0.25 * x(w, x(w, x(w, w2)))
        + 1.5 * x(w, x(w1, w2))
        - x(x(w, w2), w1)
        - 0.25 * x(x(w, w1), w2)
        - 0.375 * x(w, x(x(w, w1), w1))
        - 0.125 * x(x(w, x(w, w1)), w1)
    ) + beta * (w3 + x(w, w2))


# -- reference: scipy.integrate.solve_bvp -------------------------------------------------


def solve_rotation_bvp(
    R0: Array,
    omega0: Array,
    omega_dot0: Array,
    n: Array,
    T: float,
    alpha: float,
    beta: float,
    nodes: int = 21,
    tol: float = 1e-8,
) -> tuple[bool, RotationSolution | None, object]:
    """The same BVP with ``scipy.integrate.solve_bvp`` (reference for tests and benchmarks).

    The initial guess is the trajectory of the linearised initial data (the same
    information our solver starts from). Returns ``(success, None, scipy_result)``; the
    scipy result's ``sol(t)`` gives the 19 states (w, a, b, y, m, q).
    """
    from scipy.integrate import solve_bvp

    P = _setup(R0, omega0, omega_dot0, n, T, alpha, beta)
    u = _linear_guess(P)
    t_mesh = np.linspace(0.0, T, nodes)
    guess = _finish(P, u, "ok", 0, math.nan)
    Y0 = guess.states(t_mesh).T[:19].copy()
    if not np.all(np.isfinite(Y0)):
        Y0 = np.zeros((19, nodes))
        Y0[15] = 1.0

    def fun(_t: Array, Y: Array) -> Array:
        Z = np.vstack([Y, np.zeros((1, Y.shape[1]))])
        return rotation_rhs(Z, alpha, beta)[:19]

    def bc(ya: Array, yb: Array) -> Array:
        z = _quat_z_axis(yb[15:19])
        return np.concatenate(
            [
                ya[0:3] - omega0,
                ya[3:6] - omega_dot0,
                ya[15:19] - np.array([1.0, 0.0, 0.0, 0.0]),
                [ya[12:15] @ P.q0],
                yb[0:3],
                yb[3:6],
                [P.e1 @ z, P.e2 @ z],
            ]
        )

    result = solve_bvp(fun, bc, t_mesh, Y0, tol=tol, max_nodes=20000)
    return bool(result.success), None, result
