"""The arm's drawing polyline and the tool's body twist at every sample of a run, in one
compiled call on the arm's chain (:mod:`tosscatch.robots.chain`).

A run folder holds, per sample, the base, joint and tool origins (``arm_points_world``) and
the tool's body twist ``V = J_body(q) qdot`` (``V_tool_body``); per sample through Pinocchio
that is 3300 forward passes and their Python calls on a default run. Here one kernel runs
the chain's forward pass at every row of ``q``: the joint origins are its joint frames'
translations (Pinocchio's ``oMi``: the joint's placement times its motion) and ``J qdot`` its
body Jacobian times the rates. :meth:`~tosscatch.robots.Robot.joint_origins_world` and
:meth:`~tosscatch.robots.Robot.body_jacobian` per sample stay the reference
(``compiled=False``; the tests compare them).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from tosscatch._validate import Array
from tosscatch.errors import RobotError
from tosscatch.robots import Robot
from tosscatch.robots.chain import tool_velocity_into

__all__ = ["arm_samples", "joint_origins_along", "tool_twists_along"]


@njit(cache=True)
def arm_samples(
    placements: Array, axes: Array, revolute: Array, tool: Array, support: int, q: Array,
    qdot: Array, points: Array, V: Array,
) -> None:  # fmt: skip
    """Fill ``points`` (N, n + 2, 3) with the base, joint and tool origins [m] and ``V``
    (N, 6) with the tool's body twist ``J_body qdot`` at every row of ``q``, ``qdot``
    (N, n) (the chain's kinematic arrays first)."""
    n = q.shape[1]
    T, SV = np.empty((n, 4, 4)), np.empty((3, n, 6))
    S, Vj, Sdot = SV[0], SV[1], SV[2]
    g_st, J, Jdot = np.empty((4, 4)), np.empty((6, n)), np.empty((6, n))
    for s in range(q.shape[0]):
        tool_velocity_into(
            placements, axes, revolute, tool, support, q[s], qdot[s], T, S, Vj, Sdot, g_st,
            J, Jdot,
        )  # fmt: skip
        for a in range(3):
            points[s, 0, a] = 0.0
            for i in range(n):
                points[s, i + 1, a] = T[i, a, 3]
            points[s, n + 1, a] = g_st[a, 3]
        for r in range(6):
            acc = 0.0
            for j in range(n):
                acc += J[r, j] * qdot[s, j]
            V[s, r] = acc


def _samples(robot: Robot, q: Array, qdot: Array) -> tuple[Array, Array]:
    c = robot.chain
    points = np.empty((len(q), robot.n + 2, 3))
    V = np.empty((len(q), 6))
    arm_samples(
        c.placements, c.axes, c.revolute, c.tool, c.support, q, qdot, points, V,
    )  # fmt: skip
    return points, V


def _checked(robot: Robot, x: object, field: str) -> Array:
    arr = np.ascontiguousarray(x, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != robot.n or not np.isfinite(arr).all():
        raise RobotError(field, f"must be a finite array of shape (N, {robot.n}), got {arr.shape}")
    return arr


def joint_origins_along(robot: Robot, q: object, *, compiled: bool = True) -> Array:
    """:meth:`~tosscatch.robots.Robot.joint_origins_world` at every row of ``q`` (N, n)
    [rad], shape (N, n + 2, 3) [m] (``compiled=False``: per sample, the reference).

    Raises:
        RobotError: ``q`` not a finite (N, n) array.
    """
    qa = _checked(robot, q, "q")
    if not compiled:
        return np.array([robot.joint_origins_world(x) for x in qa]).reshape(len(qa), -1, 3)
    return _samples(robot, qa, np.zeros_like(qa))[0]


def tool_twists_along(robot: Robot, q: object, qdot: object, *, compiled: bool = True) -> Array:
    """The tool's body twist ``J_body(q) qdot`` [m/s, rad/s] at every row of ``q`` and
    ``qdot`` (N, n), shape (N, 6) (``compiled=False``: per sample, the reference).

    Raises:
        RobotError: ``q`` or ``qdot`` not a finite (N, n) array, or of other lengths.
    """
    qa, qda = _checked(robot, q, "q"), _checked(robot, qdot, "qdot")
    if len(qa) != len(qda):
        raise RobotError("qdot", f"must have as many rows as q ({len(qa)}), got {len(qda)}")
    if not compiled:
        return np.array([robot.body_jacobian(x) @ v for x, v in zip(qa, qda, strict=True)])
    return _samples(robot, qa, qda)[1].reshape(len(qa), 6)
