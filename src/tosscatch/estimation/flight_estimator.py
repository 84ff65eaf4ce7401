"""Flight estimator: the dough's free-flight state from noisy pose measurements.

Satici Sec. V assumes "an estimator which predicts the motion of the dough while it is in the
air"; this module builds one.

Choice: an error-state extended Kalman filter on SO(3) x R^9, not a sliding-window least
squares fit. Reasons: (i) the flight model is exact and closed form
(:func:`tosscatch.bodies.predict`), so the EKF prediction is exact and its Jacobian is
analytic for any horizon — the only linearisation is in the small correction; (ii) the cost
per camera frame is constant (two 6x6 filters, ~tens of us), while a window fit re-solves a
nonlinear problem whose size grows with the window; (iii) gating against the innovation
covariance comes for free and gives a principled outlier test and a covariance for the
planner. The drawback, sensitivity to a wrong initial guess, is handled by a diffuse prior
and a track reset after consecutive rejections.

State and parametrisation. The filter state is ``p`` (world, [m]), ``v`` (world, [m/s]),
``R`` (body-to-world) and the spatial angular momentum ``pi = R I w`` (world, [kg m^2/s]),
which is constant in torque-free flight (Satici eq. (6)). The orientation error is
left (world-frame): ``R = exp(dtheta^) R_hat``. Translation (``p``, ``v``) and rotation
(``R``, ``pi``) are decoupled in both the dynamics and the measurements, so the 12-state
filter is exactly two 6-state filters (a linear KF and an EKF); their cross-covariance is
zero and is not stored.

Rotational Jacobian, for the closed-form flight
``R+ = exp(A pi^) R exp(beta e3^)``, ``beta = (C - A) e3^T R^T pi`` (see
:mod:`tosscatch.bodies.flight`): with ``E = exp(A pi^)``, ``n = R_hat e3`` and
``u = R_hat+ e3``,

    dtheta+ = [E + (C - A) u (n x pi)^T] dtheta + [A J_l(A pi) + (C - A) u n^T] dpi,
    dpi+ = dpi,

using ``exp(dtheta^) R`` inside the product, ``exp((A (pi + dpi))^) = exp((A J_l dpi)^)
exp(A pi^)`` and ``R^T exp(-dtheta^) pi = R^T (pi + pi^ dtheta)``. The tests compare it with
finite differences on the manifold.

Measurements: position ``p_meas = p + n_p`` and orientation ``R_meas = exp(n_theta^) R``,
with isotropic noise ``n_p ~ N(0, sigma_p^2 1)``, ``n_theta ~ N(0, sigma_theta^2 1)``, and
optionally the radius ``r_meas = r + n_r`` (tracked by a separate 2-state ``(r, dr/dt)``
Kalman filter and reported; the rotational model uses the shape law of the given ``Dough``).
The orientation innovation is ``log(R_meas R_hat^T)``; it aliases when the dough turns more
than pi rad between two accepted frames (keep ``|w| dt < pi``).

Robustness: a measurement whose normalised innovation squared exceeds the chi-square gate
(6 degrees of freedom, default probability 0.9999) is rejected and counted; the state is left
untouched. After ``max_consecutive_rejections`` rejections in a row the track is declared
lost and re-initialised from the newest measurement. Malformed input (non-finite values,
time going backwards, non-orthonormal rotation) raises :class:`EstimationError` naming the
field, before anything is changed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from tosscatch._validate import Array, in_range, nonnegative, positive, scalar
from tosscatch.bodies import _fast
from tosscatch.bodies.dough import GRAVITY, Dough, DoughState, _state_unchecked
from tosscatch.bodies.flight import _predict
from tosscatch.errors import EstimationError

_ROT_TOL = 1e-6  # orthonormality tolerance |R^T R - 1|_max for measured rotations


def _rotation_flow(
    dough: Dough, R: Array, pi: Array, t0: float, dt: float, F: Array | None = None
) -> tuple[Array, Array]:
    """Torque-free rotation flow and its Jacobian over ``[dtheta (world); dpi]``.

    Returns ``R(t0 + dt)`` and ``F`` (6, 6) with ``[dtheta+; dpi+] = F [dtheta; dpi]`` to
    first order (module docstring). ``F`` may be a buffer whose last three rows are
    ``[0, 1]`` already.
    """
    if F is None:
        F = np.eye(6)
    A, C = dough._integrals(t0, t0 + dt)
    # Scalar arithmetic on Python floats: numpy's per-call overhead on 3x3 blocks would
    # dominate this function (it runs once per camera frame).
    p0, p1, p2 = pi.tolist()
    r02, r12, r22 = R[:, 2].tolist()  # n = R e3, the disc normal in the world
    beta = (C - A) * (r02 * p0 + r12 * p1 + r22 * p2)  # (C - A) L3, L3 = e3^T R^T pi
    rot = np.array([A * p0, A * p1, A * p2])
    E = pin.exp3(rot)
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = (E @ R).tolist()
    cb = math.cos(beta)
    sb = math.sin(beta)
    R_new = np.array(  # E R exp(beta e3^)
        [
            [cb * m00 + sb * m01, cb * m01 - sb * m00, m02],
            [cb * m10 + sb * m11, cb * m11 - sb * m10, m12],
            [cb * m20 + sb * m21, cb * m21 - sb * m20, m22],
        ]
    )
    k = C - A
    u0, u1, u2 = k * m02, k * m12, k * m22  # (C - A) u, u = R_new e3 = E R e3
    c0 = r12 * p2 - r22 * p1  # n x pi, n = R e3
    c1 = r22 * p0 - r02 * p2
    c2 = r02 * p1 - r12 * p0
    (e00, e01, e02), (e10, e11, e12), (e20, e21, e22) = E.tolist()
    # J_l(A pi) = J_r(A pi)^T; Pinocchio's Jexp3 is J_r.
    (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = pin.Jexp3(rot).tolist()
    F[:3, :] = [
        [
            e00 + u0 * c0, e01 + u0 * c1, e02 + u0 * c2,
            A * j00 + u0 * r02, A * j10 + u0 * r12, A * j20 + u0 * r22,
        ],
        [
            e10 + u1 * c0, e11 + u1 * c1, e12 + u1 * c2,
            A * j01 + u1 * r02, A * j11 + u1 * r12, A * j21 + u1 * r22,
        ],
        [
            e20 + u2 * c0, e21 + u2 * c1, e22 + u2 * c2,
            A * j02 + u2 * r02, A * j12 + u2 * r12, A * j22 + u2 * r22,
        ],
    ]  # fmt: skip
    return R_new, F


@dataclass(frozen=True)
class UpdateResult:
    """Outcome of one :meth:`FlightEstimator.update`.

    Attributes:
        accepted: True if the measurement was fused (or started/restarted the track).
        reason: ``"initialized"``, ``"accepted"``, ``"gate"`` (rejected as an outlier) or
            ``"reinitialized"`` (track reset after consecutive rejections).
        nis: normalised innovation squared of the pose (chi-square, 6 dof); NaN when the
            measurement started the track.
        t: measurement time [s].
    """

    accepted: bool
    reason: str
    nis: float
    t: float


@dataclass(frozen=True, eq=False)
class PosePrediction:
    """Predicted dough pose at a future time, with its uncertainty.

    Attributes:
        t: time [s] of the prediction (scenario clock).
        p: centre of mass (3,) [m], world.
        R: rotation body-to-world (3, 3).
        v: velocity (3,) [m/s], world.
        omega: body angular velocity (3,) [rad/s].
        cov_p: position covariance (3, 3) [m^2].
        cov_R: orientation covariance (3, 3) [rad^2] of the world-frame error ``dtheta``
            with ``R_true = exp(dtheta^) R``.
        cov_v: velocity covariance (3, 3) [m^2/s^2].
    """

    t: float
    p: Array
    R: Array
    v: Array
    omega: Array
    cov_p: Array
    cov_R: Array
    cov_v: Array


class FlightEstimator:
    """Error-state EKF for the dough in free flight (see the module docstring).

    Args:
        dough: the body model; its shape law supplies the inertia on the scenario clock.
        gravity: gamma [m/s^2].
        sigma_p: position measurement noise std [m] (default 2 mm).
        sigma_theta: orientation measurement noise std [rad] (default 1 degree).
        sigma_radius: radius measurement noise std [m].
        accel_noise: white acceleration noise density [m/s^2/sqrt(Hz)] for unmodelled forces
            (air drag); 0 trusts the ballistic model fully.
        angular_accel_noise: white angular-acceleration noise density [rad/s^2/sqrt(Hz)]
            (unmodelled torques), mapped to the momentum through the transverse inertia.
        radius_rate_noise: white noise density on d^2 r/dt^2 [m/s^2/sqrt(Hz)].
        prior_speed_std: prior std of each velocity component at track start [m/s].
        prior_omega_std: prior std of each body angular-velocity component [rad/s].
        gate_probability: chi-square gate probability (6 dof) for the pose innovation.
        max_consecutive_rejections: rejections in a row after which the track restarts.

    Raises:
        EstimationError: a parameter out of range (the message names it).
    """

    def __init__(
        self,
        dough: Dough,
        *,
        gravity: float = GRAVITY,
        sigma_p: float = 0.002,
        sigma_theta: float = math.radians(1.0),
        sigma_radius: float = 0.002,
        accel_noise: float = 0.02,
        angular_accel_noise: float = 0.05,
        radius_rate_noise: float = 0.05,
        prior_speed_std: float = 5.0,
        prior_omega_std: float = 60.0,
        gate_probability: float = 0.9999,
        max_consecutive_rejections: int = 3,
    ) -> None:
        from scipy.stats import chi2

        if not isinstance(dough, Dough):
            raise EstimationError("dough", f"must be a Dough, got {type(dough).__name__}")
        self.dough = dough
        self.gravity = nonnegative(gravity, "gravity", EstimationError)
        self.sigma_p = positive(sigma_p, "sigma_p", EstimationError)
        self.sigma_theta = positive(sigma_theta, "sigma_theta", EstimationError)
        self.sigma_radius = positive(sigma_radius, "sigma_radius", EstimationError)
        self.accel_noise = nonnegative(accel_noise, "accel_noise", EstimationError)
        self.angular_accel_noise = nonnegative(
            angular_accel_noise, "angular_accel_noise", EstimationError
        )
        self.radius_rate_noise = nonnegative(
            radius_rate_noise, "radius_rate_noise", EstimationError
        )
        self.prior_speed_std = positive(prior_speed_std, "prior_speed_std", EstimationError)
        self.prior_omega_std = positive(prior_omega_std, "prior_omega_std", EstimationError)
        prob = in_range(gate_probability, 0.5, 1.0 - 1e-12, "gate_probability", EstimationError)
        self.gate = float(chi2.ppf(prob, 6))
        if (
            isinstance(max_consecutive_rejections, bool)
            or not isinstance(max_consecutive_rejections, int)
            or max_consecutive_rejections < 1
        ):
            raise EstimationError(
                "max_consecutive_rejections",
                f"must be an integer >= 1, got {max_consecutive_rejections!r}",
            )
        self.max_consecutive_rejections = max_consecutive_rejections
        self._R_meas_p = self.sigma_p**2 * np.eye(3)
        self._R_meas_th = self.sigma_theta**2 * np.eye(3)
        # flat indices of the diagonal and of the diagonals of the off-diagonal 3x3 blocks
        self._DIAG6 = np.arange(6) * 7
        self._OFF6 = np.array([3, 10, 17, 18, 25, 32])
        self._F_buffer = np.eye(6)  # rows 3: of the rotational Jacobian stay [0, 1]
        self.reset()

    # -- bookkeeping ---------------------------------------------------------------------

    def reset(self) -> None:
        """Forget the track (counters included)."""
        self._initialized = False
        self._t = math.nan
        self._t_last_seen = -math.inf
        self._x_t = np.zeros(6)  # [p; v] world
        self._P_t = (0.0, 0.0, 0.0)  # per-axis (ppp, ppv, pvv), see _propagate_translation
        self._R = np.eye(3)
        self._pi = np.zeros(3)
        self._P_r = np.zeros((6, 6))  # over [dtheta (world); dpi]
        self._radius: Array | None = None  # [r, dr/dt]
        self._P_radius = np.zeros((2, 2))
        self._t_radius = math.nan
        self.accepted_count = 0
        self.rejected_count = 0
        self.reset_count = 0
        self._consecutive_rejections = 0

    @property
    def initialized(self) -> bool:
        """True once a measurement has started the track."""
        return self._initialized

    @property
    def t(self) -> float:
        """Time [s] of the current estimate (the last fused measurement)."""
        return self._t

    def _require_track(self) -> None:
        if not self._initialized:
            raise EstimationError("estimator", "no measurement fused yet; call update() first")

    @property
    def state(self) -> DoughState:
        """The current estimate as a :class:`DoughState` at time :attr:`t`."""
        self._require_track()
        a, c = self.dough._principal(self._t)
        L = self._R.T @ self._pi
        omega = np.array([L[0] / a, L[1] / a, L[2] / c])
        return _state_unchecked(
            self._x_t[:3].copy(), self._x_t[3:].copy(), self._R.copy(), omega, self._t
        )

    @property
    def covariance(self) -> Array:
        """Covariance (12, 12) of ``[dp; dv; dtheta; domega]`` [m, m/s, rad, rad/s].

        ``dtheta`` is the world-frame orientation error (``R_true = exp(dtheta^) R``) and
        ``domega`` the error of the body angular velocity; obtained from the internal
        ``[dtheta; dpi]`` covariance through ``w = I^-1 R^T pi`` linearised.
        """
        self._require_track()
        I_inv = np.diag(1.0 / np.diag(self.dough.inertia(self._t)))
        T = np.zeros((6, 6))
        T[:3, :3] = np.eye(3)
        T[3:, :3] = I_inv @ self._R.T @ _fast.hat(self._pi)
        T[3:, 3:] = I_inv @ self._R.T
        P = np.zeros((12, 12))
        ppp, ppv, pvv = self._P_t
        P[:6, :6] = np.kron(np.array([[ppp, ppv], [ppv, pvv]]), np.eye(3))
        P[6:, 6:] = T @ self._P_r @ T.T
        return P

    @property
    def radius_estimate(self) -> tuple[float, float] | None:
        """(radius [m], its std [m]) from the radius channel, or None if never measured."""
        if self._radius is None:
            return None
        return float(self._radius[0]), math.sqrt(float(self._P_radius[0, 0]))

    # -- model ---------------------------------------------------------------------------

    def _propagate_translation(self, dt: float) -> tuple[Array, float, float, float]:
        """Prior [p; v] and its per-axis covariance (ppp, ppv, pvv) at ``self._t + dt``.

        With isotropic measurement and process noise and an isotropic prior, the 6x6
        translational covariance is exactly ``kron([[ppp, ppv], [ppv, pvv]], 1_3)`` for
        ever (the ballistic model treats the three axes alike; gravity enters the mean
        only), so the linear Kalman filter runs on three floats.
        """
        g = self.gravity
        px, py, pz, vx, vy, vz = self._x_t.tolist()
        x = np.array(
            [px + dt * vx, py + dt * vy, pz + dt * vz - 0.5 * g * dt * dt, vx, vy, vz - g * dt]
        )
        ppp, ppv, pvv = self._P_t
        q = self.accel_noise**2
        adt = abs(dt)
        # F = [[1, dt], [0, 1]] per axis; white-acceleration noise of density q.
        return (
            x,
            ppp + 2.0 * dt * ppv + dt * dt * pvv + q * adt**3 / 3.0,
            ppv + dt * pvv + q * dt * adt / 2.0,
            pvv + q * adt,
        )

    def _propagate_rotation(self, dt: float) -> tuple[Array, Array]:
        """Prior rotation and 6x6 covariance over [dtheta; dpi] at ``self._t + dt``."""
        t0 = self._t
        R_new, F = _rotation_flow(self.dough, self._R, self._pi, t0, dt, self._F_buffer)
        Pr = F @ self._P_r @ F.T
        a, _ = self.dough._principal(t0)
        q_pi = (a * self.angular_accel_noise) ** 2  # [kg m^2/s^2]^2 / Hz
        adt = abs(dt)
        # Integrated white torque noise: pi random walk, theta ~ its integral over a.
        q_tt = q_pi * adt**3 / (3.0 * a * a)
        q_tp = q_pi * dt * adt / (2.0 * a)
        q_pp = q_pi * adt
        Pr.flat[self._DIAG6] += (q_tt, q_tt, q_tt, q_pp, q_pp, q_pp)
        Pr.flat[self._OFF6] += q_tp
        return R_new, Pr

    # -- measurements --------------------------------------------------------------------

    def _check(self, t: Any, p_meas: Any, R_meas: Any, radius: Any) -> tuple[float, Array, Array]:
        tt = scalar(t, "t", EstimationError)
        if tt < self._t_last_seen:
            raise EstimationError(
                "t", f"time stamps must not go backwards: {tt} < last {self._t_last_seen}"
            )
        try:
            p = np.array(p_meas, dtype=np.float64)
            R = np.array(R_meas, dtype=np.float64)
        except (TypeError, ValueError) as err:
            raise EstimationError("p_meas/R_meas", "must be numeric arrays") from err
        if p.shape != (3,):
            raise EstimationError("p_meas", f"must have shape (3,), got {p.shape}")
        if not all(math.isfinite(x) for x in p.tolist()):
            raise EstimationError("p_meas", "must be finite (no NaN or Inf)")
        if R.shape != (3, 3):
            raise EstimationError("R_meas", f"must have shape (3, 3), got {R.shape}")
        flat = R.ravel().tolist()
        if not all(math.isfinite(x) for x in flat):
            raise EstimationError("R_meas", "must be finite (no NaN or Inf)")
        a, b, c, d, e, f, g, h, i = flat
        # |R^T R - 1|_max from the column dot products, on floats.
        orth = max(
            abs(a * a + d * d + g * g - 1.0),
            abs(b * b + e * e + h * h - 1.0),
            abs(c * c + f * f + i * i - 1.0),
            abs(a * b + d * e + g * h),
            abs(a * c + d * f + g * i),
            abs(b * c + e * f + h * i),
        )
        if orth > _ROT_TOL:
            raise EstimationError(
                "R_meas", f"must be orthonormal (|R^T R - I|_max <= {_ROT_TOL}), got {orth:.3g}"
            )
        det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
        if det < 0.0:
            raise EstimationError("R_meas", f"must have det = +1, got {det:.6g}")
        if radius is not None:
            positive(radius, "radius", EstimationError)
        return tt, p, R

    def update(
        self, t: float, p_meas: Any, R_meas: Any, radius: float | None = None
    ) -> UpdateResult:
        """Fuse one pose measurement taken at time ``t``.

        Args:
            t: measurement time [s]; non-decreasing across calls (gaps and irregular
                spacing are fine).
            p_meas: measured centre of mass (3,) [m], world.
            R_meas: measured rotation body-to-world (3, 3).
            radius: measured disc radius [m], optional; fused only together with an
                accepted pose.

        Returns:
            An :class:`UpdateResult`; outliers are rejected by the gate, not raised.

        Raises:
            EstimationError: naming ``t`` (non-finite or going backwards), ``p_meas``,
                ``R_meas`` (shape, finiteness, orthonormality) or ``radius``; the estimator is
                unchanged.
        """
        tt, p, R = self._check(t, p_meas, R_meas, radius)
        self._t_last_seen = tt
        if not self._initialized:
            self._start(tt, p, R, radius)
            return UpdateResult(True, "initialized", math.nan, tt)
        dt = tt - self._t
        x, ppp, ppv, pvv = self._propagate_translation(dt)
        R_prior, Pr = self._propagate_rotation(dt)
        r_p = p - x[:3]
        r_th = pin.log3(R @ R_prior.T)
        s_p = ppp + self.sigma_p**2
        S_th_inv = _fast.inv3(Pr[:3, :3] + self._R_meas_th)
        r_p2 = float(r_p @ r_p)
        nis = r_p2 / s_p + float(r_th @ S_th_inv @ r_th)
        if not nis <= self.gate:  # NaN-safe: a NaN nis is rejected
            self.rejected_count += 1
            self._consecutive_rejections += 1
            if self._consecutive_rejections >= self.max_consecutive_rejections:
                self.reset_count += 1
                self._start(tt, p, R, radius)
                return UpdateResult(True, "reinitialized", nis, tt)
            return UpdateResult(False, "gate", nis, tt)
        # Translation: linear Kalman update, per axis gains (ppp, ppv) / s_p.
        k_p = ppp / s_p
        k_v = ppv / s_p
        x[:3] += k_p * r_p
        x[3:] += k_v * r_p
        self._x_t = x
        self._P_t = (ppp - k_p * ppp, ppv - k_p * ppv, pvv - k_v * ppv)
        # Rotation: error-state update, injected on the left.
        K_r = Pr[:, :3] @ S_th_inv
        dx = K_r @ r_th
        self._R = pin.exp3(dx[:3]) @ R_prior
        self._pi = self._pi + dx[3:]
        Pr = Pr - K_r @ Pr[:3, :]
        self._P_r = 0.5 * (Pr + Pr.T)
        if radius is not None:
            self._update_radius(tt, float(radius))
        self._t = tt
        self.accepted_count += 1
        self._consecutive_rejections = 0
        return UpdateResult(True, "accepted", nis, tt)

    def _start(self, t: float, p: Array, R: Array, radius: float | None) -> None:
        """(Re)start the track from one measurement and a diffuse velocity prior."""
        self._initialized = True
        self._t = t
        self._consecutive_rejections = 0
        self._x_t = np.concatenate([p, np.zeros(3)])
        self._P_t = (self.sigma_p**2, 0.0, self.prior_speed_std**2)
        self._R = R.copy()
        self._pi = np.zeros(3)
        I = self.dough.inertia(t)
        self._P_r = np.zeros((6, 6))
        self._P_r[:3, :3] = self._R_meas_th
        self._P_r[3:, 3:] = self.prior_omega_std**2 * (R @ I @ I @ R.T)  # pi = R I w
        self.accepted_count += 1
        self._radius = None
        if radius is not None:
            self._update_radius(t, float(radius))

    def _update_radius(self, t: float, r_meas: float) -> None:
        """Constant-rate Kalman filter on (r, dr/dt); 5-sigma gate on the scalar channel."""
        if self._radius is None:
            self._radius = np.array([r_meas, 0.0])
            self._P_radius = np.diag([self.sigma_radius**2, 1.0])  # rate prior: 1 m/s std
            self._t_radius = t
            return
        dt = t - self._t_radius
        self._t_radius = t
        F = np.array([[1.0, dt], [0.0, 1.0]])
        q = self.radius_rate_noise**2
        adt = abs(dt)
        Q = q * np.array([[adt**3 / 3.0, dt * adt / 2.0], [dt * adt / 2.0, adt]])
        x = F @ self._radius
        P = F @ self._P_radius @ F.T + Q
        s = P[0, 0] + self.sigma_radius**2
        innov = r_meas - x[0]
        if innov * innov / s > 25.0:  # 5-sigma gate on the scalar radius channel
            self._radius, self._P_radius = x, P
            return
        k = P[:, 0] / s
        self._radius = x + k * innov
        self._P_radius = P - np.outer(k, P[0, :])

    # -- prediction ----------------------------------------------------------------------

    def predict(self, t_future: float) -> PosePrediction:
        """Pose at absolute time ``t_future`` [s] with its covariance (no state change).

        Raises:
            EstimationError: before the first update, or a non-finite ``t_future``.
        """
        self._require_track()
        tf = scalar(t_future, "t_future", EstimationError)
        dt = tf - self._t
        x, ppp, _, pvv = self._propagate_translation(dt)
        R, Pr = self._propagate_rotation(dt)
        mean = _predict(self.dough, self.state, dt, self.gravity)
        return PosePrediction(
            t=tf,
            p=x[:3],
            R=R,
            v=x[3:],
            omega=mean.omega.copy(),
            cov_p=ppp * np.eye(3),
            cov_R=Pr[:3, :3].copy(),
            cov_v=pvv * np.eye(3),
        )
