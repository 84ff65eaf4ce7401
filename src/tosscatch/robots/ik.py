"""Damped least-squares inverse kinematics on SE(3).

Iteration (Levenberg-Marquardt on the body error, Murray-Li-Sastry conventions)::

    e   = log(g_st(q)^-1 T_target)^vee          body twist to the target, [v; w]
    dq  = J_b^T (J_b J_b^T + lambda^2 I)^-1 e     J_b the body Jacobian at q
    q  <- q + dq (step scaled down to at most ``max_step`` rad), clipped to the joint limits

Clipping can stall a descent against a limit far from any solution; then up to ``restarts``
more descents start from seeded random configurations inside the limits. With
``stall_window = w > 0`` a descent also stops once, in each of its last ``w`` iterations, the
limits clipped its step and its excess over the tolerances has not halved over them (one
pressed against a limit creeps along it; a descent that wanders far from the target without
touching a limit is left alone, it may still converge): it is reported as not converged, as
it would be after ``max_iterations``, at a fraction of the cost. Nothing assumes a
number of joints (6-DoF arms have one solution branch per start, redundant ones a family).

To first order ``g_st(q + dq) = g_st(q) exp(J_b dq)``, so a full-rank step with
``lambda -> 0`` removes the error ``e``. Success is decided from the position and rotation
residuals recomputed with a fresh forward kinematics call after the loop, not from the loop
exit.

A descent of the tool frame with ``lambda > 0`` runs as one compiled call (:func:`_dls_chain`,
on the arm's :class:`~tosscatch.robots.chain.Chain`; the logs follow Pinocchio 4.1's
``log3``/``log6`` branch for branch, the step solves by Cholesky); other frames, ``lambda = 0``
and the tests' reference use Pinocchio (:func:`_dls`). The two agree to rounding step by
step; a long descent against a limit or near a singularity can amplify that rounding.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pinocchio as pin
from numba import njit

from tosscatch import _validate as v
from tosscatch._gauss import cholesky_in_place, cholesky_solve_in_place
from tosscatch._validate import Array
from tosscatch.errors import RobotError
from tosscatch.robots.chain import tool_kinematics_into
from tosscatch.robots.robot import Robot

__all__ = ["IKResult", "inverse_kinematics"]


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`inverse_kinematics`.

    Attributes:
        q: final joint positions, shape (n,) [rad or m].
        status: ``"converged"`` when both residuals are within tolerance, else
            ``"max_iterations"`` (the budget spent, or every descent stalled).
        position_error: ``|p(q) - p_target|`` [m], recomputed after the loop.
        rotation_error: ``|log(R(q)^T R_target)|`` [rad], recomputed after the loop.
        iterations: iterations used, over every descent.
        restarts_used: random restarts made before the returned solution (0: from ``q0``).
    """

    q: Array
    status: Literal["converged", "max_iterations"]
    position_error: float
    rotation_error: float
    iterations: int
    restarts_used: int = 0

    @property
    def converged(self) -> bool:
        """Whether the residuals are within the requested tolerances."""
        return self.status == "converged"


_EYE6 = np.eye(6)
_UNBOUNDED_START = math.pi  # [rad] random restarts of unlimited joints: in [-pi, pi]


def _random_start(rng: np.random.Generator, lower: Array, upper: Array) -> Array:
    lo = np.where(np.isfinite(lower), lower, -_UNBOUNDED_START)
    hi = np.where(np.isfinite(upper), upper, _UNBOUNDED_START)
    return rng.uniform(lo, hi)


_EPS = float(np.finfo(float).eps)
_PREC2 = _EPS ** (1.0 / 3.0)  # Pinocchio's TaylorSeriesExpansion precision<2>


@njit(cache=True)
def _log3_near_pi(Rn: Array, tr: float, out: Array) -> float:
    """Pinocchio's ``log3`` for ``cos(theta) < -1 + prec``: angle and axis from the largest
    of ``2 R_kk - tr + 1`` (``out`` the rotation vector; returns the angle)."""
    val = np.empty(3)
    for k in range(3):
        val[k] = 2.0 * Rn[k, k] - tr + 1.0
    if val[0] >= val[1]:
        i0 = 0 if val[0] >= val[2] else 2
    else:
        i0 = 1 if val[1] >= val[2] else 2
    i1, i2 = (i0 + 1) % 3, (i0 + 2) % 3
    sign = 1.0 if Rn[i2, i1] >= Rn[i1, i2] else -1.0
    s = math.sqrt(val[i0] + _EPS + _EPS * _EPS) * sign
    out[i0] = s / 2.0
    out[i1] = 1.0 / (2.0 * s) * (Rn[i1, i0] + Rn[i0, i1])
    out[i2] = 1.0 / (2.0 * s) * (Rn[i2, i0] + Rn[i0, i2])
    w = 1.0 / (2.0 * s) * (Rn[i2, i1] - Rn[i1, i2])
    norm = math.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2])
    theta = 2.0 * math.atan2(norm, w)
    for k in range(3):
        out[k] = theta * (out[k] / norm)
    return theta


@njit(cache=True)
def _log3(R: Array, out: Array) -> float:
    """``out = log(R)^vee`` (3,) and returns the angle ``theta`` in [0, pi] (Pinocchio's
    ``log3``: renormalised ``R``, Taylor series near 0, the symmetric part near pi)."""
    Rn = np.empty((3, 3))
    for c in range(2):
        norm = math.sqrt(R[0, c] ** 2 + R[1, c] ** 2 + R[2, c] ** 2)
        for r in range(3):
            Rn[r, c] = R[r, c] / norm
    for c, a, b in ((2, 0, 1), (0, 1, 2)):  # col 2 = col 0 x col 1, then col 0 = col 1 x col 2
        Rn[0, c] = Rn[1, a] * Rn[2, b] - Rn[2, a] * Rn[1, b]
        Rn[1, c] = Rn[2, a] * Rn[0, b] - Rn[0, a] * Rn[2, b]
        Rn[2, c] = Rn[0, a] * Rn[1, b] - Rn[1, a] * Rn[0, b]
    tr = Rn[0, 0] + Rn[1, 1] + Rn[2, 2]
    cos_value = (tr - 1.0) / 2.0
    if cos_value < -1.0 + _PREC2:
        return _log3_near_pi(Rn, tr, out)
    expansion = math.sqrt(2.0 * (1.0 - cos_value) + _EPS * _EPS)
    theta = math.acos(cos_value) if tr <= 3.0 - _PREC2 else expansion
    a0 = 0.5 * (Rn[2, 1] - Rn[1, 2])
    a1 = 0.5 * (Rn[0, 2] - Rn[2, 0])
    a2 = 0.5 * (Rn[1, 0] - Rn[0, 1])
    n2 = a0 * a0 + a1 * a1 + a2 * a2
    t = theta / math.sin(theta) if theta >= _PREC2 else 1.0 + n2 / 6.0 + n2 * n2 * 3.0 / 40.0
    out[0], out[1], out[2] = t * a0, t * a1, t * a2
    return theta


@njit(cache=True)
def _log6(R: Array, p: Array, out: Array) -> None:
    """``out = log([R, p])^vee = [v; w]`` (6,) (Pinocchio's ``log6``)."""
    w = np.empty(3)
    theta = _log3(R, w)
    a0 = 0.5 * (R[2, 1] - R[1, 2])
    a1 = 0.5 * (R[0, 2] - R[2, 0])
    a2 = 0.5 * (R[1, 0] - R[0, 1])
    t2 = a0 * a0 + a1 * a1 + a2 * a2
    st, ct = math.sin(theta), math.cos(theta)
    if R[0, 0] + R[1, 1] + R[2, 2] >= 3.0 - _PREC2:
        alpha = 1.0 - t2 / 12.0 - t2 * t2 / 720.0
        beta = 1.0 / 12.0 + t2 / 720.0
    else:
        alpha = theta * st / (2.0 * (1.0 - ct))
        beta = 1.0 / (theta * theta) - st / (2.0 * theta * (1.0 - ct))
    wp = beta * (w[0] * p[0] + w[1] * p[1] + w[2] * p[2])
    out[0] = alpha * p[0] - 0.5 * (w[1] * p[2] - w[2] * p[1]) + wp * w[0]
    out[1] = alpha * p[1] - 0.5 * (w[2] * p[0] - w[0] * p[2]) + wp * w[1]
    out[2] = alpha * p[2] - 0.5 * (w[0] * p[1] - w[1] * p[0]) + wp * w[2]
    out[3], out[4], out[5] = w[0], w[1], w[2]


@njit(cache=True)
def _body_error(g: Array, T_target: Array, R: Array, p: Array) -> tuple[float, float]:
    """``R, p`` of ``g^-1 T_target`` and ``(|p_g - p_target|, |log3(R)|)``."""
    for a in range(3):
        for b in range(3):
            R[a, b] = g[0, a] * T_target[0, b] + g[1, a] * T_target[1, b]
            R[a, b] += g[2, a] * T_target[2, b]
        p[a] = g[0, a] * (T_target[0, 3] - g[0, 3]) + g[1, a] * (T_target[1, 3] - g[1, 3])
        p[a] += g[2, a] * (T_target[2, 3] - g[2, 3])
    d0, d1, d2 = g[0, 3] - T_target[0, 3], g[1, 3] - T_target[1, 3], g[2, 3] - T_target[2, 3]
    w = np.empty(3)
    _log3(R, w)
    r_err = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2), r_err


@njit(cache=True)
def _spd_solve(A: Array, b: Array) -> Array:
    """``A^-1 b`` for a symmetric positive definite ``A`` by Cholesky (``A`` overwritten by
    its factor ``L``; ``J J^T + lambda^2 I`` is one for ``lambda > 0`` or a full-rank ``J``;
    all NaN where a pivot is not positive)."""
    y = b.copy()
    if not cholesky_in_place(A):
        y[:] = np.nan
        return y
    cholesky_solve_in_place(A, y)
    return y


@njit(cache=True)
def _damped_step(J: Array, err: Array, lam: float, step_max: float, dq: Array) -> None:
    """``dq = J^T (J J^T + lam^2 I)^-1 err``, scaled to at most ``step_max`` (inf-norm)."""
    n = J.shape[1]
    A = np.empty((6, 6))
    for a in range(6):
        for b in range(6):
            acc = 0.0
            for k in range(n):
                acc += J[a, k] * J[b, k]
            A[a, b] = acc + (lam * lam if a == b else 0.0)
    y = _spd_solve(A, err)
    largest = 0.0
    for k in range(n):
        dq[k] = J[0, k] * y[0] + J[1, k] * y[1] + J[2, k] * y[2]
        dq[k] += J[3, k] * y[3] + J[4, k] * y[4] + J[5, k] * y[5]
        largest = max(largest, abs(dq[k]))
    if largest > step_max:
        for k in range(n):
            dq[k] *= step_max / largest


@njit(cache=True)
def _dls_chain(
    placements: Array, axes: Array, revolute: Array, mass: Array, com: Array,
    inertia: Array, tool: Array, support: int, gravity: Array, lower: Array, upper: Array,
    T_target: Array, q0: Array, tol_p: float, tol_r: float, max_iterations: int,
    lam: float, step_max: float, stall: int,
) -> tuple[Array, int, float]:  # fmt: skip
    """:func:`_dls` of the chain's tool frame as one compiled call (the chain's arrays
    first, as ``Chain.arrays()``; its dynamics fields are unused)."""
    n = q0.shape[0]
    q = q0.copy()
    T, S, E = np.empty((n, 4, 4)), np.empty((n, 6)), np.empty((2, 4, 4))
    g, J = np.empty((4, 4)), np.empty((6, n))
    R, p, err, dq = np.empty((3, 3)), np.empty(3), np.empty(6), np.empty(n)
    history = np.empty(max_iterations)
    iterations, excess, clipped = 0, math.inf, 0
    for it in range(1, max_iterations + 1):
        iterations = it
        tool_kinematics_into(placements, axes, revolute, tool, support, q, T, S, E, g, J)
        p_err, r_err = _body_error(g, T_target, R, p)
        excess = max(p_err / tol_p - 1.0, r_err / tol_r - 1.0, 0.0)
        if excess <= 0.0:
            break
        if stall > 0:
            history[it - 1] = excess
            if clipped >= stall and excess > 0.5 * history[it - 1 - stall]:
                break  # pressed against a limit, not halved in ``stall`` iterations
        _log6(R, p, err)
        _damped_step(J, err, lam, step_max, dq)
        moved = False
        for k in range(n):
            free = q[k] + dq[k]
            q[k] = min(max(free, lower[k]), upper[k])
            moved = moved or q[k] != free
        clipped = clipped + 1 if stall > 0 and moved else 0
    return q, iterations, excess


def _dls(
    robot: Robot, target: pin.SE3, q: Array,
    settings: tuple[int, float, float, int, float, float, int],
) -> tuple[Array, int, float]:  # fmt: skip
    """One damped least-squares descent (module docstring) from ``q``, inside the limits.

    Returns ``(q, iterations, excess)`` with ``excess`` the largest residual over its
    tolerance, relative (0 when both are within).
    """
    fid, tol_p, tol_r, max_iterations, lam, step_max, stall = settings
    lower, upper = robot.joint_limits
    model, data = robot.model, robot.data
    iterations = 0
    excess = math.inf
    history: list[float] = []  # the excess at every iteration (for the stall test)
    clipped = 0  # consecutive iterations whose step the limits clipped
    for iterations in range(1, max_iterations + 1):  # noqa: B007 - the count is reported
        pin.forwardKinematics(model, data, q)
        current = pin.updateFramePlacement(model, data, fid)
        p_err = float(np.linalg.norm(current.translation - target.translation))
        r_err = float(np.linalg.norm(pin.log3(current.rotation.T @ target.rotation)))
        excess = max(p_err / tol_p - 1.0, r_err / tol_r - 1.0, 0.0)
        if excess <= 0.0:
            break
        if stall > 0:
            history.append(excess)
            if clipped >= stall and excess > 0.5 * history[-1 - stall]:
                break  # pressed against a limit, not halved in ``stall`` iterations
        # Pinocchio's log6 is the fast path; tosscatch.lie.log_se3 validates and is slower.
        err = pin.log6(current.actInv(target)).vector  # body twist to the target, [v; w]
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL)
        dq = J.T @ np.linalg.solve(J @ J.T + lam**2 * _EYE6, err)
        largest = float(np.max(np.abs(dq)))
        if largest > step_max:
            dq *= step_max / largest
        q_free = q + dq
        q = np.clip(q_free, lower, upper)
        clipped = clipped + 1 if stall > 0 and not np.array_equal(q, q_free) else 0
    return q, iterations, excess


def _chain_descent(
    robot: Robot, T_target: Array, settings: tuple[int, float, float, int, float, float, int]
) -> Callable[[Array], tuple[Array, int, float]]:
    """:func:`_dls` of the tool frame from a start, as the compiled :func:`_dls_chain`."""
    _, tol_p, tol_r, max_iterations, lam, step_max, stall = settings
    arrays = robot.chain.arrays()
    lower, upper = (np.ascontiguousarray(b, dtype=float) for b in robot.joint_limits)
    T = np.ascontiguousarray(T_target, dtype=float)

    def descend(start: Array) -> tuple[Array, int, float]:
        q, used, excess = _dls_chain(
            *arrays, lower, upper, T, np.ascontiguousarray(start, dtype=float),
            tol_p, tol_r, max_iterations, lam, step_max, stall,
        )  # fmt: skip
        return q, int(used), float(excess)

    return descend


def inverse_kinematics(
    robot: Robot,
    T_target: Any,
    q0: Any,
    *,
    frame: str = "tool",
    tol_position: float = 1e-9,
    tol_rotation: float = 1e-9,
    max_iterations: int = 200,
    damping: float = 1e-4,
    max_step: float = 0.5,
    restarts: int = 16,
    seed: int = 0,
    stall_window: int = 0,
) -> IKResult:
    """Find ``q`` with ``fk(q, frame) = T_target`` by damped least squares from ``q0``.

    Args:
        robot: the robot.
        T_target: target pose of ``frame`` in the base frame, shape (4, 4).
        q0: initial guess, shape (n,); for a redundant arm the solution stays near it.
        frame: frame to place.
        tol_position: position tolerance [m], > 0.
        tol_rotation: rotation tolerance [rad], > 0.
        max_iterations: iteration budget, >= 1.
        damping: ``lambda`` [-], >= 0 (small: near-Newton steps; larger: robust near
            singularities).
        max_step: largest joint step per iteration (infinity norm) [rad], > 0.
        restarts: further descents, each from a seeded random configuration inside the
            limits (unlimited joints in [-pi, pi]), tried only while no earlier one converged;
            the best is returned.
        seed: seed of those starts (same inputs, same result).
        stall_window: iterations, each clipped by the limits, over which a descent must
            halve its excess over the tolerances or stop (module docstring), >= 0; 0 never
            stops early.

    Returns:
        An :class:`IKResult` (an unreachable target is ``"max_iterations"``, not an error).

    Raises:
        RobotError: naming the offending argument.
    """
    T_t = v.transform(T_target, "T_target", RobotError)
    q = v.vector(q0, robot.n, "q0", RobotError)
    fid = robot.frame_id(frame)
    tol_p = v.positive(tol_position, "tol_position", RobotError)
    tol_r = v.positive(tol_rotation, "tol_rotation", RobotError)
    lam = v.nonnegative(damping, "damping", RobotError)
    step_max = v.positive(max_step, "max_step", RobotError)
    if (
        isinstance(max_iterations, bool)
        or not isinstance(max_iterations, int)
        or max_iterations < 1
    ):
        raise RobotError("max_iterations", f"must be an integer >= 1, got {max_iterations!r}")
    lower, upper = robot.joint_limits
    if isinstance(restarts, bool) or not isinstance(restarts, int) or restarts < 0:
        raise RobotError("restarts", f"must be an integer >= 0, got {restarts!r}")
    if isinstance(stall_window, bool) or not isinstance(stall_window, int) or stall_window < 0:
        raise RobotError("stall_window", f"must be an integer >= 0, got {stall_window!r}")
    target = pin.SE3(T_t[:3, :3], T_t[:3, 3])
    settings = (fid, tol_p, tol_r, max_iterations, lam, step_max, stall_window)
    rng = np.random.default_rng(seed)
    best: tuple[float, Array, int] | None = None
    iterations = 0
    compiled = fid == robot.tool_frame_id and lam > 0.0  # Cholesky needs lambda > 0
    descend = _chain_descent(robot, T_t, settings) if compiled else None
    for attempt in range(restarts + 1):
        start = q if attempt == 0 else _random_start(rng, lower, upper)
        start = np.clip(start, lower, upper)
        if descend is not None:
            q_try, used, err = descend(start)
        else:
            q_try, used, err = _dls(robot, target, start, settings)
        iterations += used
        if best is None or err < best[0]:
            best = (err, q_try, attempt)
        if err <= 0.0:  # both residuals within tolerance
            break
    assert best is not None  # at least one attempt
    q = best[1]
    T_final = robot.fk(q, frame)
    p_err = float(np.linalg.norm(T_final[:3, 3] - T_t[:3, 3]))
    r_err = float(np.linalg.norm(pin.log3(T_final[:3, :3].T @ T_t[:3, :3])))
    ok = p_err <= tol_p and r_err <= tol_r
    return IKResult(
        q=q,
        status="converged" if ok else "max_iterations",
        position_error=p_err,
        rotation_error=r_err,
        iterations=iterations,
        restarts_used=best[2],
    )
