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

Cost. Only the RK4 is sequential (each stage's ``q`` needs the previous stage's rates): a
profile that can fill its table for all the RK4's times at once (:class:`SampledTwist`: the
toss's, the brake's, the absorb's and the catch plan's) is integrated by one compiled call
(:func:`~._kernels.integrate_rates`: the stages' poses and Jacobians from the arm's compiled
chain, :mod:`tosscatch.robots.chain`, equal to Pinocchio's to rounding), and the rate at a
sample is the next step's first stage; ``qddot`` and the RNEA torques of every sample are a
second call (:func:`~._kernels.motion_torques`, ``Jdot`` from the chain), the load and the
torques' reaction term NumPy over all samples at once; ``sigma_min`` (an SVD per sample) is
computed only when read, and its least over a motion (what the toss plan checks) by a
compiled screen (:meth:`JointMotion.least_sigma`). The grasp's constant adjoints are
computed once per ``g_to`` (:func:`_grip`). The reference
(``compiled=False``, and every :data:`TwistFunction`) is the same algorithm on Pinocchio: its
kinematics per stage, the stage algebra by :func:`~._kernels.rk4_stage` (a table) or NumPy
(a function), ``Jdot`` and RNEA one Pinocchio call per sample.

Torques carry the dough's load: the fingers apply the body wrench
``F_o = M_o Vdot_so + phi_o`` (Satici eq. (9)) to the dough, so the arm feels its reaction at
the tool, ``tau = RNEA(q, qdot, qddot) + J^T Ad_{g_ot}^T F_o`` (the power-conjugate map of
``V_so = Ad_{g_ot} V_t``; at rest it is :meth:`~tosscatch.grasp.GraspedSystem.holding_torques`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Protocol, cast, runtime_checkable

import numpy as np
from scipy.linalg.lapack import dgesv as _gesv

from tosscatch._validate import Array
from tosscatch.bodies.dough import Dough
from tosscatch.errors import RobotError
from tosscatch.lie import fast
from tosscatch.planning.toss._kernels import (
    RATES_NON_FINITE,
    RATES_SINGULAR,
    integrate_rates,
    least_singular_sample,
    motion_torques,
    rk4_combine,
    rk4_stage,
)
from tosscatch.robots import Robot

__all__ = [
    "JointMotion",
    "SampledTwist",
    "TwistFunction",
    "TwistSamples",
    "dough_wrench",
    "resolve_motion",
    "weighted_rates",
]

TwistFunction = Callable[[float, Array], tuple[Array, Array]]
"""``(t, R_so) -> (V_so, Vdot_so)``: the dough's body twist and its rate at ``t`` [s] when
the dough's orientation is ``R_so`` (the linear part is planned in the world frame)."""


@dataclass(frozen=True)
class TwistSamples:
    """A planned dough twist's time-dependent parts at many times (a profile's table).

    The body twist at orientation ``R_so`` is ``V_so = [R^T v; w_b]`` with ``w_b = w``
    (``angular_world`` False) or ``R^T w``, and its rate ``Vdot_so = [R^T a - w_b x R^T v;
    w_b']`` with ``w_b' = w_dot`` or ``R^T w_dot`` (``d(R^T w)/dt = R^T w_dot - w_b x w_b``).

    Attributes:
        v_world, a_world: the dough centre's world velocity and acceleration (N, 3)
            [m/s, m/s^2].
        w, w_dot: angular velocity and its rate (N, 3) [rad/s, rad/s^2], in body or world
            coordinates (``angular_world``).
    """

    v_world: Array
    a_world: Array
    w: Array
    w_dot: Array
    angular_world: bool

    def body(self, R_so: Array) -> tuple[Array, Array]:
        """``(V_so, Vdot_so)`` (N, 6) each at orientations ``R_so`` (N, 3, 3)."""
        Rt = np.swapaxes(R_so, 1, 2)
        V, Vdot = np.empty((len(R_so), 6)), np.empty((len(R_so), 6))
        v_b = V[:, :3] = np.einsum("nij,nj->ni", Rt, self.v_world)
        if self.angular_world:
            V[:, 3:] = np.einsum("nij,nj->ni", Rt, self.w)
            Vdot[:, 3:] = np.einsum("nij,nj->ni", Rt, self.w_dot)
        else:
            V[:, 3:], Vdot[:, 3:] = self.w, self.w_dot
        Vdot[:, :3] = np.einsum("nij,nj->ni", Rt, self.a_world) - _cross_rows(V[:, 3:], v_b)
        return V, Vdot


def _cross_rows(a: Array, b: Array) -> Array:
    """``a x b`` row by row, both (N, 3) (``np.cross``'s arithmetic without its dispatch)."""
    out = np.empty(a.shape)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


@runtime_checkable
class SampledTwist(Protocol):
    """A twist profile evaluated at many times at once (faster than a :data:`TwistFunction`,
    whose twist :func:`resolve_motion` asks for one time at a time)."""

    def samples(self, t: Array) -> TwistSamples:
        """The profile's table at times ``t`` (N,) [s]."""
        ...


_SPEED_CAP = 1e3  # [rad/s] weight of a joint without a speed limit
_SIGMA_STRIDE = 16  # samples between the exact ones that start least_singular_sample's screen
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
        J_body: the tool's body Jacobian per sample (N, 6, n).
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
    J_body: Array

    @cached_property
    def sigma_min(self) -> Array:
        """Smallest singular value of the body Jacobian per sample (N,) (computed when first
        read: of the motions resolved, only the toss plan's checks read it)."""
        return np.asarray(np.linalg.svd(self.J_body, compute_uv=False)[:, -1], dtype=float)

    def least_sigma(self) -> float:
        """``min(sigma_min)`` without every sample's SVD: the sample by the compiled
        :func:`~._kernels.least_singular_sample` (a Cholesky test rules out most samples), its
        value by LAPACK's SVD (as :attr:`sigma_min`'s); inf without samples."""
        if self.J_body.shape[0] == 0:
            return math.inf
        k = least_singular_sample(np.ascontiguousarray(self.J_body, dtype=float), _SIGMA_STRIDE)
        return float(np.linalg.svd(self.J_body[k], compute_uv=False)[-1])


@dataclass(frozen=True)
class _Grip:
    """The constant maps of the dough's pose in the tool frame ``g_to``: ``R_to``, ``Ad_to``
    and ``Ad_to^-1`` (the same arithmetic as the checked :func:`tosscatch.lie.adjoint`)."""

    R_to: Array
    Ad_to: Array
    Ad_to_inv: Array


_GRIPS: dict[bytes, _Grip] = {}
_GRIPS_MAX = 16  # distinct g_to kept (a run has one grasp and the identity)


def _grip(g_to: Array) -> _Grip:
    """:class:`_Grip` of ``g_to`` (4, 4), cached by its exact value: every motion of a run
    is resolved in the same grasp, and the checked adjoint costs more than a small motion's
    algebra."""
    g = np.ascontiguousarray(g_to, dtype=float)
    key = g.tobytes()
    grip = _GRIPS.get(key)
    if grip is None:
        Ad_to = fast.adjoint_transform(g)
        Ad_to_inv = np.asarray(np.linalg.inv(Ad_to), dtype=float)
        grip = _Grip(np.ascontiguousarray(g[:3, :3]), Ad_to, Ad_to_inv)
        if len(_GRIPS) >= _GRIPS_MAX:
            _GRIPS.clear()
        _GRIPS[key] = grip
    return grip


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


def _loads(dough: Dough, gravity: float, R_so: Array, V_so: Array, Vdot_so: Array) -> Array:
    """:func:`dough_wrench` at every sample (N, 6); for a rigid dough in one pass over the
    samples (``dI/dt = 0``: the Euler-Poincare torque is ``w x I w``)."""
    if not dough.is_rigid:
        rows = zip(R_so, V_so, Vdot_so, strict=True)
        return np.array([dough_wrench(dough, R, V, Vd, gravity) for R, V, Vd in rows])
    M_o = dough.mass_matrix(0.0)
    I, mg = M_o[3:, 3:], dough.mass * gravity
    v, w = V_so[:, :3], V_so[:, 3:]
    phi = np.empty_like(V_so)
    phi[:, :3] = dough.mass * _cross_rows(w, v) + mg * R_so[:, 2, :]
    phi[:, 3:] = _cross_rows(w, w @ I.T)
    return np.asarray(Vdot_so @ M_o.T + phi)


class _Rates:
    """The resolved rates ``qdot(T, J)`` at the RK4's times (``times``: the samples, then
    every step's midpoint, then every step's end), and the dough's twists at the samples."""

    def __init__(self, twist: TwistFunction | SampledTwist, t: Array, g_to: Array, W_inv: Array):
        h = t[1:] - t[:-1]  # the same float arithmetic as the RK4's scalar times
        self.times = np.concatenate((t, t[:-1] + 0.5 * h, t[:-1] + h))
        grip = _grip(g_to)
        self.R_to, self.Ad_to, self.Ad_to_inv = grip.R_to, grip.Ad_to, grip.Ad_to_inv
        self.W_inv = W_inv
        self.table: TwistSamples | None = None
        self.call: TwistFunction | None = None
        samples = getattr(twist, "samples", None)  # a SampledTwist (isinstance costs more)
        if samples is None:
            self.call = cast(TwistFunction, twist)
        else:
            self.table = table = samples(self.times)
            self.parts = np.empty((len(self.times), 6))
            self.parts[:, :3], self.parts[:, 3:] = table.v_world, table.w

    def stage(self, T: Array, J: Array, j: int, q: Array, c: float, out: Array, nxt: Array) -> None:
        """Write ``qdot`` at pose ``T``, body Jacobian ``J`` and time ``times[j]`` into
        ``out``, and the RK4's next stage point ``q + c qdot`` into ``nxt``."""
        if self.call is None:
            assert self.table is not None
            ok = rk4_stage(
                T, J, self.R_to, self.Ad_to, self.W_inv, self.parts, j, self.table.angular_world,
                q, c, out, nxt,
            )  # fmt: skip
            if not ok:
                raise np.linalg.LinAlgError("Singular matrix")
            return
        V_so, _ = self.call(float(self.times[j]), T[:3, :3] @ self.R_to)
        JW = J * self.W_inv
        out[:] = JW.T @ _solve(JW @ J.T, self.Ad_to @ V_so)
        nxt[:] = q + c * out

    def twists(self, R_so: Array) -> tuple[Array, Array]:
        """``(V_so, Vdot_so)`` (N, 6) at the samples, the dough at ``R_so`` (N, 3, 3)."""
        N = len(R_so)
        if self.call is None:
            assert self.table is not None
            tab = self.table
            at_samples = TwistSamples(
                tab.v_world[:N], tab.a_world[:N], tab.w[:N], tab.w_dot[:N], tab.angular_world
            )
            return at_samples.body(R_so)
        pairs = [self.call(float(time), R) for time, R in zip(self.times[:N], R_so, strict=True)]
        return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


def _integrate(
    robot: Robot, q0: Array, t: Array, rates: _Rates
) -> tuple[Array, Array, Array, Array]:
    """Classical RK4 on ``qdot(q, t)``: ``(q, qdot, g_st, J_body)`` at the samples (the
    rate at a sample is the next step's first stage)."""
    kinematics = robot.kinematics_unchecked  # q stays finite: the samples are checked below
    N, n = len(t), robot.n
    q_all, qd_all = np.zeros((N, n)), np.zeros((N, n))
    g_st, J_all = np.zeros((N, 4, 4)), np.zeros((N, 6, n))
    q = np.array(q0, dtype=float)
    if not np.isfinite(q).all():
        raise RobotError("q", f"the resolved joint motion is not finite at t = {t[0]}")
    k2, k3, k4, q_stage = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    T, J = kinematics(q)
    for i in range(N):
        h = float(t[i + 1] - t[i]) if i + 1 < N else 0.0
        k1 = qd_all[i]  # the rate at the sample, the step's first stage
        rates.stage(T, J, i, q, 0.5 * h, k1, q_stage)
        q_all[i], g_st[i], J_all[i] = q, T, J
        if i + 1 == N:
            break
        mid, end = N + i, 2 * N + i - 1  # the step's midpoint and end in rates.times
        rates.stage(*kinematics(q_stage), mid, q, 0.5 * h, k2, q_stage)
        rates.stage(*kinematics(q_stage), mid, q, h, k3, q_stage)
        rates.stage(*kinematics(q_stage), end, q, 0.0, k4, q_stage)
        if not rk4_combine(q, h, k1, k2, k3, k4):
            raise RobotError("q", f"the resolved joint motion is not finite at t = {t[i + 1]}")
        T, J = kinematics(q)
    return q_all, qd_all, g_st, J_all


def _integrate_compiled(
    robot: Robot, q0: Array, t: Array, rates: _Rates
) -> tuple[Array, Array, Array, Array]:
    """:func:`_integrate` of a table in one compiled call on the arm's chain."""
    N, n = len(t), robot.n
    q = np.array(q0, dtype=float)
    if not np.isfinite(q).all():
        raise RobotError("q", f"the resolved joint motion is not finite at t = {t[0]}")
    q_all, qd_all = np.zeros((N, n)), np.zeros((N, n))
    g_st, J_all = np.zeros((N, 4, 4)), np.zeros((N, 6, n))
    assert rates.table is not None
    outcome, i = integrate_rates(
        *robot.chain.arrays(), rates.R_to, rates.Ad_to, rates.W_inv, rates.parts,
        rates.table.angular_world, q, t, q_all, qd_all, g_st, J_all,
    )  # fmt: skip
    if outcome == RATES_SINGULAR:
        raise np.linalg.LinAlgError("Singular matrix")
    if outcome == RATES_NON_FINITE:
        raise RobotError("q", f"the resolved joint motion is not finite at t = {t[i]}")
    return q_all, qd_all, g_st, J_all


def _accelerations(
    robot: Robot, q: Array, qd: Array, J: Array, W_inv: Array, V_t: Array, Vdot_t: Array
) -> Array:
    """``qddot`` (N, n) of the weighted rates at every sample (module docstring), as
    ``J# (Vdot_t - Jdot qdot - J z) + z`` with ``z = W^-1 Jdot^T lambda``."""
    JW = J * W_inv
    S = JW @ np.swapaxes(J, 1, 2)  # J W^-1 J^T per sample
    lam = np.linalg.solve(S, V_t[:, :, None])[:, :, 0]
    Jdot = np.array([robot.body_jacobian_dot_unchecked(a, b) for a, b in zip(q, qd, strict=True)])
    z = W_inv * np.einsum("nji,nj->ni", Jdot, lam)
    x = Vdot_t - np.einsum("nij,nj->ni", Jdot, qd) - np.einsum("nij,nj->ni", J, z)
    return np.asarray(np.einsum("nji,nj->ni", JW, np.linalg.solve(S, x[:, :, None])[:, :, 0]) + z)


def _torques_compiled(
    robot: Robot, q: Array, qd: Array, W_inv: Array, V_t: Array, Vdot_t: Array
) -> tuple[Array, Array]:
    """``(qddot, tau)`` (N, n) of :func:`_accelerations` and RNEA in one compiled call."""
    qdd, tau = np.empty_like(q), np.empty_like(q)
    if motion_torques(*robot.chain.arrays(), W_inv, q, qd, V_t, Vdot_t, qdd, tau) < len(q):
        raise np.linalg.LinAlgError("Singular matrix")
    return qdd, tau


def resolve_motion(
    robot: Robot,
    q0: Array,
    g_to: Array,
    twist: TwistFunction | SampledTwist,
    t: Array,
    *,
    dough: Dough | None,
    gravity: float,
    compiled: bool = True,
) -> JointMotion:
    """Integrate the joint motion that gives the dough the body twist ``twist`` on ``t``.

    Args:
        robot: the arm. q0: joint angles at ``t[0]`` (n,) [rad].
        g_to: the dough's pose in the tool frame (4, 4).
        twist: the planned dough twist (:data:`TwistFunction`, or a :class:`SampledTwist`,
            whose table of all the RK4's times is filled at once).
        t: uniform sample times (N,) [s].
        dough: the load carried (None: the hand is empty, the dough has left).
        gravity: gamma [m/s^2] on the dough.
        compiled: a :class:`SampledTwist` by the compiled kernels on the arm's chain
            (False: the Pinocchio reference; module docstring).
    """
    t = np.ascontiguousarray(t, dtype=float)
    W_inv = _weights(robot)
    rates = _Rates(twist, t, g_to, W_inv)
    fast = compiled and rates.table is not None
    q, qd, g_st, J = (_integrate_compiled if fast else _integrate)(robot, q0, t, rates)
    R_so = g_st[:, :3, :3] @ rates.R_to
    V_so, Vdot_so = rates.twists(R_so)
    V_t, Vdot_t = V_so @ rates.Ad_to.T, Vdot_so @ rates.Ad_to.T
    if fast:
        qdd, tau = _torques_compiled(robot, q, qd, W_inv, V_t, Vdot_t)
    else:
        qdd = _accelerations(robot, q, qd, J, W_inv, V_t, Vdot_t)
        rnea = robot.inverse_dynamics_unchecked
        tau = np.array([rnea(*row) for row in zip(q, qd, qdd, strict=True)])
    F_o = np.zeros((len(t), 6))
    if dough is not None:  # the dough's reaction at the tool, J^T Ad_ot^T F_o
        F_o = _loads(dough, gravity, R_so, V_so, Vdot_so)
        tau = tau + np.einsum("nji,nj->ni", J, F_o @ rates.Ad_to_inv)
    return JointMotion(
        t=t, q=q, qdot=qd, qddot=qdd, tau=tau, g_st=g_st, V_st=V_t, g_so=g_st @ g_to,
        V_so=V_so, Vdot_so=Vdot_so, F_o=F_o, J_body=J,
    )  # fmt: skip
