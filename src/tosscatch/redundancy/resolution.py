"""Joint trajectories for a ballistic-path task: S1, S2 and S3 of Schill Sec. IV-B.

- **S1** (non-redundant): the closed-form overarm inverse kinematics of the 2R arm with the
  whole virtual-joint length added to link 2 (``q3 = q3_max`` fixed), ``qdot_m = J_m^-1 xdot``.
- **S2**: the weighted pseudo-inverse, Schill eqs. (5)-(6), ``qdot = J_W xdot``.
- **S3**: gradient projection, Schill eq. (7), with the range-centring objective of
  :func:`~tosscatch.redundancy.constraints.range_centring_objective`.

For S2/S3 the planner state ``xi`` (Schill eq. (14)) and the joints ``q`` are integrated
together as one ODE with fixed-step RK4 (the real-time structure of Schill Fig. 2):
``d xi/dt = DS(xi, gamma_rel(t))``, ``dq/dt = J_W(q) xdot(xi) [+ k (I - J_W J) grad w]``.
The start configuration is the overarm inverse kinematics of ``x0`` at ``q3(0)``
(Schill: "an initial joint configuration q_m(t0)" and the optimised ``q_a(t0)``). Joint
accelerations come from numerical differentiation of the sampled joint velocities
(:func:`~tosscatch.redundancy.constraints.differentiate`), torques from Schill eq. (2), and
the constraint vector ``h`` of Schill eq. (3) is checked at every sample (1 ms by default).

Rate independence of S2. Eq. (5) is linear in ``xdot``; with any path parameter ``s``,
``dq/ds = J_W(q) dx/ds``, so the joint path of S2 as a function of the position on the task
path (e.g. ``q(x1)``) depends only on the geometry of the path, ``c`` and the kinematics, not on
the speed along it. The input ``gamma_rel`` (which keeps the geometry) only changes how far
along that joint path the arm gets within ``t_f``: velocities and torques change, the
virtual-joint excursion at a given ``x1`` does not. S3 is not rate independent (its null-space
term acts per unit time).

Everything is vectorised over a batch of parameter sets, paths and inputs
(:func:`simulate_batch`), which makes finite-difference gradients and parameter sweeps cost
about one simulation. The planner does not depend on the joints: :func:`simulate_batch`
integrates it alone, once per distinct path and input
(:mod:`~tosscatch.redundancy._batch_planner`), and the joints along its stage velocities in a
compiled kernel (:mod:`~tosscatch.redundancy._kernels`); the result is the RK4 of the coupled
ODE, rounded as the NumPy functions round it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RedundancyError
from tosscatch.redundancy._batch_planner import planned_stages
from tosscatch.redundancy._kernels import integrate_joints
from tosscatch.redundancy.augmented_kinematics import AugmentedPlanarArm
from tosscatch.redundancy.ballistic_path import (
    BallisticPath,
    GammaInput,
    plan_ballistic_path,
)
from tosscatch.redundancy.constraints import (
    ArmDynamics,
    ConstraintLimits,
    differentiate,
    extended_inverse_distance,
    inverse_distance,
    inverse_dynamics,
    range_centring_objective,
)
from tosscatch.redundancy.pseudo_inverse import gradient_projection_rates_fast

#: Outcome of one resolved trajectory (see :class:`JointTrajectory`).
TrajectoryStatus = Literal["feasible", "limits_violated", "unreachable"]

__all__ = [
    "METHODS",
    "BatchSimulation",
    "JointTrajectory",
    "PaddleTask",
    "RedundancyParameters",
    "TrajectoryStatus",
    "decoupled_workspace_error",
    "resolve",
    "simulate_batch",
]

METHODS = ("S1", "S2", "S3")


@dataclass(frozen=True)
class PaddleTask:
    """Everything that stays fixed while the redundancy parameters change.

    Attributes:
        arm: augmented kinematics (link lengths, paddle direction, elbow branch).
        dynamics: dynamics of the two actuated joints (Schill eq. (2)), e.g.
            ``tosscatch.robots.planar_2r()``.
        limits: bounds of the constraint vector ``h`` (Schill eq. (3)).
        path: the ballistic path to follow from its start point.
        t_f: task duration [s] (Schill: 60 ms).
        dt: RK4 step and sample period [s] (Schill: 1 ms).
        gamma_rel: relative acceleration input of the planner [m/s^2] (Schill: 0 nominal).
    """

    arm: AugmentedPlanarArm
    dynamics: ArmDynamics
    limits: ConstraintLimits
    path: BallisticPath
    t_f: float = 0.06
    dt: float = 1e-3
    gamma_rel: GammaInput = 0.0

    def __post_init__(self) -> None:
        t_f = v.positive(self.t_f, "t_f", RedundancyError)
        dt = v.positive(self.dt, "dt", RedundancyError)
        if t_f / dt < 4:
            raise RedundancyError("dt", f"must give at least 4 steps over t_f = {t_f} s")
        object.__setattr__(self, "t_f", t_f)
        object.__setattr__(self, "dt", dt)

    @property
    def q3_max(self) -> float:
        """Upper limit of the virtual joint [m]."""
        return self.limits.q_upper[2]

    @property
    def n_steps(self) -> int:
        """Number of RK4 steps."""
        return round(self.t_f / self.dt)


@dataclass(frozen=True)
class RedundancyParameters:
    """The decision variables ``c`` of Schill eq. (8).

    Attributes:
        q3_0: initial virtual-joint value ``q_a(t0)`` [m].
        weights: ``diag(W)`` for ``[q1, q2, q3]`` (> 0; only ratios matter, see
            :mod:`tosscatch.redundancy.pseudo_inverse`) [1/rad^2, 1/rad^2, 1/m^2 in any
            common scale].
        k: gradient-projection gain of Schill eq. (7) (S3 only) [m^2/s].
    """

    q3_0: float
    weights: tuple[float, float, float]
    k: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "q3_0", v.scalar(self.q3_0, "q3_0", RedundancyError))
        w = v.vector(self.weights, 3, "weights", RedundancyError)
        if np.any(w <= 0):
            raise RedundancyError("weights", f"must all be > 0 (W positive definite), got {w}")
        object.__setattr__(self, "weights", (float(w[0]), float(w[1]), float(w[2])))
        object.__setattr__(self, "k", v.scalar(self.k, "k", RedundancyError))

    def c(self, method: str) -> Array:
        """Schill eq. (8): ``[q3(0), W11, W22, W33]`` (S2) or with ``k`` appended (S3)."""
        base = [self.q3_0, *self.weights]
        return np.array([*base, self.k] if method == "S3" else base)

    def normalized(self) -> RedundancyParameters:
        """The same planner with the weights scaled so that ``W11 = 1``."""
        w = np.asarray(self.weights) / self.weights[0]
        return RedundancyParameters(self.q3_0, (1.0, float(w[1]), float(w[2])), self.k)


@dataclass(frozen=True)
class JointTrajectory:
    """A resolved joint trajectory and its constraint evaluation.

    Attributes:
        method: ``"S1"``, ``"S2"`` or ``"S3"``.
        t: sample times [s], (N,).
        q: joint positions ``[q1, q2, q3]`` [rad, rad, m], (N, 3).
        qdot: joint velocities [rad/s, rad/s, m/s], (N, 3).
        qddot: actuated joint accelerations (numerical differentiation) [rad/s^2], (N, 2).
        tau: actuated joint torques, Schill eq. (2) [N m], (N, 2).
        h: constraint vector ``[q, qdot_m, tau]``, Schill eq. (3), (N, 7).
        x_planned: planner positions [m], (N, 2).
        x_joint: forward kinematics ``f(q)`` [m], (N, 2).
        gamma_rel: planner input at the samples [m/s^2], (N,).
        feasible: every sample of every bounded component of ``h`` is inside its range
            (and the trajectory is finite).
        status: ``"feasible"``, ``"limits_violated"`` or ``"unreachable"`` (non-finite
            joint values: start out of reach or a singular Jacobian on the way).
        violated: names of the violated components of ``h``.
        workspace_error_max: ``max_t |f(q(t)) - x_planned(t)|`` [m] (integration error).
        barrier_integral: ``int sum_i H_i dt`` with the exact barrier (Schill eq. (10)
            objective); ``inf`` if a limit is reached, meaningless when infeasible.
        params: the redundancy parameters used (None for S1).
    """

    method: str
    t: Array
    q: Array
    qdot: Array
    qddot: Array
    tau: Array
    h: Array
    x_planned: Array
    x_joint: Array
    gamma_rel: Array
    feasible: bool
    status: TrajectoryStatus
    violated: tuple[str, ...]
    workspace_error_max: float
    barrier_integral: float
    params: RedundancyParameters | None = field(default=None)

    @property
    def min_joint_velocity(self) -> Array:
        """Lowest velocity of each actuated joint over the task [rad/s], (2,)."""
        return self.qdot[:, :2].min(axis=0)

    @property
    def max_abs_torque(self) -> Array:
        """Largest torque magnitude of each actuated joint [N m], (2,)."""
        return np.abs(self.tau).max(axis=0)

    @property
    def q3_range(self) -> tuple[float, float]:
        """Smallest and largest virtual-joint value [m]."""
        return float(self.q[:, 2].min()), float(self.q[:, 2].max())


@dataclass(frozen=True)
class BatchSimulation:
    """Results of :func:`simulate_batch` for ``B`` parameter sets; arrays have a batch axis.

    Attributes:
        t: (N,) [s]. xi: planner states (B, N, 3). q, qdot: (B, N, 3). qddot, tau: (B, N, 2).
        h: (B, N, 7). x_joint: (B, N, 2). gamma_rel: (B, N).
        finite: (B,) all joint values finite (False: unreachable start or singularity).
    """

    t: Array
    xi: Array
    q: Array
    qdot: Array
    qddot: Array
    tau: Array
    h: Array
    x_joint: Array
    gamma_rel: Array
    finite: Array

    def feasible(self, limits: ConstraintLimits) -> Array:
        """(B,) every bounded component inside its closed range at every sample."""
        inside = (self.h >= limits.lower) & (self.h <= limits.upper)
        return self.finite & np.all(inside, axis=(1, 2))

    def violated(self, limits: ConstraintLimits) -> list[tuple[str, ...]]:
        """Names of the violated components of ``h`` per batch element."""
        out = limits.violation(self.h)
        bad = np.any((out > 0) | ~np.isfinite(self.h), axis=1)
        return [tuple(n for n, b in zip(limits.names, row, strict=True) if b) for row in bad]

    def margins(self, limits: ConstraintLimits) -> Array:
        """Normalised distances to the limits, ``(h - l)/(u - l)`` and ``(u - h)/(u - l)``.

        Only bounded components; shape (B, N * 2 * n_bounded). Non-finite entries -> -1.
        """
        mask = limits.constrained
        lo, hi = limits.lower[mask], limits.upper[mask]
        span = hi - lo
        hb = self.h[:, :, mask]
        m = np.concatenate([(hb - lo) / span, (hi - hb) / span], axis=-1)
        m = np.where(np.isfinite(m), m, -1.0)
        return m.reshape(m.shape[0], -1)

    def barrier_integral(self, limits: ConstraintLimits, margin: float | None = None) -> Array:
        """``int_t0^tf sum_i H_i(h_i(t)) dt`` (Schill eq. (10)) by the trapezoidal rule, (B,).

        ``margin=None`` uses the exact barrier; a number uses the finite extension
        :func:`~tosscatch.redundancy.constraints.extended_inverse_distance`.
        """
        if margin is None:
            H = inverse_distance(self.h, limits.lower, limits.upper)
        else:
            H = extended_inverse_distance(self.h, limits.lower, limits.upper, margin)
        with np.errstate(invalid="ignore"):
            total = H.sum(axis=-1)
            total = np.where(self.finite[:, None] & ~np.isnan(total), total, np.inf)
            dt = self.t[1] - self.t[0]
            out = dt * (total.sum(axis=1) - 0.5 * (total[:, 0] + total[:, -1]))
        return np.where(np.isnan(out), np.inf, out)


def simulate_batch(
    task: PaddleTask,
    method: str,
    q3_0: Array,
    weights: Array,
    k: Array | None = None,
    paths: Sequence[BallisticPath] | None = None,
    gammas: Sequence[GammaInput] | None = None,
) -> BatchSimulation:
    """Integrate S2 or S3 for a batch of parameter sets (and optionally paths and inputs).

    Args:
        task: the fixed task (its path and ``gamma_rel`` are used unless overridden).
        method: ``"S2"`` or ``"S3"``.
        q3_0: initial virtual-joint values [m], (B,).
        weights: ``diag(W)`` per element, (B, 3), all > 0.
        k: gradient-projection gains (S3), (B,); ignored for S2.
        paths: one path per element (or one for all); default ``task.path``.
        gammas: one input per element (or one for all); default ``task.gamma_rel``.

    Returns:
        The batch of trajectories. An element whose start point is out of reach, or whose
        Jacobian becomes singular, has ``finite = False`` (and NaN entries), not an exception.

    Raises:
        RedundancyError: unknown method, wrong shapes, non-positive weights.
    """
    if method not in ("S2", "S3"):
        raise RedundancyError("method", f"must be 'S2' or 'S3' for simulate_batch, got {method!r}")
    q3_0 = np.atleast_1d(np.asarray(q3_0, dtype=float))
    B = q3_0.shape[0]
    w = np.asarray(weights, dtype=float).reshape(B, 3)
    if not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise RedundancyError("weights", "must be finite and > 0 (W positive definite)")
    kk = np.zeros(B) if k is None else np.broadcast_to(np.asarray(k, dtype=float), (B,))
    paths = [task.path] if paths is None else list(paths)
    if any(p.g != paths[0].g for p in paths):
        raise RedundancyError("paths", "must share one gravitational acceleration")
    arm, dt, n = task.arm, task.dt, task.n_steps
    gammas = [task.gamma_rel] if gammas is None else list(gammas)
    xi_plan, xdot, gam_plan, plan = planned_stages(paths, gammas, B, dt, n)
    q0 = arm.inverse(xi_plan[plan, 0, 1:], q3_0)
    par = np.column_stack([w, kk])
    geo = np.array([arm.l1, arm.l2, arm.virtual_joint_angle, task.q3_max])
    with np.errstate(invalid="ignore", over="ignore"):
        # A writable copy: the kernel is compiled for writable arrays only (one signature).
        q, qdot = integrate_joints(q0, np.array(xdot), plan, par, geo, dt, method == "S3")
        finite = np.all(np.isfinite(q), axis=(1, 2)) & np.all(np.isfinite(qdot), axis=(1, 2))
        qddot = differentiate(qdot[:, :, :2], dt, axis=1)
    tau = np.full((B, n + 1, 2), np.nan)
    for b in np.flatnonzero(finite):
        tau[b] = inverse_dynamics(task.dynamics, q[b, :, :2], qdot[b, :, :2], qddot[b])
    h = task.limits.stack(q, qdot[:, :, :2], tau)
    x_joint = arm.position(q)
    t_all = np.asarray(dt * np.arange(n + 1), dtype=np.float64)
    xi, gam = xi_plan[plan], gam_plan[plan]  # copies, one per element
    return BatchSimulation(t_all, xi, q, qdot, qddot, tau, h, x_joint, gam, finite)


def _trajectory_from_batch(
    task: PaddleTask, method: str, sim: BatchSimulation, params: RedundancyParameters
) -> JointTrajectory:
    x_planned = sim.xi[0, :, 1:]
    finite = bool(sim.finite[0])
    feasible = bool(sim.feasible(task.limits)[0])
    err = float(np.max(np.linalg.norm(sim.x_joint[0] - x_planned, axis=-1))) if finite else np.inf
    status: TrajectoryStatus = (
        "feasible" if feasible else ("limits_violated" if finite else "unreachable")
    )
    return JointTrajectory(
        method=method,
        t=sim.t,
        q=sim.q[0],
        qdot=sim.qdot[0],
        qddot=sim.qddot[0],
        tau=sim.tau[0],
        h=sim.h[0],
        x_planned=x_planned,
        x_joint=sim.x_joint[0],
        gamma_rel=sim.gamma_rel[0],
        feasible=feasible,
        status=status,
        violated=sim.violated(task.limits)[0],
        workspace_error_max=err,
        barrier_integral=float(sim.barrier_integral(task.limits)[0]),
        params=params,
    )


def resolve_nonredundant(task: PaddleTask, path: BallisticPath | None = None) -> JointTrajectory:
    """Schill S1: closed-form overarm inverse kinematics with ``q3 = q3_max`` added to link 2.

    The planner is integrated alone (RK4, ``task.dt``); ``q(t) = IK(x(t))`` exactly and
    ``qdot_m = J_m^-1 xdot`` with ``J_m`` the first two Jacobian columns.
    """
    path = task.path if path is None else path
    plan = plan_ballistic_path(path, task.t_f, task.dt, task.gamma_rel)
    q3 = task.q3_max
    q = task.arm.inverse(plan.x, q3)
    with np.errstate(invalid="ignore"):
        Jm = task.arm.jacobian(q)[:, :, :2]
        qdot_m = np.asarray(np.linalg.solve(Jm, plan.xdot[:, :, None])[:, :, 0], dtype=np.float64)
    qdot = np.concatenate([qdot_m, np.zeros((len(plan.t), 1))], axis=1)
    finite = bool(np.all(np.isfinite(q)) and np.all(np.isfinite(qdot)))
    qddot = differentiate(qdot_m, task.dt)
    tau = (
        inverse_dynamics(task.dynamics, q[:, :2], qdot_m, qddot)
        if finite
        else np.full_like(qdot_m, np.nan)
    )
    h = task.limits.stack(q, qdot_m, tau)
    sim = BatchSimulation(
        plan.t,
        plan.xi[None],
        q[None],
        qdot[None],
        qddot[None],
        tau[None],
        h[None],
        task.arm.position(q)[None],
        plan.gamma_rel[None],
        np.array([finite]),
    )
    traj = _trajectory_from_batch(task, "S1", sim, RedundancyParameters(q3, (1.0, 1.0, 1.0)))
    return replace(traj, params=None)


def resolve(
    task: PaddleTask,
    method: str,
    params: RedundancyParameters | None = None,
    path: BallisticPath | None = None,
    gamma_rel: GammaInput | None = None,
) -> JointTrajectory:
    """Resolve the task with S1, S2 or S3 and evaluate the constraint vector.

    Args:
        task: the task (path, input, limits, models).
        method: ``"S1"``, ``"S2"`` or ``"S3"``.
        params: the redundancy parameters (required for S2/S3; ``k`` ignored for S2).
        path: override ``task.path``.
        gamma_rel: override ``task.gamma_rel``.

    Raises:
        RedundancyError: unknown method, missing parameters, or a start point out of reach
            (misuse for a single resolution; batch sweeps report it as a status).
    """
    if method not in METHODS:
        raise RedundancyError("method", f"must be one of {METHODS}, got {method!r}")
    path = task.path if path is None else path
    if gamma_rel is not None:
        task = PaddleTask(task.arm, task.dynamics, task.limits, path, task.t_f, task.dt, gamma_rel)
    q3_start = task.q3_max if method == "S1" else (params.q3_0 if params else 0.0)
    lo, hi = task.arm.reach(q3_start)
    r0 = float(np.hypot(*path.x0))
    if not lo <= r0 <= hi:
        raise RedundancyError(
            "x0",
            f"start point {path.x0} at {r0:.4f} m from the base is out of reach "
            f"[{lo:.4f}, {hi:.4f}] m for q3 = {q3_start:.4f} m",
        )
    if method == "S1":
        return resolve_nonredundant(task, path)
    if params is None:
        raise RedundancyError("params", f"method {method} needs RedundancyParameters")
    k = np.array([params.k if method == "S3" else 0.0])
    sim = simulate_batch(
        task, method, np.array([params.q3_0]), np.array([params.weights]), k, paths=[path]
    )
    return _trajectory_from_batch(task, method, sim, params)


def decoupled_workspace_error(
    task: PaddleTask, params: RedundancyParameters, method: str = "S2"
) -> float:
    """Workspace error of S2/S3 when planner and joint integration are separate RK4 loops.

    The planner (Schill eq. (14)) is integrated alone at ``task.dt``; the joints integrate
    ``qdot = J_W(q) xdot(t)`` with RK4 at the same step, the task velocity at the half step
    taken as the mean of the two planner samples (all a real-time loop has). Returns
    ``max_k |f(q_k) - x_k|`` [m]; compare with ``JointTrajectory.workspace_error_max`` of the
    coupled integration used everywhere else.
    """
    plan = plan_ballistic_path(task.path, task.t_f, task.dt, task.gamma_rel)
    w = np.asarray(params.weights)[None]
    q = task.arm.inverse(np.array(task.path.x0), params.q3_0)[None]
    dt = task.dt

    if method not in ("S2", "S3"):
        raise RedundancyError("method", f"must be 'S2' or 'S3', got {method!r}")
    gain = np.array([params.k if method == "S3" else 0.0])

    def f(qq: Array, xd: Array) -> Array:
        grad = np.zeros_like(qq)
        grad[:, 2] = range_centring_objective(qq[:, 2], task.q3_max)[1]
        return gradient_projection_rates_fast(task.arm.jacobian(qq), w, xd[None], grad, gain)

    err = 0.0
    for i in range(len(plan.t) - 1):
        xd0, xd1 = plan.xdot[i], plan.xdot[i + 1]
        xdm = 0.5 * (xd0 + xd1)
        k1 = f(q, xd0)
        k2 = f(q + 0.5 * dt * k1, xdm)
        k3 = f(q + 0.5 * dt * k2, xdm)
        k4 = f(q + dt * k3, xd1)
        q = q + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        err = max(err, float(np.linalg.norm(task.arm.position(q[0]) - plan.x[i + 1])))
    return err
