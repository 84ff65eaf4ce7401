"""Dynamical-system task planner on a ballistic path (Schill and Buss, Sec. IV-A).

The task is the end-effector position ``x = [x1, x2]`` in a vertical plane (``x1``
horizontal, ``x2`` vertical, gravity along ``-x2``). A part flies on a ballistic path that
starts at ``x0`` with speed ``v0`` and heading ``alpha0`` (angle of the velocity above the
horizontal). The planner moves the end-effector *along that path* with a speed whose rate of
change can be modified in real time by the relative acceleration ``gamma_rel``.

Derivation (checked numerically in ``tests/redundancy/test_ballistic_path.py``):

- Schill eqs. (11)-(12): with ``u = v0 cos(alpha0)`` the horizontal part velocity is
  constant, so the part's vertical velocity as a function of the horizontal position is
  ``w(x1) = v0 sin(alpha0) - g (x1 - x1(0)) / u``. Schill eq. (13): the heading of the path at
  ``x1`` is ``alpha(x1) = atan(w(x1) / u)`` (``u > 0`` is required: the part moves in ``+x1``).
- Schill eq. (14): with the state ``xi = [xi_1, x1, x2]`` and the paper's sign convention
  ``xi_1 = -v`` (``xi_0 = [-v0, x1(0), x2(0)]``),

      d xi_1 / dt = g sin(alpha(x1)) + gamma_rel,
      d x1 / dt   = -xi_1 cos(alpha(x1)),
      d x2 / dt   = -xi_1 sin(alpha(x1)).

  So the speed obeys ``dv/dt = -g sin(alpha) - gamma_rel``: the tangential component of
  gravity minus ``gamma_rel``. The velocity is tangent to the path by construction
  (``dx2/dx1 = tan(alpha(x1))`` is the path slope), and ``gamma_rel`` is the acceleration of
  the part relative to the end-effector along the path (``gamma_rel > 0`` decelerates the
  end-effector). With ``gamma_rel = 0`` the planner reproduces the free-flight part exactly.
- End-effector acceleration: ``xddot = dv/dt * e_t + v * dalpha/dt * e_n`` with
  ``e_t = [cos a, sin a]``, ``e_n = [-sin a, cos a]``, ``dalpha/dt = dalpha/dx1 * dx1/dt`` and
  ``dalpha/dx1 = -g cos(alpha)^2 / u^2``.

The planner is integrated with the classical fixed-step Runge-Kutta method (RK4), as in the
paper's real-time setting (1 ms steps).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import PlanningError

__all__ = [
    "BallisticPath",
    "BallisticPathPlan",
    "ballistic_ds_rhs",
    "ballistic_path_step",
    "plan_ballistic_path",
    "planner_kinematics",
]

GammaInput = float | Callable[[float], float]
"""Relative acceleration input: a constant [m/s^2] or a function of time ``t`` [s]."""


@dataclass(frozen=True)
class BallisticPath:
    """A ballistic part path in the vertical plane.

    Attributes:
        x0: start position ``[x1, x2]`` [m] (horizontal, vertical).
        v0: initial part speed [m/s] (> 0).
        heading: initial heading ``alpha0`` [rad], in ``(-pi/2, pi/2)`` (negative: falling).
        g: gravitational acceleration [m/s^2] (> 0), acting along ``-x2``.
    """

    x0: tuple[float, float]
    v0: float
    heading: float
    g: float = 9.81

    def __post_init__(self) -> None:
        x0 = v.vector(self.x0, 2, "x0", PlanningError)
        object.__setattr__(self, "x0", (float(x0[0]), float(x0[1])))
        object.__setattr__(self, "v0", v.positive(self.v0, "v0", PlanningError))
        heading = v.scalar(self.heading, "heading", PlanningError)
        if not -math.pi / 2 < heading < math.pi / 2:
            raise PlanningError(
                "heading", f"must be in (-pi/2, pi/2) rad (part moving in +x1), got {heading}"
            )
        object.__setattr__(self, "heading", heading)
        object.__setattr__(self, "g", v.positive(self.g, "g", PlanningError))

    @property
    def horizontal_speed(self) -> float:
        """Constant horizontal part velocity ``u = v0 cos(alpha0)`` [m/s] (Schill eq. (11))."""
        return self.v0 * math.cos(self.heading)

    @property
    def initial_vertical_speed(self) -> float:
        """Initial vertical part velocity ``v0 sin(alpha0)`` [m/s]."""
        return self.v0 * math.sin(self.heading)

    def heading_at(self, x1: Array | float) -> Array:
        """Path heading ``alpha(x1)`` [rad] (Schill eqs. (12)-(13)); ``x1`` [m], any shape."""
        return _heading(
            np.asarray(x1, dtype=float),
            self.x0[0],
            self.horizontal_speed,
            self.initial_vertical_speed,
            self.g,
        )

    def height_at(self, x1: Array | float) -> Array:
        """Path height ``x2(x1)`` [m]: the parabola through ``x0`` with slope ``tan(alpha0)``."""
        dx = np.asarray(x1, dtype=float) - self.x0[0]
        u = self.horizontal_speed
        return np.asarray(
            self.x0[1] + math.tan(self.heading) * dx - 0.5 * self.g * dx**2 / u**2, dtype=float
        )

    def part_position(self, t: Array | float) -> Array:
        """Free-flight part position at time ``t`` [s] since ``x0``; shape ``t.shape + (2,)``."""
        t = np.asarray(t, dtype=float)
        x1 = self.x0[0] + self.horizontal_speed * t
        x2 = self.x0[1] + self.initial_vertical_speed * t - 0.5 * self.g * t**2
        return np.stack([x1, x2], axis=-1)

    def initial_state(self) -> Array:
        """``xi_0 = [-v0, x1(0), x2(0)]`` (Schill eq. (14), sign convention ``xi_1 = -v``)."""
        return np.array([-self.v0, self.x0[0], self.x0[1]])


@dataclass(frozen=True)
class BallisticPathPlan:
    """Samples of the planned end-effector motion on the ballistic path.

    Attributes:
        path: the path that was followed.
        t: sample times [s], shape (N,), uniform step ``dt``.
        xi: planner state ``[-v, x1, x2]`` (Schill eq. (14)), shape (N, 3) [m/s, m, m].
        x: end-effector position [m], shape (N, 2).
        xdot: end-effector velocity [m/s], shape (N, 2).
        xddot: end-effector acceleration [m/s^2], shape (N, 2).
        gamma_rel: relative acceleration input at the samples [m/s^2], shape (N,).
        path_error_max: largest distance of ``x2`` from the exact path height ``x2(x1)``
            over the samples [m] (a measure of the RK4 error).
    """

    path: BallisticPath
    t: Array
    xi: Array
    x: Array
    xdot: Array
    xddot: Array
    gamma_rel: Array
    path_error_max: float

    @property
    def dt(self) -> float:
        """Sample step [s]."""
        return float(self.t[1] - self.t[0])


def _heading(
    x1: Array, x1_0: Array | float, u: Array | float, w0: Array | float, g: float
) -> Array:
    # Schill eqs. (12)-(13): alpha = atan(w(x1) / u) with u > 0.
    return np.arctan((w0 - g * (x1 - x1_0) / u) / u)


def ballistic_ds_rhs(
    xi: Array,
    gamma_rel: Array | float,
    x1_0: Array | float,
    u: Array | float,
    w0: Array | float,
    g: float,
) -> Array:
    """Right-hand side of the planner, Schill eq. (14), vectorised over leading axes.

    Args:
        xi: states ``[-v, x1, x2]``, shape (..., 3).
        gamma_rel: relative acceleration [m/s^2], broadcastable to ``xi.shape[:-1]``.
        x1_0: horizontal start position of each path [m], broadcastable likewise.
        u: horizontal part speed ``v0 cos(alpha0)`` of each path [m/s] (> 0).
        w0: initial vertical part speed ``v0 sin(alpha0)`` of each path [m/s].
        g: gravitational acceleration [m/s^2].

    Returns:
        ``d xi / dt``, shape (..., 3). No validation (hot loop).
    """
    alpha = _heading(xi[..., 1], x1_0, u, w0, g)
    s, c = np.sin(alpha), np.cos(alpha)
    out = np.empty_like(xi)
    out[..., 0] = g * s + gamma_rel  # Schill eq. (14), first row (sign: xi_1 = -v)
    out[..., 1] = -xi[..., 0] * c
    out[..., 2] = -xi[..., 0] * s
    return out


def _gamma_function(gamma_rel: GammaInput) -> Callable[[float], float]:
    if callable(gamma_rel):
        return gamma_rel
    value = v.scalar(gamma_rel, "gamma_rel", PlanningError)
    return lambda _t: value


def ballistic_path_step(
    path: BallisticPath, xi: Array, gamma_rel: float, dt: float, gamma_next: float | None = None
) -> Array:
    """One RK4 step of Schill eq. (14) for real-time use.

    Args:
        path: the ballistic path.
        xi: current state ``[-v, x1, x2]``, shape (3,).
        gamma_rel: input at the start of the step [m/s^2].
        dt: step [s] (> 0).
        gamma_next: input at the end of the step [m/s^2] (default: ``gamma_rel``); the
            midpoint uses the mean of the two.

    Returns:
        The state after ``dt``, shape (3,).
    """
    xi = v.vector(xi, 3, "xi", PlanningError)
    dt = v.positive(dt, "dt", PlanningError)
    g0 = v.scalar(gamma_rel, "gamma_rel", PlanningError)
    g1 = g0 if gamma_next is None else v.scalar(gamma_next, "gamma_next", PlanningError)
    return _rk4_step(path, xi, g0, 0.5 * (g0 + g1), g1, dt)


def _rk4_step(path: BallisticPath, xi: Array, g0: float, gm: float, g1: float, dt: float) -> Array:
    args = (path.x0[0], path.horizontal_speed, path.initial_vertical_speed, path.g)
    k1 = ballistic_ds_rhs(xi, g0, *args)
    k2 = ballistic_ds_rhs(xi + 0.5 * dt * k1, gm, *args)
    k3 = ballistic_ds_rhs(xi + 0.5 * dt * k2, gm, *args)
    k4 = ballistic_ds_rhs(xi + dt * k3, g1, *args)
    return xi + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def plan_ballistic_path(
    path: BallisticPath, t_f: float, dt: float = 1e-3, gamma_rel: GammaInput = 0.0
) -> BallisticPathPlan:
    """Integrate Schill eq. (14) with fixed-step RK4 from ``t = 0`` to ``t_f``.

    Args:
        path: the ballistic path (start point, speed and heading).
        t_f: duration [s] (> 0); rounded to a whole number of steps.
        dt: RK4 step [s] (> 0, at most ``t_f``).
        gamma_rel: relative acceleration input [m/s^2], constant or a function of ``t``.

    Returns:
        The sampled plan (positions, velocities and accelerations from the planner state).

    Raises:
        PlanningError: non-positive ``t_f`` or ``dt``, ``dt > t_f``, non-finite input.
    """
    t_f = v.positive(t_f, "t_f", PlanningError)
    dt = v.positive(dt, "dt", PlanningError)
    if dt > t_f:
        raise PlanningError("dt", f"must be <= t_f = {t_f} s, got {dt}")
    gamma = _gamma_function(gamma_rel)
    n_steps = round(t_f / dt)
    t = np.asarray(dt * np.arange(n_steps + 1), dtype=np.float64)
    xi = np.empty((n_steps + 1, 3))
    xi[0] = path.initial_state()
    gammas = np.array([float(gamma(float(tk))) for tk in t])
    if not np.all(np.isfinite(gammas)):
        raise PlanningError("gamma_rel", "must be finite at every sample")
    for k in range(n_steps):
        gm = float(gamma(float(t[k] + 0.5 * dt)))
        xi[k + 1] = _rk4_step(path, xi[k], gammas[k], gm, gammas[k + 1], dt)
    x, xdot, xddot = planner_kinematics(path, xi, gammas)
    path_error = float(np.max(np.abs(xi[:, 2] - path.height_at(xi[:, 1]))))
    return BallisticPathPlan(path, t, xi, x, xdot, xddot, gammas, path_error)


def planner_kinematics(
    path: BallisticPath, xi: Array, gamma_rel: Array
) -> tuple[Array, Array, Array]:
    """End-effector position, velocity and acceleration from planner states.

    Args:
        path: the ballistic path.
        xi: states ``[-v, x1, x2]``, shape (N, 3).
        gamma_rel: input at the states [m/s^2], shape (N,).

    Returns:
        ``x`` (N, 2) [m], ``xdot`` (N, 2) [m/s], ``xddot`` (N, 2) [m/s^2].
    """
    speed = -xi[:, 0]
    alpha = path.heading_at(xi[:, 1])
    e_t = np.stack([np.cos(alpha), np.sin(alpha)], axis=-1)
    e_n = np.stack([-np.sin(alpha), np.cos(alpha)], axis=-1)
    vdot = -path.g * np.sin(alpha) - gamma_rel
    # dalpha/dt = dalpha/dx1 * dx1/dt, dalpha/dx1 = -g cos^2(alpha) / u^2.
    alpha_dot = -path.g * np.cos(alpha) ** 2 / path.horizontal_speed**2 * speed * np.cos(alpha)
    xdot = speed[:, None] * e_t
    xddot = vdot[:, None] * e_t + (speed * alpha_dot)[:, None] * e_n
    return xi[:, 1:].copy(), xdot, xddot
