r"""From the dough's planned twist to joint motion and torques: resolved rates, then RNEA.

Joint rates (redundancy by a weighted minimum norm). With the tool's body twist
``V_t = Ad_{g_to} V_so`` and the body Jacobian ``J`` (6 x n, n >= 6), the rates

    qdot = J# V_t,   J# = W^-1 J^T (J W^-1 J^T)^-1,   W = diag(1 / qdot_max^2)

minimise ``sum (qdot_i / qdot_max,i)^2``: every joint moves in proportion to its speed
limit, which is what keeps the velocity usage low at the release (the twist there is fixed by
the target, whatever the duration). Differentiating ``qdot = W^-1 J^T lambda`` with
``J W^-1 J^T lambda = V_t``:

    qddot = J# (Vdot_t - Jdot qdot) + (1 - J# J) W^-1 Jdot^T lambda,

exact, not a finite difference (the tests check it against one). ``q`` is integrated by
classical RK4 on ``qdot(q, t)``.

Torques carry the dough's load: the fingers apply the body wrench
``F_o = M_o Vdot_so + phi_o`` (Satici eq. (9)) to the dough, so the arm feels its reaction at
the tool, ``tau = RNEA(q, qdot, qddot) + J^T Ad_{g_ot}^T F_o`` (the power-conjugate map of
``V_so = Ad_{g_ot} V_t``; at rest it is :meth:`~tosscatch.grasp.GraspedSystem.holding_torques`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dgesv as _gesv

from tosscatch._validate import Array
from tosscatch.bodies.dough import Dough
from tosscatch.errors import RobotError
from tosscatch.lie import adjoint, fast
from tosscatch.robots import Robot

__all__ = ["JointMotion", "TwistFunction", "dough_wrench", "resolve_motion", "weighted_rates"]

TwistFunction = Callable[[float, Array], tuple[Array, Array]]
"""``(t, R_so) -> (V_so, Vdot_so)``: the dough's body twist and its rate at ``t`` [s] when
the dough's orientation is ``R_so`` (the linear part is planned in the world frame)."""

_SPEED_CAP = 1e3  # [rad/s] weight of a joint without a speed limit
_EYE6 = np.eye(6)


@dataclass(frozen=True)
class JointMotion:
    """Joint samples of a planned motion, uniform in time.

    Attributes:
        t: times (N,) [s]. q, qdot, qddot: (N, n) [rad, rad/s, rad/s^2].
        tau: joint torques with the load (N, n) [N m].
        g_st: tool poses (N, 4, 4). V_st: tool body twists (N, 6).
        g_so: dough poses (N, 4, 4). V_so, Vdot_so: dough body twist and its rate (N, 6).
        F_o: the fingers' body wrench on the dough (N, 6) [N, N m] (zero without a load).
        sigma_min: smallest singular value of the body Jacobian per sample (N,).
    """

    t: Array
    q: Array
    qdot: Array
    qddot: Array
    tau: Array
    g_st: Array
    V_st: Array
    g_so: Array
    V_so: Array
    Vdot_so: Array
    F_o: Array
    sigma_min: Array


def _weights(robot: Robot) -> Array:
    vmax = np.asarray(robot.velocity_limits, dtype=float)
    return np.where(np.isfinite(vmax), vmax, _SPEED_CAP) ** 2  # W^-1 diagonal


def _solve(A: Array, B: Array) -> Array:
    """``A^-1 B`` by LAPACK's ``gesv`` (what ``numpy.linalg.solve`` calls, without its
    per-call dispatch of some 15 us, which the resolved rates pay five times per sample).

    Raises:
        numpy.linalg.LinAlgError: ``A`` singular.
    """
    _, _, x, info = _gesv(A, B)
    if info != 0:
        raise np.linalg.LinAlgError("Singular matrix")
    return np.asarray(x)


def weighted_rates(J: Array, W_inv: Array, V: Array) -> tuple[Array, Array, Array]:
    """``(qdot, J#, lambda)`` of the weighted minimum-norm rates (module docstring)."""
    JW = J * W_inv  # J W^-1
    S = JW @ J.T
    lam = _solve(S, V)
    pinv = JW.T @ _solve(S, _EYE6)
    return np.asarray(JW.T @ lam), np.asarray(pinv), np.asarray(lam, dtype=np.float64)


def dough_wrench(dough: Dough, R_so: Array, V_so: Array, Vdot_so: Array, gravity: float) -> Array:
    """``F_o = M_o Vdot_so + phi_o`` (Satici eq. (9)) of the dough held with constant shape."""
    return dough.mass_matrix(0.0) @ Vdot_so + dough.bias_wrench(R_so, V_so, 0.0, gravity)


def _load(dough: Dough | None, gravity: float) -> Callable[[Array, Array, Array], Array] | None:
    """:func:`dough_wrench` of ``dough`` as a function of ``(R_so, V_so, Vdot_so)``; for a
    rigid dough the same arithmetic without the per-call checks (``dI/dt = 0``: the
    Euler-Poincare torque is ``w x I w``), else :func:`dough_wrench` itself."""
    if dough is None:
        return None
    if not dough.is_rigid:
        return lambda R, V, Vd: dough_wrench(dough, R, V, Vd, gravity)
    M_o = dough.mass_matrix(0.0)
    I, mg = M_o[3:, 3:], dough.mass * gravity

    def rigid(R_so: Array, V_so: Array, Vdot_so: Array) -> Array:
        v, w = V_so[:3], V_so[3:]
        phi = np.empty(6)
        phi[:3] = dough.mass * fast.cross(w, v) + mg * R_so[2, :]
        phi[3:] = fast.cross(w, I @ w)
        return M_o @ Vdot_so + phi

    return rigid


def resolve_motion(
    robot: Robot,
    q0: Array,
    g_to: Array,
    twist: TwistFunction,
    t: Array,
    *,
    dough: Dough | None,
    gravity: float,
) -> JointMotion:
    """Integrate the joint motion that gives the dough the body twist ``twist`` on ``t``.

    Args:
        robot: the arm. q0: joint angles at ``t[0]`` (n,) [rad].
        g_to: the dough's pose in the tool frame (4, 4).
        twist: the planned dough twist (:data:`TwistFunction`).
        t: uniform sample times (N,) [s].
        dough: the load carried (None: the hand is empty, the dough has left).
        gravity: gamma [m/s^2] on the dough.
    """
    W_inv = _weights(robot)
    Ad_to = adjoint(g_to)
    Ad_ot = np.linalg.inv(Ad_to)
    R_to = g_to[:3, :3]

    kinematics = robot.kinematics_unchecked  # q stays finite: the samples are checked below
    load = _load(dough, gravity)

    def rates(q: Array, time: float) -> Array:
        T, J = kinematics(q)
        R_so = T[:3, :3] @ R_to
        V_so, _ = twist(time, R_so)
        JW = J * W_inv
        return JW.T @ _solve(JW @ J.T, Ad_to @ V_so)

    N, n = len(t), robot.n
    out = {k: np.zeros((N, n)) for k in ("q", "qdot", "qddot", "tau")}
    six = {k: np.zeros((N, 6)) for k in ("V_st", "V_so", "Vdot_so", "F_o")}
    g_st, g_so, sigma = np.zeros((N, 4, 4)), np.zeros((N, 4, 4)), np.zeros(N)
    q = np.array(q0, dtype=float)
    for i, time in enumerate(t):
        if i > 0:  # classical RK4 on qdot(q, t)
            h = float(t[i] - t[i - 1])
            t0 = float(t[i - 1])
            k1 = rates(q, t0)
            k2 = rates(q + 0.5 * h * k1, t0 + 0.5 * h)
            k3 = rates(q + 0.5 * h * k2, t0 + 0.5 * h)
            k4 = rates(q + h * k3, t0 + h)
            q = q + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if not np.all(np.isfinite(q)):
            raise RobotError("q", f"the resolved joint motion is not finite at t = {time}")
        T, J = kinematics(q)
        R_so = T[:3, :3] @ R_to
        V_so, Vdot_so = twist(float(time), R_so)
        V_t = Ad_to @ V_so
        qd, pinv, lam = weighted_rates(J, W_inv, V_t)
        Jdot = robot.body_jacobian_dot_unchecked(q, qd)
        qdd = pinv @ (Ad_to @ Vdot_so - Jdot @ qd)
        qdd += (np.eye(n) - pinv @ J) @ (W_inv * (Jdot.T @ lam))
        tau = robot.inverse_dynamics_unchecked(q, qd, qdd)
        F_o = np.zeros(6)
        if load is not None:
            F_o = load(R_so, V_so, Vdot_so)
            tau = tau + J.T @ (Ad_ot.T @ F_o)
        out["q"][i], out["qdot"][i], out["qddot"][i], out["tau"][i] = q, qd, qdd, tau
        six["V_st"][i], six["V_so"][i], six["Vdot_so"][i], six["F_o"][i] = V_t, V_so, Vdot_so, F_o
        g_st[i], g_so[i] = T, T @ g_to
        sigma[i] = np.linalg.svd(J, compute_uv=False)[-1]
    return JointMotion(
        t=np.asarray(t, dtype=float),
        g_st=g_st,
        g_so=g_so,
        sigma_min=sigma,
        **out,
        **six,
    )
