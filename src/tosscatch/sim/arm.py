"""Integrating the free arm dynamics ``M qdd + C qd + N = tau`` with a held torque.

The controller runs at a fixed period and holds its torque over the period (zero-order
hold). The plant is integrated over that period by classical RK4 on ``(q, qdot)`` with the
articulated-body algorithm (Pinocchio ``aba``) at the four stages, or by semi-implicit
(symplectic) Euler ``qd+ = qd + dt qdd(q, qd); q+ = q + dt qd+``, which can reuse the
controller's own ``M``, ``C``, ``N`` and costs no extra dynamics evaluation.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pinocchio as pin

from tosscatch._validate import Array
from tosscatch.robots import Robot

Integrator = Literal["rk4", "euler"]


def step_rk4(robot: Robot, q: Array, qd: Array, tau: Array, dt: float) -> tuple[Array, Array]:
    """One RK4 step of the arm with torque ``tau`` held over ``dt`` [s].

    Inputs must be finite float64 arrays of shape (n,) (no checks: hot path). Calls
    Pinocchio's ``aba`` directly four times.
    """
    model, data = robot.model, robot.data
    a1 = pin.aba(model, data, q, qd, tau)
    v2 = qd + 0.5 * dt * a1
    a2 = pin.aba(model, data, q + 0.5 * dt * qd, v2, tau)
    v3 = qd + 0.5 * dt * a2
    a3 = pin.aba(model, data, q + 0.5 * dt * v2, v3, tau)
    v4 = qd + dt * a3
    a4 = pin.aba(model, data, q + dt * v3, v4, tau)
    q_next = q + (dt / 6.0) * (qd + 2.0 * v2 + 2.0 * v3 + v4)
    qd_next = qd + (dt / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q_next, qd_next


def step_euler(
    M: Array, C: Array, N: Array, q: Array, qd: Array, tau: Array, dt: float
) -> tuple[Array, Array]:
    """One semi-implicit Euler step from the terms ``M``, ``C``, ``N`` at ``(q, qd)``."""
    qdd = np.linalg.solve(M, tau - C @ qd - N)
    qd_next = qd + dt * qdd
    return q + dt * qd_next, qd_next
