"""The landing: from the matched hand a gap below the dough to the first touch.

The matched plan ends at t_f with the palm moving with the predicted dough (velocity, spin,
tilt rates) but its fingertips ``catch.landing_gap`` below the predicted lower face: the
plan's catch point is ``l_h + gap`` below the dough's centre. An error ``e`` of the estimate
along the normal then cannot bring the first touch before t_f while ``e < gap`` (a matched
plan that aims at the face itself closes its gap as a cubic in the time left, so ``e`` moves
the touch tens of milliseconds earlier, into an unmatched state). From t_f on the hand keeps
the pose it had relative to the predicted dough, ``T_off = T_dough^-1 T_tool`` at t_f, and
only closes the gap along the dough's normal at ``catch.landing_speed`` after a smooth start
(:class:`LandingProfile`):

    T_tool(t) = T_dough(t) T_off(tau),  p_off(tau) = p_off(0) + s(tau) e3,  tau = t - t_f

with ``T_dough`` the closed-form flight (:class:`~tosscatch.planning.FlightPrediction`), so
the reference's twist and acceleration are the dough frame's plus the closing (derived in
:func:`landing_reference`). The flight phase tracks it with the catch controller until the
first tick at which a fingertip or the palm touches the true dough.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.control.catch import CatchReference
from tosscatch.lie import fast
from tosscatch.planning import FlightPrediction

__all__ = ["Landing", "LandingProfile", "landing_reference", "normal_std"]

_E3 = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class LandingProfile:
    """The gap's closing ``s(tau)`` [m] after t_f: the rate rises from 0 to ``speed`` [m/s]
    along the quintic smooth step ``S(x) = 10 x^3 - 15 x^4 + 6 x^5`` over ``ramp`` [s]
    (continuous acceleration, no jerk step at the start), then stays at ``speed``."""

    gap: float  # [m] fingertips below the predicted lower face at t_f
    speed: float  # [m/s]
    ramp: float  # [s]

    def closing(self, tau: float) -> tuple[float, float, float]:
        """``(s, s', s'')`` [m, m/s, m/s^2] at ``tau`` [s] after t_f (0 before)."""
        v, T = self.speed, self.ramp
        if tau <= 0.0:
            return 0.0, 0.0, 0.0
        if T <= 0.0 or tau >= T:
            return v * (tau - 0.5 * T), v, 0.0  # int_0^1 S = 1/2
        x = tau / T
        s = v * T * x**4 * (2.5 - 3.0 * x + x * x)  # v T int_0^x S
        rate = v * x**3 * (10.0 - 15.0 * x + 6.0 * x * x)
        accel = v / T * 30.0 * x * x * (1.0 - x) ** 2
        return s, rate, accel

    def expected_duration(self) -> float:
        """[s] after t_f until the gap is closed (the estimate exact)."""
        return self.time_to(self.gap)

    def time_to(self, distance: float) -> float:
        """The ``tau`` [s] at which the closing reaches ``distance`` [m] (bisection in the ramp)."""
        v, T = self.speed, self.ramp
        if distance <= 0.0:
            return 0.0
        if distance >= 0.5 * v * T:
            return distance / v + 0.5 * T
        lo, hi = 0.0, T
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.closing(mid)[0] < distance else (lo, mid)
        return 0.5 * (lo + hi)


@dataclass(frozen=True)
class Landing:
    """A landing under way: the prediction it follows (its ``t = 0`` at ``t_prediction`` [s],
    scenario clock, replaced as camera frames update the estimate), the tool's pose in the
    predicted dough's frame at t_f (``R_off`` (3, 3), ``p_off`` (3,) [m]), ``t_matched`` [s]
    (t_f), the time ``timeout`` [s] after t_f by which the gap plus three standard
    deviations of the estimate along the normal are closed, and ``room`` [s]: how long after
    t_f the catch window keeps the pose reachable (``JointReach.hold`` at this t_f; NaN when
    the window is not the joints')."""

    prediction: FlightPrediction
    t_prediction: float
    R_off: Array
    p_off: Array
    profile: LandingProfile
    t_matched: float
    timeout: float
    room: float = math.nan

    @staticmethod
    def start(
        prediction: FlightPrediction, t_prediction: float, T_tool: Array, t_matched: float,
        profile: LandingProfile, sigma_normal: float, room: float = math.nan,
    ) -> Landing:  # fmt: skip
        """The landing from the tool's planned pose ``T_tool`` (4, 4) at ``t_matched``."""
        tp = t_matched - t_prediction
        R, p = prediction.R(tp), prediction.p(tp)
        R_off = R.T @ T_tool[:3, :3]
        p_off = R.T @ (T_tool[:3, 3] - p)
        timeout = profile.time_to(profile.gap + 3.0 * sigma_normal)
        return Landing(prediction, t_prediction, R_off, p_off, profile, t_matched, timeout, room)

    def reference(self, t: float) -> CatchReference:
        """The controller's reference at scenario time ``t`` [s]."""
        return landing_reference(
            self.prediction, t - self.t_prediction, self.R_off, self.p_off,
            self.profile.closing(t - self.t_matched),
        )  # fmt: skip

    def expected_duration(self) -> float:
        """[s] after t_f until the planned gap is closed (the estimate exact)."""
        return self.profile.expected_duration()


def landing_reference(
    flight: FlightPrediction, t: float, R_off: Array, p_off0: Array,
    closing: tuple[float, float, float],
) -> CatchReference:  # fmt: skip
    """The tool rigidly offset from the predicted dough, closing along its normal.

    With the dough at ``(R, p)``, body angular velocity ``w`` and ``w' = I^-1 (I w x w)``
    (torque-free, Euler's equations), velocity ``v`` and acceleration ``-gamma e3``, and the
    offset ``p_off = p_off0 + s e3`` (dough frame):

        u = w x p_off + s' e3,                 v_t = v + R u
        a_t = -gamma e3 + R (w x u + w' x p_off + w x s' e3 + s'' e3)
        R_t = R R_off,  w_t = R_off^T w,  w_t' = R_off^T w'
        V = [R_t^T v_t; w_t],  V' = [R_t^T a_t - w_t x R_t^T v_t; w_t']

    (body twist and its time derivative, as :meth:`CatchPlan.sample` reports them).
    """
    s, ds, dds = closing
    R, p, v = flight.R(t), flight.p(t), flight.v(t)
    w, dw = flight.omega(t), flight.omega_rate(t)
    off = np.asarray(p_off0, dtype=float) + s * _E3
    u = fast.cross(w, off) + ds * _E3
    v_t = v + R @ u
    a_t = np.array([0.0, 0.0, -flight.gravity]) + R @ (
        fast.cross(w, u) + fast.cross(dw, off) + ds * fast.cross(w, _E3) + dds * _E3
    )
    R_t = R @ R_off
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R_t, p + R @ off
    w_t, dw_t = R_off.T @ w, R_off.T @ dw
    v_body = R_t.T @ v_t
    V = np.concatenate((v_body, w_t))
    dV = np.concatenate((R_t.T @ a_t - fast.cross(w_t, v_body), dw_t))
    return CatchReference(T, V, dV)


def normal_std(cov_p: Array, normal: Array) -> float:
    """[m] the standard deviation of a position covariance (3, 3) along ``normal`` (3,)."""
    n = np.asarray(normal, dtype=float)
    return math.sqrt(max(float(n @ np.asarray(cov_p) @ n), 0.0))
