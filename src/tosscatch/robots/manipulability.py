"""The dynamic manipulability index of Satici Sec. VI and its gradient.

Definition (Satici Sec. VI, after eq. (17)): with the body Jacobian ``J`` of the tool and the
joint-space mass matrix ``M``,

    Jt = J M^-1,    A = Jt Jt^T,    w(q) = sqrt(det A).

With all six rows, ``w`` does not depend on whether the body or the spatial Jacobian is used:
``J^s = Ad_g J^b`` and ``det Ad_g = det(R)^2 = 1``.

Gradient (derived here; the paper only names it ``grad sqrt(det(Jt Jt^T))``). Using
``d log det A = tr(A^-1 dA)`` and the symmetry of ``A``,

    dw/dq_k = w tr(A^-1 dJt_k Jt^T) = w <E, dJ_k> - w <Jt^T E, dM_k>,
    dJt_k = (dJ_k - Jt dM_k) M^-1,   E = A^-1 Jt M^-1   (<X, Y> = sum X * Y),

where ``dJ_k = dJ/dq_k`` and ``dM_k = dM/dq_k``. Both come from Pinocchio's time-variation
quantities evaluated at the unit velocity ``qdot = e_k``: ``J_dot(q, e_k) = dJ/dq_k`` (the
derivative along ``e_k``), and, because ``Mdot - 2 C`` is skew-symmetric,
``Mdot = C + C^T`` so ``dM_k = C(q, e_k) + C(q, e_k)^T`` (``C`` is linear in ``qdot``).
One ``computeCoriolisMatrix`` call per joint gives both. The tests compare the result with
central finite differences of :func:`dynamic_manipulability`.

Where ``A`` is singular (fewer than six independent task directions), ``w = 0`` and ``w`` is
not differentiable; the gradient is then returned as zeros.

Along a trajectory (:func:`dynamic_manipulability_along`), one compiled call evaluates the
index at every sample from the arm's chain (:mod:`tosscatch.robots.chain`: ``J`` and ``M`` of
one forward pass), ``X = M^-1 J^T`` by Gaussian elimination and ``w = |det R|`` of the
Householder QR ``X = Q R`` (``det A = det(X^T X) = det(R)^2``; forming ``A`` squares the
condition number of ``X``), instead of two Pinocchio calls and four NumPy calls per sample.
Against exact rational arithmetic on the same ``J`` and ``M`` it is within about 2e-14
(relative); the per-sample :func:`dynamic_manipulability` stays its reference (the tests
compare them: the chain's and Pinocchio's terms alone move the index by up to about 2e-12).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numba import njit

from tosscatch import _validate as v
from tosscatch._gauss import solve_in_place
from tosscatch._validate import Array
from tosscatch.errors import RobotError
from tosscatch.robots.chain import _composite_column, _forward, _tool_terms, _world_inertia
from tosscatch.robots.robot import Robot

__all__ = [
    "dynamic_manipulability",
    "dynamic_manipulability_along",
    "dynamic_manipulability_gradient",
    "dynamic_manipulability_unchecked",
    "task_manipulability",
]

_LOCAL = pin.ReferenceFrame.LOCAL


def _rows(rows: Sequence[int] | None) -> list[int] | slice:
    if rows is None:
        return slice(None)  # all six rows, without a fancy-indexing copy
    out = [int(r) for r in rows]
    if not out or len(set(out)) != len(out) or any(r < 0 or r > 5 for r in out):
        raise RobotError("rows", f"must be distinct task-row indices in 0..5, got {list(rows)}")
    return out


def _j_minv(robot: Robot, q: Array, fid: int, rows: list[int] | slice) -> tuple[Array, Array]:
    """``(J[rows], M^-1)`` at ``q``."""
    model, data = robot.model, robot.data
    J = pin.computeFrameJacobian(model, data, q, fid, _LOCAL)[rows]
    Minv = robot._symmetric_from_upper(pin.computeMinverse(model, data, q))
    return J, Minv


def _index(Jt: Array) -> tuple[float, Array | None]:
    A = Jt @ Jt.T  # symmetric positive semi-definite
    det = float(np.linalg.det(A))
    if not det > 0.0:  # singular (or rounding made it slightly negative)
        return 0.0, None
    return math.sqrt(det), A


def task_manipulability(Jt: Array) -> float:
    """``w = sqrt(det(Jt Jt^T))`` of a task Jacobian ``Jt = J M^-1`` already at hand (>= 0).

    The index of :func:`dynamic_manipulability` for callers that have ``Jt`` (a control
    loop); no input checks.
    """
    return _index(Jt)[0]


def dynamic_manipulability(
    robot: Robot, q: Any, *, frame: str = "tool", rows: Sequence[int] | None = None
) -> float:
    """``w(q) = sqrt(det(J M^-1 (J M^-1)^T))`` (Satici Sec. VI), >= 0.

    Args:
        robot: the robot.
        q: joint positions, shape (n,) [rad].
        frame: the frame whose body Jacobian is used (the tool by default).
        rows: task rows of the body Jacobian to keep (default all six, ``[v; w]`` order).

    Raises:
        RobotError: bad ``q``, unknown ``frame`` or ``rows``.
    """
    fid = robot.frame_id(frame)
    qv = v.vector(q, robot.n, "q", RobotError)
    J, Minv = _j_minv(robot, qv, fid, _rows(rows))
    return task_manipulability(J @ Minv)


def dynamic_manipulability_unchecked(robot: Robot, q: Array, frame_id: int) -> float:
    """Fast path of :func:`dynamic_manipulability` (all six rows): no input checks.

    For hot loops only: ``q`` must be a finite float64 array of shape (n,) and ``frame_id`` a
    valid Pinocchio frame index (:attr:`Robot.tool_frame_id` for the tool). Same value as
    :func:`dynamic_manipulability` (the tests compare them).
    """
    J, Minv = _j_minv(robot, q, frame_id, slice(None))
    return task_manipulability(J @ Minv)


@njit(cache=True)
def _gram_root_in_place(X: Array) -> float:
    """``sqrt(det(X^T X))`` of ``X`` (n, r), ``n >= r``, as ``prod |R_ii|`` of its Householder
    QR (destroying ``X``): without forming ``X^T X``, whose condition number is the square of
    ``X``'s; 0 where a column is exactly dependent on the earlier ones."""
    n, r = X.shape
    w = 1.0
    for c in range(r):
        norm2 = 0.0
        for i in range(c, n):
            norm2 += X[i, c] * X[i, c]
        alpha = math.sqrt(norm2)
        if alpha == 0.0:
            return 0.0
        w *= alpha  # |R_cc|
        if X[c, c] > 0.0:  # reflect onto -sign(x_c) alpha e_c: no cancellation in v_c
            alpha = -alpha
        X[c, c] -= alpha  # v = x - alpha e_c, |v|^2 = 2 (norm2 - alpha x_c)
        vv = 2.0 * (norm2 - alpha * (X[c, c] + alpha))
        for j in range(c + 1, r):
            d = 0.0
            for i in range(c, n):
                d += X[i, c] * X[i, j]
            f = 2.0 * d / vv
            for i in range(c, n):
                X[i, j] -= f * X[i, c]
    return w


@njit(cache=True)
def index_of_terms(J: Array, M: Array, X: Array) -> float:
    """``w = sqrt(det(A))``, ``A = J M^-1 M^-1 J^T = X^T X`` with ``X = M^-1 J^T`` (n, 6),
    of a body Jacobian ``J`` (6, n) and a mass matrix ``M`` (n, n), ``n >= 6``, which it
    destroys (``X`` scratch)."""
    X[:, :] = J.T
    if not solve_in_place(M, X):  # a singular M: no index
        return 0.0
    return _gram_root_in_place(X)


@njit(cache=True)
def _mass_matrix_into(
    T: Array, S: Array, mass: Array, com: Array, inertia: Array, M: Array
) -> None:  # fmt: skip
    """``M`` (n, n) by composite inertias, ``M_im = S_i . Yc_m S_m`` (the chain's CRBA without
    its Coriolis and gravity terms), from the forward pass's ``T`` and ``S``."""
    n = S.shape[0]
    Yc, Y = np.zeros((6, 6)), np.empty((6, 6))
    RI, u = np.empty((3, 3)), np.empty(6)
    for m in range(n - 1, -1, -1):
        _world_inertia(T[m], mass[m], com[m], inertia[m], RI, Y)
        _composite_column(Yc, Y, S, m, u, M)


@njit(cache=True)
def manipulability_along(
    placements: Array, axes: Array, revolute: Array, mass: Array, com: Array,
    inertia: Array, tool: Array, support: int, gravity: Array, q: Array, w: Array,
) -> None:  # fmt: skip
    """Fill ``w`` (N,) with the tool's index at every row of ``q`` (N, n) (module docstring;
    the chain's arrays first, :meth:`~tosscatch.robots.chain.Chain.arrays`)."""
    n = q.shape[1]
    if n < 6:  # fewer joints than task rows: A is singular
        w[:] = 0.0
        return
    zero = np.zeros(n)  # qdot: V and Sdot of the forward pass vanish
    T, SV = np.empty((n, 4, 4)), np.empty((3, n, 6))
    S, V, Sdot = SV[0], SV[1], SV[2]
    g_st, J, Jdot = np.empty((4, 4)), np.empty((6, n)), np.empty((6, n))
    M, X = np.empty((n, n)), np.empty((n, 6))
    for s in range(q.shape[0]):
        _forward(placements, axes, revolute, q[s], zero, T, S, V, Sdot)
        _tool_terms(T, S, V, tool, support, g_st, J, Jdot)
        _mass_matrix_into(T, S, mass, com, inertia, M)
        w[s] = index_of_terms(J, M, X)


def dynamic_manipulability_along(robot: Robot, q: Any, *, compiled: bool = True) -> Array:
    """:func:`dynamic_manipulability` of the tool (all six rows) at every sample of a
    trajectory ``q`` (N, n) [rad], shape (N,).

    ``compiled=False``: the per-sample :func:`dynamic_manipulability` (the reference).

    Raises:
        RobotError: ``q`` not a finite (N, n) array.
    """
    qa = np.asarray(q, dtype=float)
    if qa.ndim != 2 or qa.shape[1] != robot.n:
        raise RobotError("q", f"must have shape (N, {robot.n}), got {qa.shape}")
    if not np.all(np.isfinite(qa)):
        raise RobotError("q", "must be finite")
    if not compiled:
        return np.array([dynamic_manipulability(robot, row) for row in qa], dtype=float)
    w = np.empty(len(qa))
    manipulability_along(*robot.chain.arrays(), np.ascontiguousarray(qa), w)
    return w


def dynamic_manipulability_gradient(
    robot: Robot, q: Any, *, frame: str = "tool", rows: Sequence[int] | None = None
) -> Array:
    """Gradient ``dw/dq`` of :func:`dynamic_manipulability`, shape (n,) [1/rad].

    Analytic (see the module docstring); zeros where ``w = 0``.

    Raises:
        RobotError: bad ``q``, unknown ``frame`` or ``rows``.
    """
    fid = robot.frame_id(frame)
    qv = v.vector(q, robot.n, "q", RobotError)
    task = _rows(rows)
    J, Minv = _j_minv(robot, qv, fid, task)
    Jt = J @ Minv
    w, A = _index(Jt)
    n = robot.n
    if A is None or w == 0.0:
        return np.zeros(n)
    E = np.linalg.solve(A, Jt) @ Minv  # A^-1 Jt M^-1, shape (r, n)
    F = Jt.T @ E  # shape (n, n)
    F_sym = F + F.T
    grad = np.empty(n)
    model, data = robot.model, robot.data
    unit = np.zeros(n)
    for k in range(n):
        unit[:] = 0.0
        unit[k] = 1.0
        C_k = pin.computeCoriolisMatrix(model, data, qv, unit)  # also sets data.dJ for e_k
        pin.updateFramePlacement(model, data, fid)
        dJ_k = pin.getFrameJacobianTimeVariation(model, data, fid, _LOCAL)[task]
        # <Jt^T E, C + C^T> = <F + F^T, C>
        grad[k] = w * (float(np.vdot(E, dJ_k)) - float(np.vdot(F_sym, C_k)))
    return grad
