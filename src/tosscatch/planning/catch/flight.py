"""Inputs of the catch planner: the dough's flight prediction, the tool state, the workspace.

The planner never simulates (physics is injected: a prediction, not a simulator): it takes a
:class:`FlightPrediction`, a closed form of the dough's free flight on the plan's clock
(``t = 0`` is the moment the plan is made).

- Centre of mass (Satici Sec. V-B): ``p_d(t) = p0 + v0 t - gamma t^2 e3 / 2``.
- Orientation: an axisymmetric rigid body ``I = diag(a, a, c)`` without torque. The spatial
  momentum ``pi = R0 diag(a, a, c) omega0`` is conserved and (see
  :mod:`tosscatch.bodies.flight` for the derivation)
  ``R(t) = exp(t pi^ / a) R0 exp((1/c - 1/a) t L3 e3^)`` with ``L3 = c omega0_z``. The body
  z-axis, the dough's normal, therefore precesses about ``pi`` at the rate ``|pi| / a``:
  ``n(t) = R(t) e3 = exp(t pi^ / a) n0`` and ``n'(t) = (pi / a) x n(t)``. The catch planner
  only needs ``n``, ``n'`` (translation) and ``n(t_f)`` (rotation), which are a few flops.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from tosscatch._validate import Array, nonnegative, positive, rotation, scalar, vector
from tosscatch.errors import PlanningError
from tosscatch.planning.catch._kernels.translation import catch_target as _catch_target

__all__ = ["CatchTarget", "FlightPrediction", "ToolState", "Workspace"]

_E3 = np.array([0.0, 0.0, 1.0])
_new_tuple = tuple.__new__


def _frozen_array(x: Array) -> Array:
    x.flags.writeable = False
    return x


def _nearest_rotation(R: Array) -> Array:
    """The rotation nearest to R in the Frobenius norm (``U V^T`` of its SVD).

    Validation accepts rotations orthonormal to 1e-6 (measured or composed matrices); the
    plan's boundary conditions are verified to 1e-9, so an accepted input is projected onto
    SO(3) here, once, instead of each residual inheriting its defect.
    """
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt


class CatchTarget(NamedTuple):
    """Constants of the catch point ``g(t) = p_d(t) - l_h n(t)`` for the compiled planner.

    ``g(t) = p0 + v0 t - gravity t^2 e3 / 2 - n_par - n_perp cos(rate t) - n_cross sin(rate t)``
    (Rodrigues about the precession axis; the ``n_*`` already carry the factor ``l_h``).
    Float tuples: the translation's hot path reads them as plain floats.

    Attributes:
        p0: dough centre of mass at t = 0 (3,) [m], world.
        v0: its velocity (3,) [m/s], world.
        gravity: gamma [m/s^2].
        n_par, n_perp, n_cross: ``l_h`` times the parts of ``n(0)`` along the precession
            axis, normal to it, and the axis cross ``n(0)`` (3,) [m].
        rate: the precession rate ``|pi| / a`` [rad/s].
    """

    p0: tuple[float, float, float]
    v0: tuple[float, float, float]
    gravity: float
    n_par: tuple[float, float, float]
    n_perp: tuple[float, float, float]
    n_cross: tuple[float, float, float]
    rate: float


@dataclass(frozen=True)
class FlightPrediction:
    """Closed-form free flight of a rigid axisymmetric dough, on the plan's clock.

    Attributes:
        p0: centre of mass at t = 0 (3,) [m], world.
        v0: centre-of-mass velocity at t = 0 (3,) [m/s], world.
        R0: rotation body-to-world at t = 0 (3, 3).
        omega0: body angular velocity at t = 0 (3,) [rad/s].
        gravity: gamma [m/s^2] >= 0; gravity is ``-gamma e3`` in the world frame.
        inertia_xy: principal moment about the body x and y axes, ``a`` [kg m^2] > 0.
        inertia_z: principal moment about the body z axis (the normal), ``c`` [kg m^2] > 0.

    Raises:
        PlanningError: a field of the wrong shape, non-finite, ``R0`` not a rotation,
            negative gravity or non-positive inertia.
    """

    p0: Array
    v0: Array
    R0: Array
    omega0: Array
    gravity: float = 9.81
    inertia_xy: float = 1.0
    inertia_z: float = 2.0

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "p0", _frozen_array(vector(self.p0, 3, "dough.p", PlanningError)))
        set_(self, "v0", _frozen_array(vector(self.v0, 3, "dough.v", PlanningError)))
        set_(
            self,
            "R0",
            _frozen_array(_nearest_rotation(rotation(self.R0, "dough.R", PlanningError))),
        )
        set_(self, "omega0", _frozen_array(vector(self.omega0, 3, "dough.omega", PlanningError)))
        set_(self, "gravity", nonnegative(self.gravity, "gravity", PlanningError))
        set_(self, "inertia_xy", positive(self.inertia_xy, "inertia_xy", PlanningError))
        set_(self, "inertia_z", positive(self.inertia_z, "inertia_z", PlanningError))

    @classmethod
    def from_state(cls, state: Any, inertia_body: Any, gravity: float = 9.81) -> FlightPrediction:
        """The prediction through a dough state with its inertia frozen at ``inertia_body``.

        The closed form needs a constant, axisymmetric inertia; a dough whose shape changes
        gets the osculating prediction this way (its inertia at one instant, e.g. the catch
        time). The plan's ``t = 0`` is the state's time.

        Args:
            state: anything with ``p``, ``v`` (3,) [m, m/s] world, ``R`` (3, 3) body-to-world
                and ``omega`` (3,) [rad/s] body (a ``tosscatch.bodies.DoughState``, an
                estimator's prediction).
            inertia_body: the body inertia (3, 3) [kg m^2] about the centre of mass, diagonal
                with ``I_xx = I_yy`` (the body z-axis is the normal).
            gravity: gamma [m/s^2] >= 0.

        Raises:
            PlanningError: ``inertia_body`` not a (3, 3) diagonal axisymmetric matrix with
                positive entries, or a bad state field (named ``dough.<field>``).
        """
        inertia = np.asarray(inertia_body, dtype=float)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise PlanningError(
                "inertia_body", f"must be a finite (3, 3) matrix, got {inertia.shape}"
            )
        a, c = float(inertia[0, 0]), float(inertia[2, 2])
        off = float(np.max(np.abs(inertia - np.diag(np.diag(inertia)))))
        if off > 1e-12 * max(a, c) or abs(float(inertia[1, 1]) - a) > 1e-12 * a:
            raise PlanningError(
                "inertia_body", "must be diagonal and axisymmetric about the body z-axis"
            )
        return cls(state.p, state.v, state.R, state.omega, gravity, a, c)

    @classmethod
    def from_dough(cls, dough: Any, state: Any, gravity: float = 9.81) -> FlightPrediction:
        """The prediction of a :class:`tosscatch.bodies.Dough` of constant shape.

        Args:
            dough: a ``tosscatch.bodies.Dough`` (its inertia at ``state.t`` is used).
            state: a ``tosscatch.bodies.DoughState``; the plan's ``t = 0`` is ``state.t``.
            gravity: gamma [m/s^2].

        Raises:
            PlanningError: the dough's shape is not constant (for a dough whose shape changes,
                freeze its inertia with :meth:`from_state`), or the inertia is not
                axisymmetric.
        """
        if not getattr(dough, "is_rigid", False):
            raise PlanningError(
                "dough",
                "the catch planner needs a dough of constant shape (a rigid disc); freeze "
                "the inertia of a changing one with FlightPrediction.from_state",
            )
        return cls.from_state(state, dough.inertia(state.t), gravity)

    def rebased(self, t: float) -> FlightPrediction:
        """The same flight with its ``t = 0`` moved to ``t`` [s] (any sign).

        Every field is this flight's value at ``t``, so ``rebased(t).p(s) == p(t + s)``
        and likewise for ``v``, ``R`` and ``omega`` (both are the same closed form).

        Use: the osculating flight of a prediction that includes forces the closed form
        leaves out (air). Given the state ``x_c`` predicted for the catch time ``T`` (plan
        clock), ``FlightPrediction(x_c, ...).rebased(-T)`` is the ballistic, torque-free
        flight through ``x_c`` at ``T``: the catch point and its velocity, the normal and its
        rate at ``T`` are those of the full prediction; at ``T + dt`` the position differs
        by ``|a - a_ballistic| dt^2 / 2`` (0.2 mm for 1 m/s^2 and dt = 20 ms). Replanning
        at every frame with ``T`` the current plan's catch time keeps ``dt`` small.

        Raises:
            PlanningError: a non-finite ``t``.
        """
        tt = scalar(t, "t", PlanningError)
        return FlightPrediction(
            self.p(tt),
            self.v(tt),
            self.R(tt),
            self.omega(tt),
            self.gravity,
            self.inertia_xy,
            self.inertia_z,
        )

    # -- derived constants -------------------------------------------------------------

    @property
    def momentum(self) -> Array:
        """Spatial angular momentum pi (3,) [kg m^2/s] (conserved)."""
        w = self.omega0
        L = np.array([self.inertia_xy * w[0], self.inertia_xy * w[1], self.inertia_z * w[2]])
        return self.R0 @ L

    @functools.cached_property
    def precession(self) -> Array:
        """Precession velocity of the normal, ``pi / a`` (3,) [rad/s], world (computed once:
        every evaluation of the normal needs it)."""
        return _frozen_array(self.momentum / self.inertia_xy)

    @functools.cached_property
    def _normal0(self) -> Array:
        return _frozen_array(self.R0 @ _E3)

    # -- evaluation --------------------------------------------------------------------

    def p(self, t: float) -> Array:
        """Centre of mass p_d(t) (3,) [m], world."""
        out = self.p0 + t * self.v0
        out[2] -= 0.5 * self.gravity * t * t  # Satici Sec. V-B
        return out

    def v(self, t: float) -> Array:
        """Velocity p_d'(t) (3,) [m/s], world."""
        out = self.v0.copy()
        out[2] -= self.gravity * t
        return out

    def R(self, t: float) -> Array:
        """Rotation body-to-world R_d(t) (3, 3)."""
        a, c = self.inertia_xy, self.inertia_z
        L3 = c * float(self.omega0[2])
        beta = (1.0 / c - 1.0 / a) * t * L3
        cb, sb = math.cos(beta), math.sin(beta)
        Rz = np.array([[cb, -sb, 0.0], [sb, cb, 0.0], [0.0, 0.0, 1.0]])
        # pin.exp3: unchecked C++ exponential (hot path of sampling).
        return np.asarray(pin.exp3(t * self.precession) @ self.R0 @ Rz)

    def omega(self, t: float) -> Array:
        """Body angular velocity omega_d(t) (3,) [rad/s]."""
        a, c = self.inertia_xy, self.inertia_z
        w = self.omega0
        beta = (1.0 / c - 1.0 / a) * t * c * float(w[2])
        cb, sb = math.cos(beta), math.sin(beta)
        # body momentum turns by -beta about body z; omega = I^-1 L
        return np.array([cb * w[0] + sb * w[1], cb * w[1] - sb * w[0], w[2]])

    def omega_rate(self, t: float) -> Array:
        """Body angular acceleration omega_d'(t) (3,) [rad/s^2]: Euler's torque-free
        ``I^-1 (I w x w)``, for the axisymmetric inertia ``(1 - c / a) w_z [w_y, -w_x, 0]``."""
        w = self.omega(t)
        rate = (1.0 - self.inertia_z / self.inertia_xy) * float(self.omega0[2])
        return rate * np.array([w[1], -w[0], 0.0])

    def normal(self, t: float) -> Array:
        """The dough's normal n(t) = R_d(t) e3 (3,), world."""
        return np.asarray(pin.exp3(t * self.precession) @ self._normal0)

    def normal_rate(self, t: float) -> Array:
        """n'(t) = (pi / a) x n(t) (3,) [1/s], world."""
        return np.cross(self.precession, self.normal(t))

    def normal_acceleration(self, t: float) -> Array:
        """n''(t) = (pi / a) x n'(t) (3,) [1/s^2], world (the precession rate is constant)."""
        return np.cross(self.precession, self.normal_rate(t))

    def p_many(self, times: Array) -> Array:
        """p_d at many times (N, 3) [m]."""
        tt = np.asarray(times, dtype=float)
        out = self.p0[None, :] + tt[:, None] * self.v0[None, :]
        out[:, 2] -= 0.5 * self.gravity * tt * tt
        return out

    def catch_target(self, l_h: float) -> CatchTarget:
        """Constants of the catch point ``g(t) = p_d(t) - l_h n(t)`` for the compiled planner,
        ``l_h`` [m] below the centre of mass along the normal (see :class:`CatchTarget`):
        the precession ``pi / a`` with ``pi = R0 diag(a, a, c) omega0``, its rate and the parts
        of ``n(0)`` along its axis, normal to it and the axis cross ``n(0)``. Compiled
        (:func:`._kernels.translation.catch_target`: a hot path of every replan)."""
        fields = _catch_target(
            self.p0, self.v0, self.R0, self.omega0, self.gravity, self.inertia_xy,
            self.inertia_z, float(l_h),
        )  # fmt: skip
        return _new_tuple(CatchTarget, fields)  # (NamedTuple._make checks the length again)


@dataclass(frozen=True)
class ToolState:
    """The tool (end-effector) state at the plan's t = 0.

    Attributes:
        p: tool origin (3,) [m], world.
        v: tool origin velocity (3,) [m/s], world.
        a: tool origin acceleration (3,) [m/s^2], world.
        R: rotation tool-to-world R_st (3, 3).
        omega: body angular velocity (3,) [rad/s].
        omega_dot: body angular acceleration d(omega)/dt (3,) [rad/s^2].

    Raises:
        PlanningError: naming ``tool.<field>`` for a wrong shape, a non-finite value or a
            non-orthonormal ``R``.
    """

    p: Array
    v: Array
    a: Array
    R: Array
    omega: Array
    omega_dot: Array

    def __post_init__(self) -> None:
        for name in ("p", "v", "a", "omega", "omega_dot"):
            arr = vector(getattr(self, name), 3, f"tool.{name}", PlanningError)
            object.__setattr__(self, name, _frozen_array(arr))
        R = _nearest_rotation(rotation(self.R, "tool.R", PlanningError))
        object.__setattr__(self, "R", _frozen_array(R))

    @classmethod
    def from_body_twist(cls, T_world_tool: Any, V_body: Any, dV_body: Any) -> ToolState:
        """The tool state of a pose (4, 4), its body twist ``[v; w]`` and the twist's derivative.

        The inverse of what :meth:`CatchPlan.sample` reports: ``p' = R v`` and
        ``p'' = R (v' + w x v)``; the angular velocity and acceleration stay in the body frame.
        """
        T = np.asarray(T_world_tool, dtype=float)
        V = np.asarray(V_body, dtype=float)
        dV = np.asarray(dV_body, dtype=float)
        R = T[:3, :3]
        v, w = V[:3], V[3:]
        return cls(T[:3, 3], R @ v, R @ (dV[:3] + np.cross(w, v)), R, w, dV[3:])


@dataclass(frozen=True)
class Workspace:
    """A ball the catch point must lie in (a reach constraint on the catch time).

    Attributes:
        center: centre (3,) [m], world.
        radius: radius [m] > 0.
    """

    center: Array
    radius: float

    def __post_init__(self) -> None:
        c = vector(self.center, 3, "workspace.center", PlanningError)
        object.__setattr__(self, "center", _frozen_array(c))
        object.__setattr__(self, "radius", positive(self.radius, "workspace.radius", PlanningError))
