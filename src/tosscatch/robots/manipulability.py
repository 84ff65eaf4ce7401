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
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RobotError
from tosscatch.robots.robot import Robot

__all__ = [
    "dynamic_manipulability",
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
