"""Free flight of the dough: closed-form prediction and a Lie-group simulator.

Prediction (:func:`predict`, :func:`predict_many`) is closed form, because the catch
planner calls it thousands of times per second:

- Centre of mass (Satici Sec. V-B): ``p(t) = p0 + v0 t - gamma t^2 e3 / 2``,
  ``v(t) = v0 - gamma t e3``.
- Orientation of an axisymmetric body ``I = diag(a(t), a(t), c(t))`` without torque.
  Eq. (6) reduces to ``d/dt L + w x L = 0`` for the body momentum ``L = I w``. Its third
  component gives ``L3 = c w3 = const`` (``(w x L)_3 = a w1 w2 - a w2 w1 = 0``). For the
  transverse part ``l = L1 + i L2`` one finds ``dl/dt = i lambda(t) l`` with
  ``lambda = L3 (1/a - 1/c)``: the transverse momentum keeps its length and turns about
  body z by ``int lambda``. The spatial momentum ``pi = R L`` is constant, and
  ``w = I^-1 L = L / a - lambda e3``. The ansatz
  ``R(t) = exp(alpha(t) pi^/|pi|) R0 exp(beta(t) e3^)`` has body velocity
  ``R^T R' = alpha' R^T pi/|pi| + beta' e3``, which matches ``w`` for
  ``alpha' = |pi| / a`` and ``beta' = -lambda``. Hence, with the two quadratures
  ``A(t) = int_0^t ds / a(s)`` and ``C(t) = int_0^t ds / c(s)``,

      R(t) = exp(A(t) pi^) R0 exp((C(t) - A(t)) L3 e3^),
      L(t) = exp(-(C - A) L3 e3^) L(0),        w(t) = I(t)^-1 L(t).

  For a constant shape ``A = t / a``, ``C = t / c`` and this is the classical torque-free
  symmetric top (body cone rate ``(c - a) w3 / a``). For a changing shape the quadratures
  are evaluated by Gauss–Legendre (:meth:`Dough.inverse_inertia_integrals`).

Simulation (:func:`simulate_flight`) integrates eqs. (6)-(7) as written, with an optional
external body wrench, on SO(3) x R^3 by the fourth-order Runge–Kutta–Munthe-Kaas method:
``R = R_k exp(theta^)``, ``theta' = J_r(theta)^-1 w``, classical RK4 on ``theta`` and on
``(p, v_body, w)``. It is the independent reference that :func:`predict` is tested against,
and it accepts any :class:`InertialBody` (a full, non-axisymmetric time-varying inertia).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin

from tosscatch._validate import Array, positive, scalar, vector
from tosscatch.bodies.dough import (
    GRAVITY,
    Dough,
    DoughState,
    _angular_acceleration,
    _gravity,
    _linear_acceleration,
    _state_unchecked,
)
from tosscatch.errors import BodyError
from tosscatch.lie import fast

logger = logging.getLogger(__name__)

WrenchInput = Callable[[float, DoughState], Any]
"""``wrench(t, state) -> (6,)`` external body wrench [f; tau] [N, N m], body frame."""


@runtime_checkable
class InertialBody(Protocol):
    """Anything with a constant mass and a time-varying body inertia (e.g. a Dough)."""

    @property
    def mass(self) -> float:
        """m [kg]."""
        ...

    def inertia(self, t: float) -> Array:
        """Body inertia (3, 3) [kg m^2] about the centre of mass."""
        ...

    def inertia_rate(self, t: float) -> Array:
        """dI/dt (3, 3) [kg m^2/s]."""
        ...


# -- closed-form prediction -------------------------------------------------------------


def predict(dough: Dough, state: DoughState, t: float, gravity: float = GRAVITY) -> DoughState:
    """Torque-free flight state ``t`` seconds after ``state`` (closed form).

    Args:
        dough: the body model (its shape law gives the inertia on the scenario clock).
        state: the state at ``state.t``.
        t: prediction horizon [s]; negative values predict backwards.
        gravity: gamma [m/s^2], gravity is ``-gamma e3`` in the world frame.

    Returns:
        The state at ``state.t + t``.

    Raises:
        BodyError: ``dough``/``state`` of the wrong type, non-finite ``t``, negative gravity.
    """
    if not isinstance(dough, Dough):
        raise BodyError("dough", f"must be a Dough, got {type(dough).__name__}")
    if not isinstance(state, DoughState):
        raise BodyError("state", f"must be a DoughState, got {type(state).__name__}")
    dt = scalar(t, "t", BodyError)
    g = gravity if gravity == GRAVITY else _gravity(gravity)
    return predict_unchecked(dough, state, dt, g)


def predict_unchecked(dough: Dough, state: DoughState, dt: float, g: float) -> DoughState:
    """:func:`predict` without input checks, for hot loops (``dt`` [s], ``g`` [m/s^2] floats)."""
    # Scalar arithmetic on Python floats: each numpy call on a 3-vector costs ~1 us, which
    # would dominate this function.
    t0 = state.t
    t1 = t0 + dt
    px, py, pz = state.p.tolist()
    vx, vy, vz = state.v.tolist()
    p = np.array([px + vx * dt, py + vy * dt, pz + vz * dt - 0.5 * g * dt * dt])  # Sec. V-B
    v = np.array([vx, vy, vz - g * dt])
    a0, c0 = dough.principal_inertia_unchecked(t0)
    w0, w1, w2 = state.omega.tolist()
    L0, L1, L2 = a0 * w0, a0 * w1, c0 * w2  # body angular momentum I w
    R0 = state.R
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R0.tolist()
    A, C = dough.inverse_inertia_integrals_unchecked(t0, t1)
    # A * pi, with pi = R0 L the conserved spatial angular momentum
    rot = np.array(
        [
            A * (r00 * L0 + r01 * L1 + r02 * L2),
            A * (r10 * L0 + r11 * L1 + r12 * L2),
            A * (r20 * L0 + r21 * L1 + r22 * L2),
        ]
    )
    beta = (C - A) * L2
    cb = math.cos(beta)
    sb = math.sin(beta)
    # pin.exp3: the unchecked C++ exponential (this is the planner's hot path).
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = (pin.exp3(rot) @ R0).tolist()
    R1 = np.array(  # (exp(A pi^) R0) exp(beta e3^)
        [
            [cb * m00 + sb * m01, cb * m01 - sb * m00, m02],
            [cb * m10 + sb * m11, cb * m11 - sb * m10, m12],
            [cb * m20 + sb * m21, cb * m21 - sb * m20, m22],
        ]
    )
    a1, c1 = dough.principal_inertia_unchecked(t1)
    omega1 = np.array([(cb * L0 + sb * L1) / a1, (cb * L1 - sb * L0) / a1, L2 / c1])
    return _state_unchecked(p, v, R1, omega1, t1)


@dataclass(frozen=True, eq=False)
class DoughTrajectory:
    """The dough's states at several times: the one trajectory type of the library.

    Predicted (:func:`predict_many`), simulated (:class:`FlightTrajectory`, which adds the
    integrator's report) or logged by a scenario.

    Attributes:
        t: absolute times (N,) [s] on the scenario clock.
        p: centre of mass (N, 3) [m], world.
        v: velocity (N, 3) [m/s], world.
        R: rotations body-to-world (N, 3, 3).
        omega: body angular velocity (N, 3) [rad/s].
    """

    t: Array
    p: Array
    v: Array
    R: Array
    omega: Array

    def state(self, k: int) -> DoughState:
        """The k-th sample as a :class:`DoughState`."""
        return _state_unchecked(
            self.p[k].copy(),
            self.v[k].copy(),
            self.R[k].copy(),
            self.omega[k].copy(),
            float(self.t[k]),
        )

    @property
    def final(self) -> DoughState:
        """The last sample."""
        return self.state(len(self.t) - 1)


def predict_many(
    dough: Dough, state: DoughState, times: Any, gravity: float = GRAVITY
) -> DoughTrajectory:
    """:func:`predict` at many horizons at once.

    Args:
        dough: the body model.
        state: the state at ``state.t``.
        times: horizons (N,) [s] relative to ``state.t`` (any order, any sign).
        gravity: gamma [m/s^2].

    Returns:
        A :class:`DoughTrajectory` at absolute times ``state.t + times``.
    """
    if not isinstance(dough, Dough):
        raise BodyError("dough", f"must be a Dough, got {type(dough).__name__}")
    if not isinstance(state, DoughState):
        raise BodyError("state", f"must be a DoughState, got {type(state).__name__}")
    try:
        count = int(np.size(times))
    except (TypeError, ValueError) as err:
        raise BodyError("times", "must be a 1-D array of horizons [s]") from err
    tau = vector(times, count, "times", BodyError)
    g = _gravity(gravity)
    e3 = np.array([0.0, 0.0, 1.0])
    p = state.p[None, :] + tau[:, None] * state.v[None, :] - 0.5 * g * (tau**2)[:, None] * e3
    v = state.v[None, :] - g * tau[:, None] * e3
    t0 = state.t
    a0, c0 = dough.principal_inertia_unchecked(t0)
    w = state.omega
    L = np.array([a0 * w[0], a0 * w[1], c0 * w[2]])
    pi = state.R @ L
    n = tau.size
    A = np.empty(n)
    C = np.empty(n)
    a1 = np.empty(n)
    c1 = np.empty(n)
    for k in range(n):  # quadratures are per horizon; closed form for a rigid dough
        A[k], C[k] = dough.inverse_inertia_integrals_unchecked(t0, t0 + float(tau[k]))
        a1[k], c1[k] = dough.principal_inertia_unchecked(t0 + float(tau[k]))
    beta = (C - A) * L[2]
    cb = np.cos(beta)
    sb = np.sin(beta)
    Rz = np.zeros((n, 3, 3))
    Rz[:, 0, 0] = cb
    Rz[:, 0, 1] = -sb
    Rz[:, 1, 0] = sb
    Rz[:, 1, 1] = cb
    Rz[:, 2, 2] = 1.0
    R = fast.exp_so3_batch(A[:, None] * pi[None, :]) @ state.R @ Rz
    omega = np.stack([(cb * L[0] + sb * L[1]) / a1, (cb * L[1] - sb * L[0]) / a1, L[2] / c1], 1)
    return DoughTrajectory(t=t0 + tau, p=p, v=v, R=R, omega=omega)


# -- numerical simulation ---------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class FlightTrajectory(DoughTrajectory):
    """A simulated flight, sampled at every integrator step (a :class:`DoughTrajectory`).

    Attributes:
        t, p, v, R, omega: the samples (:class:`DoughTrajectory`).
        status: ``"ok"`` or ``"non_finite"`` (the state stopped being finite; the arrays
            end at the last finite sample).
        steps: number of integrator steps taken.
        dt: the step used [s] (``duration / ceil(duration / dt_requested)``).
    """

    status: str
    steps: int
    dt: float

    @property
    def ok(self) -> bool:
        """True when the whole duration was integrated."""
        return self.status == "ok"


def simulate_flight(
    body: InertialBody,
    state: DoughState,
    duration: float,
    dt: float,
    wrench: WrenchInput | Any | None = None,
    gravity: float = GRAVITY,
) -> FlightTrajectory:
    """Integrate Satici eqs. (6)-(7) on SO(3) x R^3 with RKMK4 (see the module docstring).

    Args:
        body: a :class:`Dough` or any :class:`InertialBody` (general time-varying inertia).
        state: initial state (its ``t`` starts the clock).
        duration: simulated time [s], > 0.
        dt: requested step [s], > 0; the step used divides ``duration`` evenly.
        wrench: external body wrench [f; tau] (6,) [N, N m]: ``None`` (free flight), a
            constant (6,) array, or a callable ``wrench(t, state) -> (6,)``.
        gravity: gamma [m/s^2].

    Returns:
        A :class:`FlightTrajectory`; ``status == "non_finite"`` if the state blew up.

    Raises:
        BodyError: bad ``body``, ``state``, ``duration``, ``dt``, ``wrench`` or ``gravity``.
    """
    if not isinstance(body, InertialBody):
        raise BodyError("body", "must have mass, inertia(t) and inertia_rate(t)")
    if not isinstance(state, DoughState):
        raise BodyError("state", f"must be a DoughState, got {type(state).__name__}")
    T = positive(duration, "duration", BodyError)
    h_req = positive(dt, "dt", BodyError)
    g = _gravity(gravity)
    m = positive(body.mass, "body.mass", BodyError)
    deriv = _flight_rates(body, m, _wrench_source(wrench), g)

    n = max(1, math.ceil(T / h_req - 1e-9))
    h = T / n
    ts: Array = state.t + h * np.arange(n + 1, dtype=np.float64)
    Rs = np.empty((n + 1, 3, 3))
    xs = np.empty((n + 1, 9))  # [p (world); v_body; omega (body)]
    Rs[0] = state.R
    xs[0, :3] = state.p
    xs[0, 3:6] = state.R.T @ state.v
    xs[0, 6:] = state.omega

    status = "ok"
    last = n
    # Overflow is detected below and reported as a status, not as numpy warnings.
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(n):
            R_new, x_new = _rkmk4_step(deriv, float(ts[k]), Rs[k], xs[k], h)
            if not (np.all(np.isfinite(x_new)) and np.all(np.isfinite(R_new))):
                status = "non_finite"
                last = k
                logger.warning("flight simulation became non-finite at t = %.6g s", ts[k])
                break
            Rs[k + 1] = R_new
            xs[k + 1] = x_new

    Rs, xs, ts = Rs[: last + 1], xs[: last + 1], ts[: last + 1]
    v_world = np.einsum("nij,nj->ni", Rs, xs[:, 3:6])
    return FlightTrajectory(
        t=ts,
        p=xs[:, :3].copy(),
        v=v_world,
        R=Rs,
        omega=xs[:, 6:].copy(),
        status=status,
        steps=last,
        dt=h,
    )


_Rates = Callable[[float, Array, Array], Array]


def _wrench_source(wrench: WrenchInput | Any | None) -> WrenchInput | Array:
    """The external wrench as a callable, or as a constant (6,) array (zero: free flight)."""
    if wrench is None:
        return np.zeros(6)
    if callable(wrench):
        return wrench
    return vector(wrench, 6, "wrench", BodyError)


def _flight_rates(body: InertialBody, m: float, wrench: WrenchInput | Array, g: float) -> _Rates:
    """``x' (t, R, x)`` for ``x = [p (world); v_body; omega (body)]``: Satici eqs. (6)-(7)."""

    def rates(t: float, R: Array, x: Array) -> Array:
        vb, w = x[3:6], x[6:]
        if callable(wrench):
            s = _state_unchecked(x[:3].copy(), R @ vb, R.copy(), w.copy(), t)
            F = vector(wrench(t, s), 6, "wrench(t, state)", BodyError)
        else:
            F = wrench
        I = np.asarray(body.inertia(t), dtype=np.float64)
        I_dot = np.asarray(body.inertia_rate(t), dtype=np.float64)
        out = np.empty(9)
        out[:3] = R @ vb
        out[3:6] = _linear_acceleration(m, R, vb, w, F[:3], g)  # Satici eq. (7)
        out[6:] = _angular_acceleration(I, I_dot, w, F[3:])  # Satici eq. (6)
        return out

    return rates


def _rot_rate(theta: Array, w: Array) -> Array:
    # theta' = J_r(theta)^-1 w for R = R_k exp(theta^); pin.Jlog3(exp(theta)) = J_r^-1.
    return np.asarray(pin.Jlog3(pin.exp3(theta))) @ w


def _rkmk4_step(rates: _Rates, t: float, R: Array, x: Array, h: float) -> tuple[Array, Array]:
    """One Runge-Kutta-Munthe-Kaas step of order 4: R in exponential coordinates at R_k."""
    d1 = rates(t, R, x)
    K1 = x[6:]
    th2 = 0.5 * h * K1
    x2 = x + 0.5 * h * d1
    d2 = rates(t + 0.5 * h, R @ pin.exp3(th2), x2)
    K2 = _rot_rate(th2, x2[6:])
    th3 = 0.5 * h * K2
    x3 = x + 0.5 * h * d2
    d3 = rates(t + 0.5 * h, R @ pin.exp3(th3), x3)
    K3 = _rot_rate(th3, x3[6:])
    th4 = h * K3
    x4 = x + h * d3
    d4 = rates(t + h, R @ pin.exp3(th4), x4)
    K4 = _rot_rate(th4, x4[6:])
    theta = (h / 6.0) * (K1 + 2.0 * K2 + 2.0 * K3 + K4)
    x_new = x + (h / 6.0) * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
    return R @ pin.exp3(theta), x_new
