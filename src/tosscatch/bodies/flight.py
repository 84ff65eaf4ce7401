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
Without a wrench, with a constant one or with the air's (:class:`AirWrench`: the disc
aerodynamics of :mod:`tosscatch.bodies.aero` as data) the whole integration is one compiled
call (:func:`rkmk4_flight`; the body's inertia, its rate and the disc's radius evaluated
before it at every stage's time); ``compiled=False`` and any other wrench run the same
steps in Python (Pinocchio's ``exp3`` and ``Jlog3``), the reference the tests compare with.
"""

from __future__ import annotations

import functools
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin
from numba import njit

from tosscatch._validate import Array, positive, scalar, vector
from tosscatch.bodies.aero import DiscAerodynamics, aero_wrench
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


@dataclass(frozen=True, eq=False)
class AirWrench:
    """The air's body wrench on a disc (:func:`~tosscatch.bodies.aero_wrench`'s eqs. (1)-(2))
    as data, so that :func:`simulate_flight` can integrate it in its compiled loop; called, it
    is :func:`~tosscatch.bodies.aero_wrench`'s callable.

    Attributes:
        aero: the aerodynamic model. shape: the disc's shape law (its ``radius(t)`` [m]).
    """

    aero: DiscAerodynamics
    shape: Any

    @functools.cached_property
    def _callable(self) -> Callable[[float, DoughState], Array]:
        return aero_wrench(self.aero, self.shape)  # built once, not at every stage

    def __call__(self, t: float, state: DoughState) -> Array:
        return self._callable(t, state)

    def parameters(self) -> Array:
        """``(rho, C_D0, C_D90, C_La, C_Ma, C_Mq, C_Nr, wind (3,))`` (10,), the kernel's."""
        a = self.aero
        return np.array(
            [a.air_density, a.c_d0, a.c_d90, a.c_l_alpha, a.c_m_alpha, a.c_m_q, a.c_n_r, *a.wind]
        )


def simulate_flight(
    body: InertialBody,
    state: DoughState,
    duration: float,
    dt: float,
    wrench: WrenchInput | Any | None = None,
    gravity: float = GRAVITY,
    *,
    compiled: bool = True,
) -> FlightTrajectory:
    """Integrate Satici eqs. (6)-(7) on SO(3) x R^3 with RKMK4 (see the module docstring).

    Args:
        body: a :class:`Dough` or any :class:`InertialBody` (general time-varying inertia).
        state: initial state (its ``t`` starts the clock).
        duration: simulated time [s], > 0.
        dt: requested step [s], > 0; the step used divides ``duration`` evenly.
        wrench: external body wrench [f; tau] (6,) [N, N m]: ``None`` (free flight), a
            constant (6,) array, an :class:`AirWrench`, or a callable
            ``wrench(t, state) -> (6,)``.
        gravity: gamma [m/s^2].
        compiled: integrate by :func:`rkmk4_flight` when ``wrench`` allows it (False: the
            Python reference).

    Returns:
        A :class:`FlightTrajectory`; ``status == "non_finite"`` if the state blew up.

    Raises:
        BodyError: bad ``body``, ``state``, ``duration``, ``dt``, ``wrench`` or ``gravity``.
    """
    # a Dough first: the runtime Protocol check walks the protocol's attributes each call
    if not isinstance(body, (Dough, InertialBody)):
        raise BodyError("body", "must have mass, inertia(t) and inertia_rate(t)")
    if not isinstance(state, DoughState):
        raise BodyError("state", f"must be a DoughState, got {type(state).__name__}")
    T = positive(duration, "duration", BodyError)
    h_req = positive(dt, "dt", BodyError)
    g = _gravity(gravity)
    m = positive(body.mass, "body.mass", BodyError)
    source = wrench if isinstance(wrench, AirWrench) else _wrench_source(wrench)

    n = max(1, math.ceil(T / h_req - 1e-9))
    h = T / n
    ts, Rs, xs, last = _integrate(body, m, state, n, h, source, g, compiled)
    status = "ok" if last == n else "non_finite"
    if last < n:
        logger.warning("flight simulation became non-finite at t = %.6g s", ts[last])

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


def flight_step_unchecked(
    dough: Dough, state: DoughState, h: float, wrench: AirWrench | None, gravity: float
) -> DoughState | None:
    """``simulate_flight(dough, state, h, h, wrench, gravity).final`` (one compiled RKMK4
    step of ``h`` [s]) without its input checks and trajectory arrays, for a loop that steps
    from one state many times (the pizza flight's true dough at each control tick); None when
    the step is not finite. The caller guarantees ``h > 0``, a finite ``gravity`` [m/s^2] and
    valid ``dough`` and ``state``."""
    source = np.zeros(6) if wrench is None else wrench
    _, Rs, xs, last = _integrate(dough, dough.mass, state, 1, h, source, gravity, True)
    if last < 1:
        return None
    v_world = np.einsum("nij,nj->ni", Rs[1:], xs[1:, 3:6])  # as simulate_flight's, one row
    return _state_unchecked(
        xs[1, :3].copy(), v_world[0], Rs[1].copy(), xs[1, 6:].copy(), state.t + h
    )


def _integrate(
    body: InertialBody, m: float, state: DoughState, n: int, h: float,
    source: AirWrench | WrenchInput | Array, g: float, compiled: bool,
) -> tuple[Array, Array, Array, int]:  # fmt: skip
    """``(t, R, x, last)``: ``n`` RKMK4 steps of ``h`` [s] from ``state``, the states
    ``x = [p (world); v_body; omega (body)]`` (n + 1, 9), ``last`` the steps that stayed
    finite."""
    ts: Array = state.t + h * np.arange(n + 1, dtype=np.float64)
    Rs = np.empty((n + 1, 3, 3))
    xs = np.empty((n + 1, 9))
    Rs[0] = state.R
    xs[0, :3] = state.p
    xs[0, 3:6] = state.R.T @ state.v
    xs[0, 6:] = state.omega
    if compiled and (isinstance(source, AirWrench) or not callable(source)):
        last = _integrate_compiled(body, m, source, g, ts, h, Rs, xs)
    else:
        last = _integrate_python(_flight_rates(body, m, source, g), ts, h, Rs, xs)
    return ts, Rs, xs, last


def _integrate_python(rates: _Rates, ts: Array, h: float, Rs: Array, xs: Array) -> int:
    """The reference RKMK4 steps into ``Rs``, ``xs`` from row 0; the steps that stayed finite."""
    n = len(ts) - 1
    # Overflow is detected below and reported as a status, not as numpy warnings.
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(n):
            R_new, x_new = _rkmk4_step(rates, float(ts[k]), Rs[k], xs[k], h)
            if not (np.all(np.isfinite(x_new)) and np.all(np.isfinite(R_new))):
                return k
            Rs[k + 1] = R_new
            xs[k + 1] = x_new
    return n


def _stage_inertias(body: InertialBody, times: list[float]) -> tuple[Array, Array]:
    """``I(t)`` and ``dI/dt(t)`` (N, 3, 3) at ``times``; a :class:`Dough`'s from its principal
    moments, unchecked unless one is not positive (then its checked ``inertia`` raises)."""
    if isinstance(body, Dough):
        ac = [body.principal_inertia_unchecked(t) for t in times]
        if all(a > 0.0 and c > 0.0 and math.isfinite(a) and math.isfinite(c) for a, c in ac):
            # (I_xx, I_zz, dI_xx/dt, dI_zz/dt) per time, on the diagonals of both
            pairs = zip(ac, times, strict=True)
            values = np.array([(*m, *body._principal_rate(t)) for m, t in pairs])
            out = np.zeros((2, len(times), 3, 3))
            out[:, :, 0, 0] = out[:, :, 1, 1] = values[:, 0::2].T
            out[:, :, 2, 2] = values[:, 1::2].T
            return out[0], out[1]
    inertia = np.array([body.inertia(t) for t in times], dtype=np.float64)
    return inertia, np.array([body.inertia_rate(t) for t in times], dtype=np.float64)


def _integrate_compiled(
    body: InertialBody, m: float, source: AirWrench | Array, g: float, ts: Array, h: float,
    Rs: Array, xs: Array,
) -> int:  # fmt: skip
    """:func:`_integrate_python` by :func:`rkmk4_flight`, the time-dependent inputs at each
    step's three stage times (the reference's floats: ``t``, ``t + h/2``, ``t + h``)."""
    n = len(ts) - 1
    times = [(t, t + 0.5 * h, t + h) for t in ts[:-1].tolist()]
    flat = [time for step in times for time in step]
    inertia, rate = _stage_inertias(body, flat)
    air = isinstance(source, AirWrench)
    if isinstance(source, AirWrench):
        radius = np.array([float(source.shape.radius(time)) for time in flat])
        params, F = source.parameters(), np.zeros(6)
    else:
        radius, params, F = np.zeros(3 * n), np.zeros(10), np.asarray(source, dtype=np.float64)
    I_stages, rate_stages = inertia.reshape(n, 3, 3, 3), rate.reshape(n, 3, 3, 3)
    done = rkmk4_flight(
        I_stages, rate_stages, radius.reshape(n, 3), params, air, F, m, g, h, Rs, xs
    )
    return int(done)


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


# -- the compiled RKMK4 ------------------------------------------------------------------

_PREC3 = float(np.finfo(float).eps) ** 0.25  # Pinocchio's TaylorSeriesExpansion precision<3>
_EPS2 = float(np.finfo(float).eps) ** 2


@njit(cache=True)
def _exp3(v: Array, out: Array) -> None:
    """``out = exp(v^)`` (3, 3): Pinocchio's ``exp3`` (Taylor series below ``eps^(1/4)``)."""
    t2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + _EPS2
    t = math.sqrt(t2)
    if t > _PREC3:
        a_xx, a_x, ct = (1.0 - math.cos(t)) / t2, math.sin(t) / t, math.cos(t)
    else:
        a_xx, a_x, ct = 0.5 - t2 / 24.0, 1.0 - t2 / 6.0, 1.0 - t2 / 2.0
    for a in range(3):
        for b in range(3):
            out[a, b] = a_xx * v[a] * v[b]
        out[a, a] += ct
    out[0, 1] -= a_x * v[2]
    out[1, 0] += a_x * v[2]
    out[0, 2] += a_x * v[1]
    out[2, 0] -= a_x * v[1]
    out[1, 2] -= a_x * v[0]
    out[2, 1] += a_x * v[0]


@njit(cache=True)
def _matmul3(A: Array, B: Array, out: Array) -> None:
    for a in range(3):
        for b in range(3):
            out[a, b] = A[a, 0] * B[0, b] + A[a, 1] * B[1, b] + A[a, 2] * B[2, b]


@njit(cache=True)
def _rot_rate_into(theta: Array, x: Array, K: Array, i: int) -> None:
    """``K[i] = J_r(theta)^-1 w`` (:func:`_rot_rate`), ``w = x[6:9]``: Pinocchio's ``Jlog3``
    at the angle ``|theta|`` (the reference takes the log of ``exp(theta)``, equal to
    rounding)."""
    th = math.sqrt(theta[0] * theta[0] + theta[1] * theta[1] + theta[2] * theta[2])
    if th < _PREC3:
        alpha, diag = 1.0 / 12.0 + th * th / 720.0, 0.5 * (2.0 - th * th / 6.0)
    else:
        st, ct = math.sin(th), math.cos(th)
        st_1mct = st / (1.0 - ct)
        alpha, diag = 1.0 / (th * th) - st_1mct / (2.0 * th), 0.5 * (th * st_1mct)
    w0, w1, w2 = x[6], x[7], x[8]
    tw = alpha * (theta[0] * w0 + theta[1] * w1 + theta[2] * w2)
    K[i, 0] = tw * theta[0] + diag * w0 + 0.5 * (theta[1] * w2 - theta[2] * w1)
    K[i, 1] = tw * theta[1] + diag * w1 + 0.5 * (theta[2] * w0 - theta[0] * w2)
    K[i, 2] = tw * theta[2] + diag * w2 + 0.5 * (theta[0] * w1 - theta[1] * w0)


@njit(cache=True)
def _air_into(air: Array, radius: float, R: Array, x: Array, F: Array) -> None:
    """``F`` (6,): the body wrench ``[R^T F; R^T M]`` of :func:`~tosscatch.bodies.aero_wrench`
    (its eqs. (1)-(2)) at ``x = [p; v_body; omega]``, ``air`` :meth:`AirWrench.parameters`."""
    rho, cd0, cd90, cla, cma, cmq, cnr = air[0], air[1], air[2], air[3], air[4], air[5], air[6]
    u, w, n = np.empty(3), np.empty(3), np.empty(3)
    for a in range(3):
        u[a] = R[a, 0] * x[3] + R[a, 1] * x[4] + R[a, 2] * x[5] - air[7 + a]
        w[a] = R[a, 0] * x[6] + R[a, 1] * x[7] + R[a, 2] * x[8]
        n[a] = R[a, 2]
    V = math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    s = n[0] * u[0] + n[1] * u[1] + n[2] * u[2]
    f = np.zeros(3)
    if V >= 1e-12:  # F = O(V^2): zero at rest in the air (aero.force_unchecked)
        h = -0.5 * (rho * math.pi * radius * radius)
        cu = (cd0 * V + (cd90 - cd0 - cla) * s * s / V) * h
        cn = cla * V * s * h
        for a in range(3):
            f[a] = cu * u[a] + cn * n[a]
    d = 2.0 * radius
    k = 0.5 * rho * math.pi * radius * radius * d
    pitch = k * cma * s  # times n x u
    nw = n[0] * w[0] + n[1] * w[1] + n[2] * w[2]
    damp = k * 0.5 * d * V
    tq, tr = damp * cmq, damp * cnr * nw  # times w - (n . w) n, and times n
    M = np.empty(3)
    M[0] = pitch * (n[1] * u[2] - n[2] * u[1]) + tq * (w[0] - nw * n[0]) + tr * n[0]
    M[1] = pitch * (n[2] * u[0] - n[0] * u[2]) + tq * (w[1] - nw * n[1]) + tr * n[1]
    M[2] = pitch * (n[0] * u[1] - n[1] * u[0]) + tq * (w[2] - nw * n[2]) + tr * n[2]
    for a in range(3):
        F[a] = R[0, a] * f[0] + R[1, a] * f[1] + R[2, a] * f[2]
        F[3 + a] = R[0, a] * M[0] + R[1, a] * M[1] + R[2, a] * M[2]


@njit(cache=True)
def _flight_rates_into(
    R: Array, x: Array, I: Array, I_dot: Array, F: Array, m: float, g: float, out: Array
) -> None:
    """``out = x'`` (9,) of :func:`_flight_rates` (Satici eqs. (6)-(7)) with the body
    wrench ``F`` (6,): ``w' = I^-1 (tau - w x I w) + (w^ S + S^T w^)^v - tr(S) w``,
    ``S = I^-1 dI/dt``, ``I^-1`` by the adjugate (as ``lie.fast.inv3``)."""
    w0, w1, w2 = x[6], x[7], x[8]
    for a in range(3):
        out[a] = R[a, 0] * x[3] + R[a, 1] * x[4] + R[a, 2] * x[5]
    out[3] = F[0] / m - (w1 * x[5] - w2 * x[4]) - g * R[2, 0]  # Satici eq. (7)
    out[4] = F[1] / m - (w2 * x[3] - w0 * x[5]) - g * R[2, 1]
    out[5] = F[2] / m - (w0 * x[4] - w1 * x[3]) - g * R[2, 2]
    a, b, c = I[0, 0], I[0, 1], I[0, 2]
    d, e, f = I[1, 0], I[1, 1], I[1, 2]
    p, q, r = I[2, 0], I[2, 1], I[2, 2]
    A, B, C = e * r - f * q, f * p - d * r, d * q - e * p
    k = 1.0 / (a * A + b * B + c * C)
    Iinv = np.empty((3, 3))
    Iinv[0, 0], Iinv[0, 1], Iinv[0, 2] = A * k, (c * q - b * r) * k, (b * f - c * e) * k
    Iinv[1, 0], Iinv[1, 1], Iinv[1, 2] = B * k, (a * r - c * p) * k, (c * d - a * f) * k
    Iinv[2, 0], Iinv[2, 1], Iinv[2, 2] = C * k, (b * p - a * q) * k, (a * e - b * d) * k
    S = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            S[i, j] = Iinv[i, 0] * I_dot[0, j] + Iinv[i, 1] * I_dot[1, j] + Iinv[i, 2] * I_dot[2, j]
    # (W S + S^T W)^vee, W = w^: entries (2, 1), (0, 2), (1, 0) (W's zero diagonal dropped)
    m21 = -w1 * S[0, 1] + w0 * S[1, 1] - S[0, 2] * w2 + S[2, 2] * w0
    m02 = -w2 * S[1, 2] + w1 * S[2, 2] + S[0, 0] * w1 - S[1, 0] * w0
    m10 = w2 * S[0, 0] - w0 * S[2, 0] + S[1, 1] * w2 - S[2, 1] * w1
    Iw0 = I[0, 0] * w0 + I[0, 1] * w1 + I[0, 2] * w2
    Iw1 = I[1, 0] * w0 + I[1, 1] * w1 + I[1, 2] * w2
    Iw2 = I[2, 0] * w0 + I[2, 1] * w1 + I[2, 2] * w2
    t0 = F[3] - (w1 * Iw2 - w2 * Iw1)
    t1 = F[4] - (w2 * Iw0 - w0 * Iw2)
    t2 = F[5] - (w0 * Iw1 - w1 * Iw0)
    tr = S[0, 0] + S[1, 1] + S[2, 2]
    # Satici eq. (6)
    out[6] = Iinv[0, 0] * t0 + Iinv[0, 1] * t1 + Iinv[0, 2] * t2 + m21 - tr * w0
    out[7] = Iinv[1, 0] * t0 + Iinv[1, 1] * t1 + Iinv[1, 2] * t2 + m02 - tr * w1
    out[8] = Iinv[2, 0] * t0 + Iinv[2, 1] * t1 + Iinv[2, 2] * t2 + m10 - tr * w2


@njit(cache=True)
def rkmk4_flight(
    inertia: Array, inertia_rate: Array, radius: Array, air: Array, in_air: bool,
    F_const: Array, m: float, g: float, h: float, Rs: Array, xs: Array,
) -> int:  # fmt: skip
    """The RKMK4 steps of :func:`_rkmk4_step` from ``Rs[0]``, ``xs[0]`` into ``Rs``
    (n + 1, 3, 3) and ``xs`` (n + 1, 9), with the body's inertia and its rate
    (n, 3 stage times, 3, 3) and the disc's radius (n, 3) at ``t``, ``t + h/2``, ``t + h`` of
    each step, the air's wrench (``in_air``; ``air`` :meth:`AirWrench.parameters`) or the
    constant body wrench ``F_const`` (6,); returns the steps that stayed finite."""
    n = inertia.shape[0]
    d = np.empty((4, 9))  # the stages' rates
    K = np.empty((4, 3))  # the stages' rotation rates
    xk, th, Rk, E, F = np.empty(9), np.empty(3), np.empty((3, 3)), np.empty((3, 3)), np.empty(6)
    for a in range(6):
        F[a] = F_const[a]
    for k in range(n):
        R, x = Rs[k], xs[k]
        for i in range(4):
            row = (i + 1) // 2  # the stage's time: t, t + h/2 (twice), t + h
            c = h if i == 3 else 0.5 * h
            for a in range(9):
                xk[a] = x[a] if i == 0 else x[a] + c * d[i - 1, a]
            if i == 0:
                for a in range(3):
                    K[0, a] = x[6 + a]
                    for b in range(3):
                        Rk[a, b] = R[a, b]
            else:
                for a in range(3):
                    th[a] = c * K[i - 1, a]
                _exp3(th, E)
                _matmul3(R, E, Rk)
                _rot_rate_into(th, xk, K, i)
            if in_air:
                _air_into(air, radius[k, row], Rk, xk, F)
            _flight_rates_into(Rk, xk, inertia[k, row], inertia_rate[k, row], F, m, g, d[i])
        finite = True
        for a in range(9):
            xs[k + 1, a] = x[a] + (h / 6.0) * (d[0, a] + 2.0 * d[1, a] + 2.0 * d[2, a] + d[3, a])
            finite = finite and math.isfinite(xs[k + 1, a])
        for a in range(3):
            th[a] = (h / 6.0) * (K[0, a] + 2.0 * K[1, a] + 2.0 * K[2, a] + K[3, a])
        _exp3(th, E)
        _matmul3(R, E, Rs[k + 1])
        for a in range(3):
            for b in range(3):
                finite = finite and math.isfinite(Rs[k + 1, a, b])
        if not finite:
            return k
    return n
