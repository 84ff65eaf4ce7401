"""Flight estimator: the dough's flight state from noisy pose measurements.

Satici Sec. V assumes "an estimator which predicts the motion of the dough while it is in the
air"; this module builds one.

Choice: an error-state extended Kalman filter on SO(3) x R^9 (R^12 with the aerodynamic
coefficients), not a sliding-window least squares fit. Reasons: (i) the flight model is
closed form in a vacuum (:func:`tosscatch.bodies.predict`) and smooth with air, so the EKF
prediction is exact or integrated to any accuracy, with an analytic Jacobian; (ii) the cost
per camera frame is constant, while a window fit re-solves a nonlinear problem whose size
grows with the window; (iii) gating against the innovation covariance comes for free and
gives a principled outlier test and a covariance for the planner. The drawback, sensitivity
to a wrong initial guess, is handled by starting the track from the release state the arm
knows (:meth:`FlightEstimator.start`), or else from a diffuse prior, and by restarting a
lost channel after consecutive rejections.

State and parametrisation. The filter state is ``p`` (world, [m]), ``v`` (world, [m/s]),
optionally the aerodynamic force coefficients ``c = (C_D0, C_D90, C_La)`` of
:mod:`tosscatch.bodies.aero`, ``R`` (body-to-world) and the spatial angular momentum
``pi = R I w`` (world, [kg m^2/s]), which is constant in torque-free flight (Satici eq. (6)).
The orientation error is left (world-frame): ``R = exp(dtheta^) R_hat``. Translation
(``p``, ``v``, ``c``) and rotation (``R``, ``pi``) are kept as two filters: the measurements
are decoupled, and in a vacuum so are the dynamics. With air the force depends on the
normal ``n = R e3``; the translation uses the rotation filter's mean normal, and the effect
of its error on the force is neglected (below).

Translation in a vacuum (no aerodynamic model): per axis ``F = [[1, dt], [0, 1]]``, gravity
in the mean only, and white acceleration noise of density ``q`` adds
``q [[dt^3/3, dt^2/2], [dt^2/2, dt]]``; with ``q = 0`` (the default) this is the exact
linear Kalman filter of the ballistic model.

Translation with air. With ``u = v - w_air``,

    p' = v,   v' = -gamma e3 + F(u, n(t), r(t); c) / m,   c' = 0,

with ``F`` of :mod:`tosscatch.bodies.aero` eq. (1) (linear in ``c``; the steady wind
``w_air`` is the model's, taken as known), the radius ``r(t)`` of the dough's shape law and
the normal ``n(t) = exp(A(t0, t) pi^) n(t0)`` of the torque-free rotation estimate (the
normal turns about ``pi``; see :mod:`tosscatch.bodies.flight`). The mean is integrated by
classical RK4 in equal substeps of at most ``max_step``. The error dynamics are
``dx' = G dx`` with

    G = [[0, 1, 0], [0, (dF/du) / m, (dF/dc) / m], [0, 0, 0]],

evaluated at each substep's midpoint, and each substep's transition is
``Phi = 1 + G h + (G h)^2 / 2``; the next term, ``(G h)^3 / 6``, whose largest block is
``h^3 (dF/du)^2 / (6 m^2)``, is below 1e-5 for ``h = 20 ms`` and ``|dF/du| / m < 2 1/s``
(face-on, ``|dF/du| = rho A C_D90 V``: 1.3 1/s for the 0.4 kg, 0.3 m disc at 5 m/s).
The coefficients' prior (``aero_coefficient_std``) is what the filter is told about the air:
an uncertain constant, not white noise. A coefficient error acts as a bias, whose position
error grows like ``t^2``, and white noise of any density has the wrong growth (``t^{3/2}``),
so that it is either too small near the catch or too large early on. Neglected: the error of
the normal changes the lift direction by ``dtheta``; for a dough flying face-on
(``|s|`` close to ``V``) the lift is ``(rho A / 2) C_La V^2 sin(alpha) cos(alpha)``, first
order in the angle between ``n`` and ``u``, and its error about
``(rho A / 2) C_La V^2 dtheta`` (0.03 m/s^2 at 3 m/s and ``dtheta`` = 1 deg; after a few
frames ``dtheta`` is a few tenths of a degree).

Rotational Jacobian, for the closed-form flight
``R+ = exp(A pi^) R exp(beta e3^)``, ``beta = (C - A) e3^T R^T pi`` (see
:mod:`tosscatch.bodies.flight`): with ``E = exp(A pi^)``, ``n = R_hat e3`` and
``u = R_hat+ e3``,

    dtheta+ = [E + (C - A) u (n x pi)^T] dtheta + [A J_l(A pi) + (C - A) u n^T] dpi,
    dpi+ = dpi,

using ``exp(dtheta^) R`` inside the product, ``exp((A (pi + dpi))^) = exp((A J_l dpi)^)
exp(A pi^)`` and ``R^T exp(-dtheta^) pi = R^T (pi + pi^ dtheta)``. The tests compare it with
finite differences on the manifold. The rotation is predicted torque-free: in still air the
aerodynamic moment of a dough flying face-on turns its normal by less than 0.1 degree over a
toss (the pizza scenario's summary reports the true flight's difference; a 2 m/s side wind
makes it about 1.6 degrees), which the white angular-acceleration noise and the orientation
measurements absorb.

Measurements: position ``p_meas = p + n_p`` and orientation ``R_meas = exp(n_theta^) R``,
with isotropic noise ``n_p ~ N(0, sigma_p^2 1)``, ``n_theta ~ N(0, sigma_theta^2 1)``, and
optionally the radius ``r_meas = r + n_r`` (tracked by a separate 2-state ``(r, dr/dt)``
Kalman filter and reported; the models use the shape law of the given ``Dough``). The
orientation innovation is ``log(R_meas R_hat^T)``; it aliases when the dough turns more
than pi rad between two accepted frames (keep ``|w| dt < pi``).

Robustness: position and orientation are gated separately. Each innovation's normalised
square (3 degrees of freedom each: ``r_p^T S_p^-1 r_p`` and ``r_th^T S_th^-1 r_th``) is tested
against the chi-square quantile of ``gate_probability``; a rejected part is counted and its
filter left untouched, the other part is fused (a position-only outlier keeps a good
orientation frame). After ``max_consecutive_rejections`` rejections in a row of one part,
that part alone restarts from the newest measurement: a lost position track restarts ``p``
from the measurement with a diffuse velocity prior and keeps the aerodynamic coefficients
and the whole rotation track; a lost orientation track restarts ``R`` and ``pi`` and keeps
the translation. Malformed input (non-finite values, time going backwards, non-orthonormal
rotation) raises :class:`EstimationError` naming the field, before anything is changed.

Track start. :meth:`FlightEstimator.start` starts the track from a known state with its
covariance, e.g. the release state the arm holds the dough in (Satici Sec. VI-A: the dough
is held until the release, so its state is the hand's). The first camera frames are then
gated against a prior that predicts millimetres, not the metres that a diffuse velocity
prior allows, and an outlier in the first frames is rejected. The covariance is given over
``[dp; dv; dtheta; domega]`` like :attr:`FlightEstimator.covariance`; the rotation filter's
``[dtheta; dpi]`` follows from ``pi = R I w`` linearised:
``dpi = -pi^ dtheta + R I domega``.
"""

from __future__ import annotations

import bisect
import copy
import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from tosscatch._validate import Array, in_range, matrix, nonnegative, positive, scalar, vector
from tosscatch.bodies.aero import DiscAerodynamics, force_terms_unchecked, force_unchecked
from tosscatch.bodies.dough import GRAVITY, Dough, DoughState
from tosscatch.bodies.flight import predict_unchecked
from tosscatch.errors import EstimationError
from tosscatch.lie import fast

_ROT_TOL = 1e-6  # orthonormality tolerance |R^T R - 1|_max for measured rotations
# flat indices of the (9, 9) ``[p; v; c]`` covariance: the diagonals of its p-p block, of its
# p-v and v-p blocks, and of its v-v block
_AERO_PP = np.array([0, 10, 20])
_AERO_PV = np.array([3, 13, 23, 27, 37, 47])
_AERO_VV = np.array([30, 40, 50])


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
    A, C = dough.inverse_inertia_integrals_unchecked(t0, t0 + dt)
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
        accepted: True if any part of the measurement was fused (or started/restarted the
            track).
        reason: ``"initialized"`` (the frame started the track), ``"accepted"`` (both parts
            fused), ``"position_gate"`` (the position rejected as an outlier, the orientation
            fused), ``"orientation_gate"`` (the converse), ``"gate"`` (both rejected) or
            ``"reinitialized"`` (a part restarted after consecutive rejections).
        nis: normalised innovation squared of the pose, ``nis_position + nis_orientation``
            (chi-square, 6 dof); NaN when the measurement started the track.
        t: measurement time [s].
        nis_position: the position part (chi-square, 3 dof).
        nis_orientation: the orientation part (chi-square, 3 dof).
        position_accepted: the position was fused (or restarted the translation).
        orientation_accepted: the orientation was fused (or restarted the rotation).
    """

    accepted: bool
    reason: str
    nis: float
    t: float
    nis_position: float = math.nan
    nis_orientation: float = math.nan
    position_accepted: bool = True
    orientation_accepted: bool = True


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
    """Error-state EKF for the dough in flight (see the module docstring).

    Args:
        dough: the body model; its shape law supplies the inertia and the radius on the
            scenario clock.
        gravity: gamma [m/s^2].
        sigma_p: position measurement noise std [m] (default 2 mm).
        sigma_theta: orientation measurement noise std [rad] (default 1 degree).
        sigma_radius: radius measurement noise std [m].
        accel_noise: white acceleration noise density [m/s^2/sqrt(Hz)] for forces the
            model leaves out; 0 (default) trusts the model: the ballistic flight, or with
            ``aero`` the aerodynamic model with uncertain coefficients.
        angular_accel_noise: white angular-acceleration noise density [rad/s^2/sqrt(Hz)]
            (unmodelled torques, the aerodynamic moment), mapped to the momentum through the
            transverse inertia.
        radius_rate_noise: white noise density on d^2 r/dt^2 [m/s^2/sqrt(Hz)].
        prior_speed_std: prior std of each velocity component at a start from a measurement
            [m/s].
        prior_omega_std: prior std of each body angular-velocity component at a start from a
            measurement [rad/s].
        gate_probability: chi-square gate probability (3 dof each) of the position and of
            the orientation innovation.
        max_consecutive_rejections: rejections in a row of one part after which that part
            restarts.
        aero: the aerodynamic model (:class:`tosscatch.bodies.aero.DiscAerodynamics`) whose
            force coefficients ``(C_D0, C_D90, C_La)`` are estimated; ``None`` flies in a
            vacuum.
        aero_coefficient_std: prior std (3,) [-] of ``(C_D0, C_D90, C_La)``; default 20 % of
            the model's values.
        max_step: largest integration substep [s] of the aerodynamic translation model.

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
        accel_noise: float = 0.0,
        angular_accel_noise: float = 0.05,
        radius_rate_noise: float = 0.05,
        prior_speed_std: float = 5.0,
        prior_omega_std: float = 60.0,
        gate_probability: float = 0.9999,
        max_consecutive_rejections: int = 3,
        aero: DiscAerodynamics | None = None,
        aero_coefficient_std: Any = None,
        max_step: float = 0.02,
    ) -> None:
        # chi2.ppf(p, k) is 2 gammaincinv(k / 2, p) (SciPy's own definition); scipy.stats
        # itself would cost about 0.5 s of import in every process.
        from scipy.special import gammaincinv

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
        # per part (position, orientation): the chi-square quantile with 3 dof
        self.gate = float(2.0 * gammaincinv(3 / 2, prob))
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
        if aero is not None and not isinstance(aero, DiscAerodynamics):
            raise EstimationError(
                "aero", f"must be a DiscAerodynamics or None, got {type(aero).__name__}"
            )
        self.aero = aero
        self.max_step = positive(max_step, "max_step", EstimationError)
        if aero is None:
            self._c_std = np.zeros(0)
        elif aero_coefficient_std is None:
            self._c_std = 0.2 * np.abs(aero.coefficients)
        else:
            std = vector(aero_coefficient_std, 3, "aero_coefficient_std", EstimationError)
            if np.any(std < 0.0):
                raise EstimationError("aero_coefficient_std", f"must be >= 0, got {std}")
            self._c_std = std
        self._nt = 6 if aero is None else 9  # translational state size
        self._R_meas_p = self.sigma_p**2 * np.eye(3)
        self._R_meas_th = self.sigma_theta**2 * np.eye(3)
        self._G = np.zeros((9, 9))  # error dynamics of the air model; [0:3, 3:6] stays 1
        self._G[0:3, 3:6] = np.eye(3)
        self._I9 = np.eye(9)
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
        self._x_t = np.zeros(self._nt)  # [p; v (; c)] world
        self._P_t = np.zeros((self._nt, self._nt))
        self._R = np.eye(3)
        self._pi = np.zeros(3)
        self._P_r = np.zeros((6, 6))  # over [dtheta (world); dpi]
        self._radius: Array | None = None  # [r, dr/dt]
        self._P_radius = np.zeros((2, 2))
        self._t_radius = math.nan
        self.accepted_count = 0
        self.rejected_count = 0
        self.position_rejected_count = 0
        self.orientation_rejected_count = 0
        self.reset_count = 0
        self._rejections_p = 0
        self._rejections_th = 0

    @property
    def initialized(self) -> bool:
        """True once a measurement or :meth:`start` has started the track."""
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
        a, c = self.dough.principal_inertia_unchecked(self._t)
        L = self._R.T @ self._pi
        omega = np.array([L[0] / a, L[1] / a, L[2] / c])
        return DoughState.unchecked(
            self._x_t[:3].copy(), self._x_t[3:6].copy(), self._R.copy(), omega, self._t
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
        T[3:, :3] = I_inv @ self._R.T @ fast.hat(self._pi)
        T[3:, 3:] = I_inv @ self._R.T
        P = np.zeros((12, 12))
        P[:6, :6] = self._P_t[:6, :6]
        P[6:, 6:] = T @ self._P_r @ T.T
        return P

    @property
    def aero_coefficients(self) -> tuple[Array, Array] | None:
        """(estimate (3,), covariance (3, 3)) of ``(C_D0, C_D90, C_La)``, or None in a vacuum."""
        if self.aero is None or not self._initialized:
            return None
        return self._x_t[6:].copy(), self._P_t[6:, 6:].copy()

    @property
    def radius_estimate(self) -> tuple[float, float] | None:
        """(radius [m], its std [m]) from the radius channel, or None if never measured."""
        if self._radius is None:
            return None
        return float(self._radius[0]), math.sqrt(float(self._P_radius[0, 0]))

    # -- model ---------------------------------------------------------------------------

    def _propagate_translation(self, dt: float) -> tuple[Array, Array]:
        """Prior ``[p; v (; c)]`` and its covariance at ``self._t + dt`` (module docstring)."""
        q = self.accel_noise**2
        if self.aero is None:
            g = self.gravity
            px, py, pz, vx, vy, vz = self._x_t.tolist()
            x = np.array(
                [px + dt * vx, py + dt * vy, pz + dt * vz - 0.5 * g * dt * dt, vx, vy, vz - g * dt]
            )
            P = self._P_t.copy()
            # F = [[1, dt 1], [0, 1]]: P' = F P F^T written out by blocks
            P[:3, :] += dt * P[3:, :]
            P[:, :3] += dt * P[:, 3:]
            if q > 0.0:
                adt = abs(dt)
                P.flat[[0, 7, 14]] += q * adt**3 / 3.0
                P.flat[[3, 10, 17, 18, 25, 32]] += q * dt * adt / 2.0
                P.flat[[21, 28, 35]] += q * adt
            return x, P
        return self._propagate_aero(self._x_t, self._P_t, dt)

    def _propagate_aero(self, x0: Array, P0: Array, dt: float) -> tuple[Array, Array]:
        """RK4 mean and second-order transition over substeps (module docstring)."""
        aero = self.aero
        assert aero is not None
        dough, g, t0 = self.dough, self.gravity, self._t
        shape = dough.shape
        assert shape is not None
        steps = max(1, math.ceil(abs(dt) / self.max_step - 1e-9))
        h = dt / steps
        n0 = self._R[:, 2]
        pi = self._pi
        wind = aero.wind.tolist()
        k_rho = aero.air_density * math.pi / dough.mass  # rho A / m = k_rho r^2
        x = x0.tolist()
        c = x[6:]
        P = P0
        q = self.accel_noise**2
        adt = abs(h)
        G, I9 = self._G, self._I9

        def normal(t: float) -> Array:
            A, _ = dough.inverse_inertia_integrals_unchecked(t0, t)
            return np.asarray(pin.exp3(A * pi)) @ n0

        def accel(v: list[float], n: Array, ra: float) -> tuple[float, float, float]:
            u = (v[0] - wind[0], v[1] - wind[1], v[2] - wind[2])
            ax, ay, az = force_unchecked(c, u, n.tolist(), ra)
            return ax, ay, az - g

        t = t0
        n_a = n0
        ra_a = k_rho * float(shape.radius(t)) ** 2
        for _ in range(steps):
            t_mid, t_end = t + 0.5 * h, t + h
            n_m = normal(t_mid)
            n_b = normal(t_end)
            ra_m = k_rho * float(shape.radius(t_mid)) ** 2
            ra_b = k_rho * float(shape.radius(t_end)) ** 2
            p, v = x[:3], x[3:6]
            a1 = accel(v, n_a, ra_a)
            v2 = [v[i] + 0.5 * h * a1[i] for i in range(3)]
            a2 = accel(v2, n_m, ra_m)
            v3 = [v[i] + 0.5 * h * a2[i] for i in range(3)]
            a3 = accel(v3, n_m, ra_m)
            v4 = [v[i] + h * a3[i] for i in range(3)]
            a4 = accel(v4, n_b, ra_b)
            # error dynamics at the midpoint (v3 is the midpoint estimate of the velocity)
            u_m = np.array([v3[0] - wind[0], v3[1] - wind[1], v3[2] - wind[2]])
            _, basis, J = force_terms_unchecked(ra_m, np.array(c), u_m, n_m)
            G[3:6, 3:6] = J
            G[3:6, 6:9] = basis
            Gh = G * h
            Phi_k = I9 + Gh + 0.5 * (Gh @ Gh)
            P = Phi_k @ P @ Phi_k.T
            if q > 0.0:  # the white acceleration's noise on the diagonals of the p, v blocks
                P.flat[_AERO_PP] += q * adt**3 / 3.0
                P.flat[_AERO_PV] += q * h * adt / 2.0
                P.flat[_AERO_VV] += q * adt
            x = [
                *(p[i] + h * (v[i] + h * (a1[i] + a2[i] + a3[i]) / 6.0) for i in range(3)),
                *(v[i] + h * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]) / 6.0 for i in range(3)),
                *c,
            ]
            t, n_a, ra_a = t_end, n_b, ra_b  # the next step starts where this one ends
        return np.array(x), 0.5 * (P + P.T)

    def _propagate_rotation(self, dt: float) -> tuple[Array, Array]:
        """Prior rotation and 6x6 covariance over [dtheta; dpi] at ``self._t + dt``."""
        t0 = self._t
        R_new, F = _rotation_flow(self.dough, self._R, self._pi, t0, dt, self._F_buffer)
        Pr = F @ self._P_r @ F.T
        a, _ = self.dough.principal_inertia_unchecked(t0)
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
        _check_rotation(R, "R_meas")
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
                accepted position.

        Returns:
            An :class:`UpdateResult`; outliers are rejected by the gates, not raised.

        Raises:
            EstimationError: naming ``t`` (non-finite or going backwards), ``p_meas``,
                ``R_meas`` (shape, finiteness, orthonormality) or ``radius``; the estimator is
                unchanged.
        """
        tt, p, R = self._check(t, p_meas, R_meas, radius)
        self._t_last_seen = tt
        if not self._initialized:
            self._start_translation(tt, p)
            self._start_rotation(tt, R)
            self._start_common(tt, radius)
            return UpdateResult(True, "initialized", math.nan, tt)
        dt = tt - self._t
        x, Pt = self._propagate_translation(dt)
        R_prior, Pr = self._propagate_rotation(dt)
        return self._fuse(tt, p, R, radius, (x, Pt, R_prior, Pr))

    def fuse_own_prediction(self, t: float) -> None:
        """:meth:`update` at ``t`` [s] with the measurement :meth:`predict` gives there (zero
        innovations, no radius), from one propagation: ``predict`` then ``update`` would
        propagate twice to the same prior (what :class:`CovarianceForecast` fuses).

        Raises:
            EstimationError: before the first update, or ``t`` not finite or before the last
                measurement.
        """
        self._require_track()
        tt = scalar(t, "t", EstimationError)
        if tt < self._t_last_seen:
            raise EstimationError(
                "t", f"time stamps must not go backwards: {tt} < last {self._t_last_seen}"
            )
        self._t_last_seen = tt
        dt = tt - self._t
        x, Pt = self._propagate_translation(dt)
        R_prior, Pr = self._propagate_rotation(dt)
        self._fuse(tt, x[:3].copy(), R_prior.copy(), None, (x, Pt, R_prior, Pr))

    def _fuse(
        self, tt: float, p: Array, R: Array, radius: float | None,
        prior: tuple[Array, Array, Array, Array],
    ) -> UpdateResult:  # fmt: skip
        """The gates and the Kalman updates of :meth:`update` from the propagated ``prior``
        ``(x, P_t, R, P_r)`` at ``tt`` [s]."""
        x, Pt, R_prior, Pr = prior
        # -- gates, one per part
        r_p = p - x[:3]
        S_p_inv = fast.inv3(Pt[:3, :3] + self._R_meas_p)
        nis_p = float(r_p @ S_p_inv @ r_p)
        r_th = pin.log3(R @ R_prior.T)
        S_th_inv = fast.inv3(Pr[:3, :3] + self._R_meas_th)
        nis_th = float(r_th @ S_th_inv @ r_th)
        ok_p = nis_p <= self.gate  # NaN-safe: a NaN nis is rejected
        ok_th = nis_th <= self.gate
        self._rejections_p = 0 if ok_p else self._rejections_p + 1
        self._rejections_th = 0 if ok_th else self._rejections_th + 1
        restart_p = self._rejections_p >= self.max_consecutive_rejections
        restart_th = self._rejections_th >= self.max_consecutive_rejections
        self.position_rejected_count += int(not ok_p)
        self.orientation_rejected_count += int(not ok_th)
        self.rejected_count += int(not (ok_p and ok_th))
        # -- translation: Kalman update with H = [1, 0 (, 0)]
        if ok_p:
            K = Pt[:, :3] @ S_p_inv
            x = x + K @ r_p
            Pt = Pt - K @ Pt[:3, :]
            self._x_t, self._P_t = x, 0.5 * (Pt + Pt.T)
        elif restart_p:
            self._restart_translation(tt, p, x, Pt)
        else:
            self._x_t, self._P_t = x, Pt  # the prior: time moves on
        # -- rotation: error-state update, injected on the left
        if ok_th:
            K_r = Pr[:, :3] @ S_th_inv
            dx = K_r @ r_th
            self._R = pin.exp3(dx[:3]) @ R_prior
            self._pi = self._pi + dx[3:]
            Pr = Pr - K_r @ Pr[:3, :]
            self._P_r = 0.5 * (Pr + Pr.T)
        elif restart_th:
            self._start_rotation(tt, R)
        else:
            self._R, self._P_r = R_prior, Pr
        self._t = tt
        if restart_p or restart_th:
            self.reset_count += 1
            self._rejections_p = 0 if restart_p else self._rejections_p
            self._rejections_th = 0 if restart_th else self._rejections_th
        used_p, used_th = ok_p or restart_p, ok_th or restart_th
        if radius is not None and used_p:
            self._update_radius(tt, float(radius))
        if used_p or used_th:
            self.accepted_count += 1
        if restart_p or restart_th:
            reason = "reinitialized"
        elif ok_p and ok_th:
            reason = "accepted"
        elif ok_th:
            reason = "position_gate"
        elif ok_p:
            reason = "orientation_gate"
        else:
            reason = "gate"
        return UpdateResult(
            used_p or used_th, reason, nis_p + nis_th, tt, nis_p, nis_th, used_p, used_th
        )

    def start(self, state: DoughState, covariance: Any) -> None:
        """Start (or restart) the track from a known state, e.g. the release.

        Args:
            state: the dough's state at ``state.t`` (the scenario clock).
            covariance: its uncertainty (12, 12) over ``[dp; dv; dtheta; domega]`` [m, m/s,
                rad, rad/s] (world-frame ``dtheta``, body ``domega``), as
                :attr:`covariance`; the blocks coupling translation and rotation are
                ignored. With aerodynamics the coefficients start from the model's values
                and ``aero_coefficient_std``.

        Raises:
            EstimationError: ``state`` not a :class:`DoughState`, ``covariance`` not a
                symmetric positive semi-definite (12, 12) matrix, or ``state.t`` before a
                measurement already fused.
        """
        if not isinstance(state, DoughState):
            raise EstimationError("state", f"must be a DoughState, got {type(state).__name__}")
        P = matrix(covariance, (12, 12), "covariance", EstimationError)
        if not np.allclose(P, P.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(P).max()))):
            raise EstimationError("covariance", "must be symmetric")
        if float(np.linalg.eigvalsh(P).min()) < -1e-12 * max(1.0, float(np.abs(P).max())):
            raise EstimationError("covariance", "must be positive semi-definite")
        t = float(state.t)
        if t < self._t_last_seen:
            raise EstimationError(
                "state.t", f"must not be before the last measurement ({self._t_last_seen} s)"
            )
        self.reset()
        x = np.zeros(self._nt)
        x[:3], x[3:6] = state.p, state.v
        Pt = np.zeros((self._nt, self._nt))
        Pt[:6, :6] = P[:6, :6]
        if self.aero is not None:
            x[6:] = self.aero.coefficients
            Pt[6:, 6:] = np.diag(self._c_std**2)
        self._x_t, self._P_t = x, Pt
        self._R = state.R.copy()
        I = self.dough.inertia(t)
        self._pi = state.R @ I @ state.omega
        T = np.zeros((6, 6))  # [dtheta; domega] -> [dtheta; dpi]
        T[:3, :3] = np.eye(3)
        T[3:, :3] = -fast.hat(self._pi)
        T[3:, 3:] = state.R @ I
        Pr = T @ P[6:, 6:] @ T.T
        self._P_r = 0.5 * (Pr + Pr.T)
        self._start_common(t, None)
        self.accepted_count = 0
        self._t_last_seen = t

    def _start_common(self, t: float, radius: float | None) -> None:
        self._initialized = True
        self._t = t
        self._rejections_p = 0
        self._rejections_th = 0
        self.accepted_count += 1
        self._radius = None
        if radius is not None:
            self._update_radius(t, float(radius))

    def _start_translation(self, t: float, p: Array) -> None:
        """Translation from one position and a diffuse velocity prior (coefficients: model)."""
        x = np.zeros(self._nt)
        x[:3] = p
        Pt = np.zeros((self._nt, self._nt))
        Pt[:3, :3] = self.sigma_p**2 * np.eye(3)
        Pt[3:6, 3:6] = self.prior_speed_std**2 * np.eye(3)
        if self.aero is not None:
            x[6:] = self.aero.coefficients
            Pt[6:, 6:] = np.diag(self._c_std**2)
        self._x_t, self._P_t = x, Pt

    def _restart_translation(self, t: float, p: Array, x_prior: Array, P_prior: Array) -> None:
        """A lost position track: restart ``p``, ``v``; keep the coefficients' estimate."""
        self._start_translation(t, p)
        if self.aero is not None:
            self._x_t[6:] = x_prior[6:]
            self._P_t[6:, 6:] = P_prior[6:, 6:]

    def _start_rotation(self, t: float, R: Array) -> None:
        """Rotation from one orientation and a diffuse angular-velocity prior."""
        self._R = R.copy()
        self._pi = np.zeros(3)
        I = self.dough.inertia(t)
        self._P_r = np.zeros((6, 6))
        self._P_r[:3, :3] = self._R_meas_th
        self._P_r[3:, 3:] = self.prior_omega_std**2 * (R @ I @ I @ R.T)  # pi = R I w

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

        With aerodynamics the translation is integrated with the estimated coefficients
        and its covariance includes theirs (module docstring).

        Raises:
            EstimationError: before the first update, or a non-finite ``t_future``.
        """
        self._require_track()
        tf = scalar(t_future, "t_future", EstimationError)
        dt = tf - self._t
        x, Pt = self._propagate_translation(dt)
        R, Pr = self._propagate_rotation(dt)
        mean = predict_unchecked(self.dough, self.state, dt, self.gravity)
        return PosePrediction(
            t=tf,
            p=x[:3],
            R=R,
            v=x[3:6],
            omega=mean.omega.copy(),
            cov_p=Pt[:3, :3].copy(),
            cov_R=Pr[:3, :3].copy(),
            cov_v=Pt[3:6, 3:6].copy(),
        )

    def forecast_translation_covariance(self, frame_times: Any) -> Array:
        """The covariance (F, 6, 6) of ``[p; v]`` [m, m/s] the track will have after fusing a
        frame at each of ``frame_times`` [s] (increasing, from :attr:`t` on), before any of them
        is taken (:class:`CovarianceForecast`, run through all of them). This estimator is
        unchanged.

        Raises:
            EstimationError: before the first update, or times that are not finite and
                increasing from :attr:`t`.
        """
        self._require_track()
        times = np.asarray(frame_times, dtype=float)
        ok = times.ndim == 1 and bool(np.all(np.isfinite(times)))
        if not ok or (times.size and not (times[0] >= self._t and np.all(np.diff(times) > 0.0))):
            raise EstimationError("frame_times", f"must increase from t = {self._t:g} s")
        forecast = CovarianceForecast(self, iter(times.tolist()))
        forecast.through(float(times[-1]) if times.size else self.t)
        return np.array(forecast.covariances).reshape(-1, 6, 6)


class CovarianceForecast:
    """The covariance of ``[p; v]`` the track of an estimator will have after each camera
    frame still to come, computed only as far as asked (:meth:`through`): each frame is fused
    into a copy of the estimator as its own prediction.

    Why that is the forecast: the Kalman covariance does not depend on the measured values
    (in a vacuum the translation filter is linear, so the forecast is exact); with air it
    depends on them only through the linearisation point, here the predicted mean instead of
    the estimate the real frames will give. Zero innovations pass every gate, so the forecast
    assumes every frame is accepted. The estimator itself is unchanged.
    """

    def __init__(self, estimator: FlightEstimator, frame_times: Iterator[float]) -> None:
        """``frame_times``: the frames' times [s], increasing from the estimator's :attr:`t`
        on (any iterator, endless too).

        Raises:
            EstimationError: before the estimator's first update.
        """
        estimator._require_track()
        self._twin = copy.deepcopy(estimator)
        self._frames = frame_times
        self._pending: float | None = next(frame_times, None)
        self.times: list[float] = []  # [s] the frames fused so far
        self.covariances: list[Array] = []  # (6, 6) after each of them

    def through(self, t: float) -> tuple[float, Array] | None:
        """The last frame at or before ``t`` [s] and the covariance (6, 6) after it (None
        when no frame comes by ``t``).

        Raises:
            EstimationError: a frame time that is not finite or does not increase from the
                estimator's :attr:`t`.
        """
        twin = self._twin
        while self._pending is not None and self._pending <= t:
            tk = self._pending
            last = self.times[-1] if self.times else None
            if not math.isfinite(tk) or tk < twin.t or (last is not None and tk <= last):
                raise EstimationError("frame_times", f"must increase from t = {twin.t:g} s")
            twin.fuse_own_prediction(tk)  # = twin.update(tk, *twin.predict(tk)'s p, R)
            self.times.append(tk)
            self.covariances.append(twin._P_t[:6, :6].copy())
            self._pending = next(self._frames, None)
        k = bisect.bisect_right(self.times, t) - 1
        return None if k < 0 else (self.times[k], self.covariances[k])


def _check_rotation(R: Array, field: str) -> None:
    if R.shape != (3, 3):
        raise EstimationError(field, f"must have shape (3, 3), got {R.shape}")
    flat = R.ravel().tolist()
    if not all(math.isfinite(x) for x in flat):
        raise EstimationError(field, "must be finite (no NaN or Inf)")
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
            field, f"must be orthonormal (|R^T R - I|_max <= {_ROT_TOL}), got {orth:.3g}"
        )
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if det < 0.0:
        raise EstimationError(field, f"must have det = +1, got {det:.6g}")
