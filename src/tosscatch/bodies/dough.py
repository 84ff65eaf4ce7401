"""The dough: a constant-mass rigid body whose inertia follows its disc shape (Satici Sec. IV).

Frames: ``s`` world (inertial, z up, gravity ``-gamma e3``), ``o`` dough body frame at the
centre of mass with body z the disc normal. Body twists are ``V = [v; omega]`` (linear
first), both expressed in the body frame ``o``; body wrenches are ``F = [f; tau]``.

Equations implemented here:

- Satici eq. (6), the Euler–Poincaré equation of a body with variable inertia ``I(t)``::

      I w' - I (w^ S + S^T w^)^v + tr(S) I w + w x I w = Upsilon,    S = I^-1 dI/dt.

  Derivation of its meaning (checked numerically in the tests): ``I`` and ``dI/dt`` are
  symmetric, so ``dI/dt I^-1 = S^T``. For any 3x3 matrix ``S`` and any ``w``,
  ``(w^ S + S^T w^)^v = (tr(S) 1 - S) w`` (expand ``w^ S + S^T w^`` entrywise; the matrix
  is skew because ``(w^ S)^T = -S^T w^``). Substituting,

      - I (tr(S) 1 - S) w + tr(S) I w = I S w = (dI/dt) w,

  so eq. (6) is exactly ``I w' + (dI/dt) w + w x I w = d/dt(I w) + w x (I w) = Upsilon``:
  the body-frame rate of the body angular momentum ``L = I w`` plus the transport term.
  Pushed to the world frame, ``d/dt(R I w) = R Upsilon``: without torque the spatial angular
  momentum ``pi = R I w`` is conserved even while the inertia changes. (The mass is
  redistributed symmetrically, without internal relative angular momentum — the modelling
  assumption behind the paper's Lagrangian (5).)
- Satici eq. (7), Newton in the body frame: ``m v' + w x m v + m gamma R^T e3 = f``.
- Satici eq. (9): ``M_o V' + phi_o(g_so, V) = F_o`` with ``M_o = diag(m 1, I_o)`` and
  ``phi_o`` the stacked left-hand sides above without the acceleration terms.

Inertia of the disc (solid cylinder of radius ``r`` and thickness ``h`` about its centre):
``I_xx = I_yy = m (3 r^2 + h^2) / 12``, ``I_zz = m r^2 / 2``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tosscatch._validate import Array, matrix, positive, rotation, scalar, vector
from tosscatch.bodies.shape import ConstantShape, ShapeLaw
from tosscatch.errors import BodyError
from tosscatch.lie import fast

GRAVITY = 9.81
"""Default gravitational acceleration gamma [m/s^2] (Satici eq. (7): gamma ~ 9.81)."""

# Gauss-Legendre rule for the inertia quadratures of a time-varying shape: 8 nodes per
# panel, panels at most 0.05 s long (the default shape law has tau = 0.5 s, so the
# integrands are analytic on the panel scale and the rule is exact to ~1e-15 relative).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_PANEL = 0.05  # [s]


@functools.lru_cache(maxsize=128)
def _unit_rule(panels: int) -> tuple[Array, Array]:
    """Composite Gauss-Legendre nodes on [0, 1] (``panels`` equal panels) and weights."""
    left = np.arange(panels) / panels
    half = 0.5 / panels
    nodes = (left[:, None] + half * (1.0 + _GL_X[None, :])).ravel()
    weights = np.tile(_GL_W * half, panels)
    nodes.flags.writeable = False
    weights.flags.writeable = False
    return nodes, weights


def _knot_rule(t0: float, t1: float, knots: Array) -> tuple[Array, Array]:
    """Composite Gauss-Legendre on [t0, t1] whose panels never straddle a knot.

    A piecewise law (e.g. MeasuredShape) is only C^1 at its knots, where one panel across
    the knot would lose the rule's order. Weights are signed (negative for t1 < t0).
    """
    lo, hi = (t0, t1) if t1 > t0 else (t1, t0)
    cuts = np.concatenate([[lo], knots[(knots > lo) & (knots < hi)], [hi]])
    seg = np.diff(cuts)
    counts = np.maximum(1, np.ceil(seg / _GL_PANEL).astype(np.int64))
    starts = np.repeat(cuts[:-1], counts)
    widths = np.repeat(seg / counts, counts)
    offsets = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    left = starts + offsets * widths
    half = 0.5 * widths
    nodes = (left[:, None] + half[:, None] * (1.0 + _GL_X[None, :])).ravel()
    weights = (half[:, None] * _GL_W[None, :]).ravel() * (1.0 if t1 > t0 else -1.0)
    return nodes, weights


@dataclass(frozen=True)
class Dough:
    """A dough disc of constant mass and time-varying radius and thickness.

    Construct with a constant shape, ``Dough(mass=0.4, radius=0.15, thickness=0.01)``, or with
    a shape law, ``Dough(mass=0.4, shape=SpinStretchShape(r0=0.15, h0=0.01))``; then
    ``radius`` and ``thickness`` hold the shape at ``t = 0``.

    Attributes:
        mass: m_o [kg], > 0.
        radius: disc radius at t = 0 [m].
        thickness: disc thickness at t = 0 [m].
        shape: the shape law r(t), h(t) on the scenario clock.

    Raises:
        BodyError: ``mass``, ``radius`` or ``thickness`` non-positive or non-finite; a
            radius/thickness that disagrees with a (non-constant) shape law at t = 0; a shape
            law without the four methods.
    """

    mass: float
    radius: float | None = None
    thickness: float | None = None
    shape: ShapeLaw | None = None
    _rigid: tuple[float, float] | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", positive(self.mass, "mass", BodyError))
        shape: ShapeLaw
        if self.shape is None:
            if self.radius is None or self.thickness is None:
                raise BodyError(
                    "radius", "give radius and thickness [m] (a constant shape) or a shape law"
                )
            shape = ConstantShape(self.radius, self.thickness)
        elif not isinstance(self.shape, ShapeLaw):
            raise BodyError(
                "shape", "must provide radius(t), thickness(t), radius_rate(t), thickness_rate(t)"
            )
        elif isinstance(self.shape, ConstantShape):
            # radius/thickness, when given, win (so dataclasses.replace(d, radius=...) works).
            shape = ConstantShape(
                self.shape.r if self.radius is None else self.radius,
                self.shape.h if self.thickness is None else self.thickness,
            )
        else:
            shape = self.shape
            for name, given, law in (
                ("radius", self.radius, shape.radius),
                ("thickness", self.thickness, shape.thickness),
            ):
                if given is not None and not math.isclose(
                    float(given), float(law(0.0)), rel_tol=1e-12
                ):
                    raise BodyError(
                        "shape",
                        f"{name} = {given} disagrees with the shape law at t = 0 "
                        f"({float(law(0.0))}); give either {name} or a shape law",
                    )
        r0 = positive(float(shape.radius(0.0)), "shape.radius(0)", BodyError)
        h0 = positive(float(shape.thickness(0.0)), "shape.thickness(0)", BodyError)
        object.__setattr__(self, "shape", shape)
        object.__setattr__(self, "radius", r0)
        object.__setattr__(self, "thickness", h0)
        if isinstance(shape, ConstantShape):
            object.__setattr__(self, "_rigid", self._principal_of(r0, h0))

    # -- principal inertia (fast, unchecked) ---------------------------------------------

    def _principal_of(self, r: float, h: float) -> tuple[float, float]:
        m = self.mass
        return m * (3.0 * r * r + h * h) / 12.0, 0.5 * m * r * r

    def _principal(self, t: float) -> tuple[float, float]:
        """(I_xx = I_yy, I_zz) [kg m^2] at time ``t`` [s], unchecked."""
        if self._rigid is not None:
            return self._rigid
        assert self.shape is not None
        return self._principal_of(float(self.shape.radius(t)), float(self.shape.thickness(t)))

    def principal_inertia_unchecked(self, t: float) -> tuple[float, float]:
        """:meth:`principal_inertia` without input checks, for hot loops (``t`` a float [s])."""
        return self._principal(t)

    def inverse_inertia_integrals_unchecked(self, t0: float, t1: float) -> tuple[float, float]:
        """:meth:`inverse_inertia_integrals` without input checks, for hot loops."""
        return self._integrals(t0, t1)

    def _principal_rate(self, t: float) -> tuple[float, float]:
        """(dI_xx/dt, dI_zz/dt) [kg m^2/s] at time ``t`` [s], unchecked."""
        if self._rigid is not None:
            return 0.0, 0.0
        assert self.shape is not None
        m = self.mass
        r = float(self.shape.radius(t))
        h = float(self.shape.thickness(t))
        dr = float(self.shape.radius_rate(t))
        dh = float(self.shape.thickness_rate(t))
        # d/dt m(3r^2 + h^2)/12 = m (6 r r' + 2 h h')/12;  d/dt m r^2/2 = m r r'.
        return m * (6.0 * r * dr + 2.0 * h * dh) / 12.0, m * r * dr

    @property
    def is_rigid(self) -> bool:
        """True when the shape is constant (the inertia does not change)."""
        return self._rigid is not None

    # -- public model --------------------------------------------------------------------

    def inertia(self, t: float = 0.0) -> Array:
        """Body inertia I_o(t) (3, 3) [kg m^2] about the centre of mass, body z the normal."""
        t = scalar(t, "t", BodyError)
        a, c = self._principal(t)
        if not (a > 0.0 and c > 0.0 and math.isfinite(a) and math.isfinite(c)):
            raise BodyError("shape", f"shape law gives a non-positive inertia at t = {t}")
        return np.diag([a, a, c])

    def principal_inertia(self, t: float = 0.0) -> tuple[float, float]:
        """(I_xx = I_yy, I_zz) [kg m^2] at time ``t`` [s]: the disc's two principal moments."""
        I = self.inertia(t)
        return float(I[0, 0]), float(I[2, 2])

    def inertia_rate(self, t: float = 0.0) -> Array:
        """dI_o/dt (3, 3) [kg m^2/s] at time ``t`` [s]."""
        t = scalar(t, "t", BodyError)
        da, dc = self._principal_rate(t)
        return np.diag([da, da, dc])

    def mass_matrix(self, t: float = 0.0) -> Array:
        """M_o(t) = diag(m 1, I_o(t)) (6, 6) of Satici eq. (9), body frame, [linear; angular]."""
        M = np.zeros((6, 6))
        M[:3, :3] = self.mass * np.eye(3)
        M[3:, 3:] = self.inertia(t)
        return M

    def bias_wrench(
        self, R_so: Any, V_body: Any, t: float = 0.0, gravity: float = GRAVITY
    ) -> Array:
        """phi_o(g_so, V^b_so) (6,) of Satici eq. (9), body frame, [force; torque].

        ``phi_o = [w x m v + m gamma R^T e3;
                  -I (w^ S + S^T w^)^v + tr(S) I w + w x I w]`` with ``S = I^-1 dI/dt``,
        so that ``M_o V' + phi_o = F_o`` reproduces eqs. (6)-(7).

        Args:
            R_so: body-to-world rotation (3, 3).
            V_body: body twist [v; w] (6,) [m/s, rad/s], body frame.
            t: time [s] on the scenario clock (for the shape).
            gravity: gamma [m/s^2], >= 0.
        """
        R = rotation(R_so, "R_so", BodyError)
        V = vector(V_body, 6, "V_body", BodyError)
        g = _gravity(gravity)
        I = self.inertia(t)
        I_dot = self.inertia_rate(t)
        v, w = V[:3], V[3:]
        m = self.mass
        force = m * fast.cross(w, v) + m * g * R[2, :]  # R^T e3 is the third row of R
        torque = euler_poincare_lhs(I, I_dot, w, np.zeros(3))
        return np.concatenate([force, torque])

    def inverse_inertia_integrals(self, t0: float, t1: float) -> tuple[float, float]:
        """(int_t0^t1 ds / I_xx(s), int_t0^t1 ds / I_zz(s)) [s / (kg m^2)].

        These two quadratures are all that the torque-free flight of an axisymmetric body
        with a changing shape needs (see :func:`tosscatch.bodies.predict`). Closed form for a
        constant shape; composite 8-point Gauss–Legendre otherwise.
        """
        return self._integrals(scalar(t0, "t0", BodyError), scalar(t1, "t1", BodyError))

    def _integrals(self, t0: float, t1: float) -> tuple[float, float]:
        span = t1 - t0
        if self._rigid is not None:
            a, c = self._rigid
            return span / a, span / c
        assert self.shape is not None
        if span == 0.0:
            return 0.0, 0.0
        knots = getattr(self.shape, "knots", None)
        if knots is None:
            unit_nodes, unit_weights = _unit_rule(max(1, math.ceil(abs(span) / _GL_PANEL)))
            nodes = t0 + span * unit_nodes
            weights = span * unit_weights  # signed: a negative span integrates backwards
        else:
            nodes, weights = _knot_rule(t0, t1, np.asarray(knots, dtype=np.float64))
        r = np.asarray(self.shape.radius(nodes), dtype=np.float64)
        h = np.asarray(self.shape.thickness(nodes), dtype=np.float64)
        m = self.mass
        inv_a = 12.0 / (m * (3.0 * r * r + h * h))
        inv_c = 2.0 / (m * r * r)
        return float(weights @ inv_a), float(weights @ inv_c)


@dataclass(frozen=True, eq=False)
class DoughState:
    """Free-flight state of the dough at time ``t`` on the scenario clock.

    Attributes:
        p: centre of mass (3,) [m], world frame.
        v: centre-of-mass velocity (3,) [m/s], world frame.
        R: rotation body-to-world R_so (3, 3).
        omega: angular velocity (3,) [rad/s], body frame (omega_o of Satici eq. (5)).
        t: the time the state refers to [s] (the shape law is a function of this clock).

    Arrays are validated copies and read-only.

    Raises:
        BodyError: naming ``p``, ``v``, ``R``, ``omega`` or ``t`` for wrong shapes,
            non-finite values or a non-orthonormal ``R``.
    """

    p: Array
    v: Array
    R: Array
    omega: Array
    t: float = 0.0

    def __post_init__(self) -> None:
        values = {
            "p": vector(self.p, 3, "p", BodyError),
            "v": vector(self.v, 3, "v", BodyError),
            "R": rotation(self.R, "R", BodyError),
            "omega": vector(self.omega, 3, "omega", BodyError),
        }
        for name, arr in values.items():
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "t", scalar(self.t, "t", BodyError))

    @staticmethod
    def unchecked(p: Array, v: Array, R: Array, omega: Array, t: float) -> DoughState:
        """A state from arrays the caller owns and knows to be valid (hot paths; no checks).

        The arrays are made read-only and kept, not copied.
        """
        return _state_unchecked(p, v, R, omega, t)

    @property
    def v_body(self) -> Array:
        """Linear velocity in the body frame, ``R^T v`` (3,) [m/s]."""
        return self.R.T @ self.v

    @property
    def twist_body(self) -> Array:
        """Body twist V^b_so = [R^T v; omega] (6,) [m/s, rad/s]."""
        return np.concatenate([self.R.T @ self.v, self.omega])

    @property
    def T_world_dough(self) -> Array:
        """Homogeneous transform g_so (4, 4), body to world."""
        T = np.eye(4)
        T[:3, :3] = self.R
        T[:3, 3] = self.p
        return T


def _state_unchecked(p: Array, v: Array, R: Array, omega: Array, t: float) -> DoughState:
    """Build a DoughState from arrays the caller owns and knows to be valid (hot paths)."""
    state = object.__new__(DoughState)
    for name, arr in (("p", p), ("v", v), ("R", R), ("omega", omega)):
        arr.flags.writeable = False
        object.__setattr__(state, name, arr)
    object.__setattr__(state, "t", t)
    return state


def _gravity(gravity: Any) -> float:
    g = scalar(gravity, "gravity", BodyError)
    if g < 0.0:
        raise BodyError("gravity", f"must be >= 0 [m/s^2], got {g}")
    return g


def _check_inertia(I: Any, I_dot: Any) -> tuple[Array, Array]:
    I = matrix(I, (3, 3), "I", BodyError)
    I_dot = matrix(I_dot, (3, 3), "I_dot", BodyError)
    if float(np.max(np.abs(I - I.T))) > 1e-12 * max(1.0, float(np.max(np.abs(I)))):
        raise BodyError("I", "must be symmetric")
    if float(np.max(np.abs(I_dot - I_dot.T))) > 1e-12 * max(1.0, float(np.max(np.abs(I_dot)))):
        raise BodyError("I_dot", "must be symmetric")
    if float(np.linalg.eigvalsh(I).min()) <= 0.0:
        raise BodyError("I", "must be positive definite")
    return I, I_dot


def euler_poincare_lhs(I: Any, I_dot: Any, omega: Any, omega_dot: Any) -> Array:
    """Left-hand side of Satici eq. (6), as written, (3,) [N m].

    ``I w' - I (w^ S + S^T w^)^v + tr(S) I w + w x I w`` with ``S = I^-1 dI/dt``; equal to
    ``d/dt(I w) + w x I w`` (see the module docstring for the derivation).

    Args:
        I: body inertia (3, 3) [kg m^2], symmetric positive definite.
        I_dot: its time derivative (3, 3) [kg m^2/s], symmetric.
        omega: body angular velocity (3,) [rad/s].
        omega_dot: its time derivative (3,) [rad/s^2].
    """
    I, I_dot = _check_inertia(I, I_dot)
    w = vector(omega, 3, "omega", BodyError)
    w_dot = vector(omega_dot, 3, "omega_dot", BodyError)
    return _ep_lhs(I, I_dot, w, w_dot)


def _ep_lhs(I: Array, I_dot: Array, w: Array, w_dot: Array) -> Array:
    S = fast.inv3(I) @ I_dot
    W = fast.hat(w)
    M = W @ S + S.T @ W  # = w^ I^-1 dI/dt + dI/dt I^-1 w^  (I, dI/dt symmetric)
    M_vee = np.array([M[2, 1], M[0, 2], M[1, 0]])
    Iw = I @ w
    return I @ w_dot - I @ M_vee + np.trace(S) * Iw + fast.cross(w, Iw)


def _angular_acceleration(I: Array, I_dot: Array, w: Array, torque: Array) -> Array:
    """Solve Satici eq. (6) as written for w' (3,) [rad/s^2], unchecked."""
    I_inv = fast.inv3(I)
    S = I_inv @ I_dot
    W = fast.hat(w)
    M = W @ S + S.T @ W
    M_vee = np.array([M[2, 1], M[0, 2], M[1, 0]])
    # I w' = Upsilon + I (w^ S + S^T w^)^v - tr(S) I w - w x I w   -- Satici eq. (6)
    return I_inv @ (torque - fast.cross(w, I @ w)) + M_vee - np.trace(S) * w


def _linear_acceleration(
    mass: float, R: Array, v_body: Array, w: Array, force: Array, gravity: float
) -> Array:
    """Solve Satici eq. (7) for v' (3,) [m/s^2], body frame, unchecked."""
    # m v' + w x m v + m gamma R^T e3 = f   -- Satici eq. (7)
    return force / mass - fast.cross(w, v_body) - gravity * R[2, :]


def body_dynamics(
    dough: Dough,
    state: DoughState,
    wrench_body: Any,
    t: float | None = None,
    gravity: float = GRAVITY,
) -> Array:
    """Body accelerations [v'; w'] (6,) [m/s^2, rad/s^2] from Satici eqs. (6)-(7).

    Args:
        dough: the body model.
        state: the current state (world ``p``, ``v``; body ``omega``).
        wrench_body: external body wrench [f; tau] (6,) [N, N m], body frame.
        t: time [s] at which to evaluate the shape; defaults to ``state.t``.
        gravity: gamma [m/s^2].

    Returns:
        ``[d/dt v_body; d/dt omega]`` where ``v_body = R^T v`` (eq. (7) is written for it).
    """
    if not isinstance(dough, Dough):
        raise BodyError("dough", f"must be a Dough, got {type(dough).__name__}")
    if not isinstance(state, DoughState):
        raise BodyError("state", f"must be a DoughState, got {type(state).__name__}")
    F = vector(wrench_body, 6, "wrench_body", BodyError)
    tt = state.t if t is None else scalar(t, "t", BodyError)
    g = _gravity(gravity)
    I = dough.inertia(tt)
    I_dot = dough.inertia_rate(tt)
    v_body = state.R.T @ state.v
    dv = _linear_acceleration(dough.mass, state.R, v_body, state.omega, F[:3], g)
    dw = _angular_acceleration(I, I_dot, state.omega, F[3:])
    return np.concatenate([dv, dw])
