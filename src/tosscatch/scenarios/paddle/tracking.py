"""The simulated tracking trials of the experiment of Schill Sec. V.

The robot is the rigid-body 2R arm of Table I (``tosscatch.robots.planar_2r()``), driven by
the joint PD law ``tau = K_P e + K_D edot`` (Schill Sec. V: ``K_P = 12000``, ``K_D = 100``)
at 1 kHz with zero-order hold, where ``e = q_d - q_meas`` and ``edot = qdot_d - qdot_meas``.
Measurements are load-side encoder readings quantised to the stated resolution
(1.5e-5 rad), with a random grid offset per trial; the velocity is the backward difference
of two consecutive readings. Each control period adds Gaussian torque noise, and the motor
torque saturates at the torque limit. The plant is integrated with RK4 substeps between
control ticks (forward dynamics by Pinocchio's ABA). The reference is the S2 plan with the
input ``gamma_rel = 0`` for ``t < 30 ms`` and the ramp ``4 g (t - 30 ms)/30 ms`` after it
(Schill Sec. V). The trial starts on the reference (position and velocity), as after the
paper's boundary-value approach motion.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.redundancy.augmented_kinematics import AugmentedPlanarArm
from tosscatch.redundancy.constraints import ArmDynamics
from tosscatch.robots import Robot

__all__ = ["TrackingResult", "simulate_tracking"]


@dataclass(frozen=True)
class TrackingResult:
    """Joint errors of repeated tracking trials.

    Attributes:
        t: control ticks [s], (N,).
        q_ref: reference ``[q1, q2, q3]`` [rad, rad, m], (N, 3).
        q: actual actuated joint positions per trial [rad], (T, N, 2).
        error: ``q_ref[:, :2] - q`` per trial [rad], (T, N, 2).
        tau: commanded (saturated) torques per trial [N m], (T, N, 2).
        workspace_error: ``|f(q, q3_ref) - f(q_ref)|`` per trial [m], (T, N).
        seed: base seed of the trials.
        finite: every trial stayed finite.
    """

    t: Array
    q_ref: Array
    q: Array
    error: Array
    tau: Array
    workspace_error: Array
    seed: int
    finite: bool

    @property
    def mean_error(self) -> Array:
        """Mean joint error over the trials [rad], (N, 2)."""
        return self.error.mean(axis=0)

    @property
    def std_error(self) -> Array:
        """Sample standard deviation of the joint error over the trials [rad], (N, 2)."""
        ddof = 1 if self.error.shape[0] > 1 else 0
        return self.error.std(axis=0, ddof=ddof)

    @property
    def worst_workspace_error(self) -> float:
        """Largest workspace error over all trials and ticks [m]."""
        return float(np.max(self.workspace_error))


def _forward_fn(dynamics: ArmDynamics) -> Callable[[Array, Array, Array], Array]:
    """``qddot = M^-1 (tau - C qdot - G)`` for the plant."""
    if isinstance(dynamics, Robot):
        import pinocchio as pin

        model, data = dynamics.model, dynamics.data
        # Pinocchio's ABA directly (hot loop; Robot.forward_dynamics validates every call).
        return lambda q, qd, tau: np.asarray(pin.aba(model, data, q, qd, tau))

    def generic(q: Array, qd: Array, tau: Array) -> Array:
        rhs = tau - dynamics.coriolis_matrix(q, qd) @ qd - dynamics.gravity(q)
        return np.asarray(np.linalg.solve(dynamics.mass_matrix(q), rhs), dtype=float)

    return generic


def _rk4(
    forward: Callable[[Array, Array, Array], Array], q: Array, qd: Array, tau: Array, h: float
) -> tuple[Array, Array]:
    """One RK4 step of ``qddot = forward(q, qdot, tau)`` with the torque held [s]."""
    a1 = forward(q, qd, tau)
    a2 = forward(q + 0.5 * h * qd, qd + 0.5 * h * a1, tau)
    v2 = qd + 0.5 * h * a1
    a3 = forward(q + 0.5 * h * v2, qd + 0.5 * h * a2, tau)
    v3 = qd + 0.5 * h * a2
    a4 = forward(q + h * v3, qd + h * a3, tau)
    v4 = qd + h * a3
    return q + h / 6.0 * (qd + 2 * v2 + 2 * v3 + v4), qd + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)


def simulate_tracking(
    dynamics: ArmDynamics,
    arm: AugmentedPlanarArm,
    t: Array,
    q_ref: Array,
    qdot_ref: Array,
    *,
    kp: float,
    kd: float,
    encoder_resolution: float,
    torque_noise_std: float,
    torque_limit: float,
    substeps: int,
    trials: int,
    seed: int,
) -> TrackingResult:
    """Run ``trials`` seeded PD tracking trials of a sampled joint reference.

    Args:
        dynamics: the plant, 2 actuated joints (``planar_2r()``, optionally wrapped in
            :class:`~tosscatch.redundancy.constraints.ReflectedInertia`).
        arm: augmented kinematics for the workspace error.
        t: control ticks [s], uniform, (N,).
        q_ref, qdot_ref: reference ``[q1, q2, q3]`` and its rate at the ticks, (N, 3).
        kp, kd: PD gains [N m/rad], [N m s/rad].
        encoder_resolution: load-side quantum [rad] (0 disables quantisation).
        torque_noise_std: standard deviation of the additive torque noise [N m].
        torque_limit: motor torque saturation [N m].
        substeps: RK4 substeps of the plant per control period.
        trials: number of trials; trial ``i`` uses ``numpy.random.default_rng([seed, i])``.
        seed: base seed.
    """
    forward = _forward_fn(dynamics)
    n = len(t)
    T = float(t[1] - t[0])
    h = T / substeps
    res = encoder_resolution
    q_all = np.empty((trials, n, 2))
    tau_all = np.empty((trials, n, 2))
    finite = True
    for trial in range(trials):
        rng = np.random.default_rng([seed, trial])
        offset = rng.uniform(0.0, res, size=2) if res > 0 else np.zeros(2)

        def measure(q: Array, offset: Array = offset) -> Array:
            if res <= 0:
                return q.copy()
            return np.round((q + offset) / res) * res - offset

        q = q_ref[0, :2].copy()
        qd = qdot_ref[0, :2].copy()
        prev = measure(q - T * qd)
        for k in range(n):
            meas = measure(q)
            qd_meas = (meas - prev) / T
            prev = meas
            tau = kp * (q_ref[k, :2] - meas) + kd * (qdot_ref[k, :2] - qd_meas)
            tau = tau + rng.normal(0.0, torque_noise_std, size=2)
            tau = np.clip(tau, -torque_limit, torque_limit)
            q_all[trial, k] = q
            tau_all[trial, k] = tau
            if k == n - 1:
                break
            for _ in range(substeps):  # RK4 of the rigid-body dynamics, torque held
                q, qd = _rk4(forward, q, qd, tau, h)
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
                finite = False
                q_all[trial, k + 1 :] = np.nan
                tau_all[trial, k + 1 :] = np.nan
                break
    error = q_ref[None, :, :2] - q_all
    q_full = np.concatenate([q_all, np.broadcast_to(q_ref[None, :, 2:3], (trials, n, 1))], axis=-1)
    ws = np.linalg.norm(arm.position(q_full) - arm.position(q_ref)[None], axis=-1)
    return TrackingResult(t, q_ref, q_all, error, tau_all, ws, seed, finite)
