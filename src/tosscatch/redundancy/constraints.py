"""The constraint vector ``h`` (Schill eqs. (1)-(3)) and the inverse-distance barrier (eq. (9)).

For ``m`` actuated joints and ``a`` virtual joints the constraint vector is

    h = [q^T, qdot_m^T, tau^T]^T,      lower <= h(t) <= upper           (Schill eq. (3))

of length ``N = 3m + a``: joint ranges for all ``m + a`` joints, velocity and torque limits
for the actuated ones only (virtual joints are massless and have no velocity limit). The
torques follow from the inverse dynamics ``tau = M qddot + C qdot + G`` (Schill eq. (2)).
An unconstrained component (the paper leaves ``q1`` and ``q2`` unconstrained) has infinite
bounds; it never counts as violated and contributes nothing to the barrier.

Inverse-distance barrier. Schill eq. (9) is garbled in the text we have; it is described as
"similar to [21]" (Zghal, Dubey and Euler 1990), infinite at either limit and negative beyond
them. We use Zghal's joint-limit function

    H(h) = (upper - lower)^2 / (4 (upper - h)(h - lower)),

which is 1 at the centre of the range, symmetric about it, tends to +inf at both limits and
is negative outside ``[lower, upper]``. (Without the factor 1/4, which does not change any
minimiser, this is the form the garbled eq. (9) suggests.)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RedundancyError

__all__ = [
    "ArmDynamics",
    "ConstraintLimits",
    "ReflectedInertia",
    "differentiate",
    "extended_inverse_distance",
    "inverse_distance",
    "inverse_dynamics",
    "range_centring_objective",
]


class ArmDynamics(Protocol):
    """Rigid-body dynamics of the actuated joints (Schill eq. (2)); all in SI units."""

    def mass_matrix(self, q: Array) -> Array:
        """``M(q_m)`` [kg m^2], (m, m)."""
        ...

    def coriolis_matrix(self, q: Array, qdot: Array) -> Array:
        """``C(q_m, qdot_m)`` [kg m^2/s], (m, m); ``C qdot`` is the Coriolis/centrifugal torque."""
        ...

    def gravity(self, q: Array) -> Array:
        """``G(q_m)`` [N m], (m,)."""
        ...


@dataclass(frozen=True)
class ReflectedInertia:
    """Actuated-joint dynamics plus motor inertia reflected through the gears.

    ``M(q) + diag(inertia)``; ``C`` and ``G`` unchanged (a rotor spinning with its joint at a
    fixed gear ratio adds only a constant diagonal inertia when gyroscopic terms are
    neglected). Schill Table I lists link data only; this lets users add their drive train.

    Attributes:
        base: the rigid-body model of the links.
        inertia: reflected inertia per actuated joint [kg m^2] (rotor inertia times the
            squared gear ratio), each >= 0.
    """

    base: ArmDynamics
    inertia: tuple[float, ...]

    def __post_init__(self) -> None:
        arr = np.asarray(self.inertia, dtype=float)
        if arr.ndim != 1 or not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise RedundancyError("inertia", f"must be finite values >= 0 [kg m^2], got {arr}")
        object.__setattr__(self, "inertia", tuple(float(x) for x in arr))

    def mass_matrix(self, q: Array) -> Array:
        """``M(q) + diag(inertia)`` [kg m^2]."""
        return np.asarray(self.base.mass_matrix(q), dtype=float) + np.diag(self.inertia)

    def coriolis_matrix(self, q: Array, qdot: Array) -> Array:
        """``C(q, qdot)`` of the base model."""
        return np.asarray(self.base.coriolis_matrix(q, qdot), dtype=float)

    def gravity(self, q: Array) -> Array:
        """``G(q)`` of the base model."""
        return np.asarray(self.base.gravity(q), dtype=float)


@dataclass(frozen=True)
class ConstraintLimits:
    """Bounds of the constraint vector ``h = [q1, q2, q3, qdot1, qdot2, tau1, tau2]``.

    Attributes:
        q_lower, q_upper: joint ranges of ``[q1, q2, q3]`` [rad, rad, m]; ``-inf``/``inf``
            for an unconstrained joint (Schill: ``q1``, ``q2`` unconstrained).
        qdot_lower, qdot_upper: actuated joint velocity limits [rad/s].
        tau_lower, tau_upper: actuated joint torque limits [N m].
    """

    q_lower: tuple[float, float, float]
    q_upper: tuple[float, float, float]
    qdot_lower: tuple[float, float]
    qdot_upper: tuple[float, float]
    tau_lower: tuple[float, float]
    tau_upper: tuple[float, float]

    def __post_init__(self) -> None:
        for name, n in (("q", 3), ("qdot", 2), ("tau", 2)):
            lo = np.asarray(getattr(self, f"{name}_lower"), dtype=float)
            hi = np.asarray(getattr(self, f"{name}_upper"), dtype=float)
            for side, arr in (("lower", lo), ("upper", hi)):
                if arr.shape != (n,) or np.any(np.isnan(arr)):
                    raise RedundancyError(f"{name}_{side}", f"must be {n} numbers (inf allowed)")
            bad = np.flatnonzero(~(lo < hi))
            if bad.size:
                i = int(bad[0])
                raise RedundancyError(
                    f"{name}_lower[{i}]",
                    f"must be below {name}_upper[{i}] = {hi[i]}, got {lo[i]}",
                )
            object.__setattr__(self, f"{name}_lower", tuple(float(x) for x in lo))
            object.__setattr__(self, f"{name}_upper", tuple(float(x) for x in hi))

    @classmethod
    def symmetric(
        cls, q3_max: float, qdot_max: Sequence[float], tau_max: Sequence[float]
    ) -> ConstraintLimits:
        """Schill Table I layout: ``0 <= q3 <= q3_max``, ``|qdot_i| <= qdot_max_i``,
        ``|tau_i| <= tau_max_i``, ``q1, q2`` unconstrained."""
        q3_max = v.positive(q3_max, "q3_max", RedundancyError)
        vmax = v.vector(qdot_max, 2, "qdot_max", RedundancyError)
        tmax = v.vector(tau_max, 2, "tau_max", RedundancyError)
        if np.any(vmax <= 0) or np.any(tmax <= 0):
            raise RedundancyError("qdot_max", "velocity and torque limits must be > 0")
        inf = float("inf")
        return cls(
            (-inf, -inf, 0.0),
            (inf, inf, q3_max),
            (-vmax[0], -vmax[1]),
            (vmax[0], vmax[1]),
            (-tmax[0], -tmax[1]),
            (tmax[0], tmax[1]),
        )

    @property
    def lower(self) -> Array:
        """Lower bounds of ``h``, shape (7,)."""
        return np.array(self.q_lower + self.qdot_lower + self.tau_lower)

    @property
    def upper(self) -> Array:
        """Upper bounds of ``h``, shape (7,)."""
        return np.array(self.q_upper + self.qdot_upper + self.tau_upper)

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the components of ``h``."""
        return ("q1", "q2", "q3", "qdot1", "qdot2", "tau1", "tau2")

    @property
    def constrained(self) -> npt.NDArray[np.bool_]:
        """Boolean mask of the components with two finite bounds, shape (7,)."""
        return np.isfinite(self.lower) & np.isfinite(self.upper)

    def stack(self, q: Array, qdot_m: Array, tau: Array) -> Array:
        """``h = [q, qdot_m, tau]`` (Schill eq. (3)), shape (..., 7)."""
        return np.concatenate([q, qdot_m, tau], axis=-1)

    def violation(self, h: Array) -> Array:
        """Amount by which each component leaves its range (0 inside), shape like ``h``."""
        return np.maximum(self.lower - h, 0.0) + np.maximum(h - self.upper, 0.0)

    def violation_report(self, h: Array, t: Array) -> dict[str, dict[str, float | str]]:
        """Which components of ``h`` leave their range, by how much and when.

        Args:
            h: constraint vectors at the samples, shape (N, 7).
            t: sample times [s], shape (N,).

        Returns:
            For each violated component (by name): ``side`` (``"lower"`` or ``"upper"``, the
            limit with the largest excess), ``limit``, ``worst`` (the value farthest beyond
            it), ``excess`` (``|worst - limit|``, in the unit of the component),
            ``excess_normalized`` (``excess / (upper - lower)``, the margin used by the
            optimisation), ``t_worst``, and ``t_first``/``t_last`` (first and last sample
            outside the range) [s]. Components whose samples are not all finite are
            reported with ``side = "non-finite"`` and infinite excess.
        """
        h = np.asarray(h, dtype=float)
        t = np.asarray(t, dtype=float)
        if h.ndim != 2 or h.shape[1] != len(self.names) or t.shape != (h.shape[0],):
            raise RedundancyError(
                "h", f"must have shape (N, 7) with t of shape (N,), got {h.shape}"
            )
        lower, upper = self.lower, self.upper
        report: dict[str, dict[str, float | str]] = {}
        for i, name in enumerate(self.names):
            col = h[:, i]
            if not np.all(np.isfinite(col)):
                bad = np.flatnonzero(~np.isfinite(col))
                report[name] = {
                    "side": "non-finite",
                    "excess": math.inf,
                    "t_first": float(t[bad[0]]),
                    "t_last": float(t[bad[-1]]),
                }
                continue
            below, above = lower[i] - col, col - upper[i]
            outside = np.flatnonzero((below > 0) | (above > 0))
            if outside.size == 0:
                continue
            use_lower = below.max() >= above.max()
            excess = below if use_lower else above
            j = int(np.argmax(excess))
            span = upper[i] - lower[i]
            report[name] = {
                "side": "lower" if use_lower else "upper",
                "limit": float(lower[i] if use_lower else upper[i]),
                "worst": float(col[j]),
                "excess": float(excess[j]),
                "excess_normalized": float(excess[j] / span) if math.isfinite(span) else math.nan,
                "t_worst": float(t[j]),
                "t_first": float(t[outside[0]]),
                "t_last": float(t[outside[-1]]),
            }
        return report


def inverse_distance(h: Array, lower: Array, upper: Array) -> Array:
    """Zghal's barrier ``(u - l)^2 / (4 (u - h)(h - l))`` per component (Schill eq. (9)).

    ``+inf`` exactly at a limit, negative outside the range, 0 for unbounded components.
    Broadcasting over ``h``; ``lower < upper`` is the caller's responsibility.
    """
    h = np.asarray(h, dtype=float)
    lower = np.broadcast_to(np.asarray(lower, dtype=float), h.shape)
    upper = np.broadcast_to(np.asarray(upper, dtype=float), h.shape)
    bounded = np.isfinite(lower) & np.isfinite(upper)
    span = np.where(bounded, upper - lower, 1.0)
    den = 4.0 * np.where(bounded, (upper - h) * (h - lower), 1.0)
    with np.errstate(divide="ignore"):
        out = np.where(den == 0.0, np.inf, span**2 / np.where(den == 0.0, 1.0, den))
    return np.where(bounded, out, 0.0)


def extended_inverse_distance(h: Array, lower: Array, upper: Array, margin: float = 1e-3) -> Array:
    """Finite, convex C^2 extension of :func:`inverse_distance` for numerical optimisation.

    In the normalised coordinate ``s = (h - l)/(u - l)`` the barrier is ``1/(4 s (1 - s))``.
    For ``s < margin`` (and symmetrically ``s > 1 - margin``) it is replaced by its
    second-order Taylor polynomial at ``s = margin``, so the function is finite everywhere,
    equal to the true barrier on ``[margin, 1 - margin]`` and grows steeply beyond. The hard
    constraints ``H_i >= 0`` are imposed separately; at an optimum that keeps every sample at
    a normalised distance of at least ``margin`` the two problems coincide.
    """
    h = np.asarray(h, dtype=float)
    lower = np.broadcast_to(np.asarray(lower, dtype=float), h.shape)
    upper = np.broadcast_to(np.asarray(upper, dtype=float), h.shape)
    bounded = np.isfinite(lower) & np.isfinite(upper)
    span = np.where(bounded, upper - lower, 1.0)
    s = np.where(bounded, (h - np.where(bounded, lower, 0.0)) / span, 0.5)
    d = np.minimum(s, 1.0 - s)  # distance to the nearer limit; the barrier is symmetric in d
    e = margin
    # f(d) = 1 / (4 d (1 - d)) and its derivatives at d = e.
    f0 = 1.0 / (4.0 * e * (1.0 - e))
    f1 = -(1.0 - 2.0 * e) / (4.0 * e**2 * (1.0 - e) ** 2)
    f2 = (1.0 - 3.0 * e + 3.0 * e**2) / (2.0 * e**3 * (1.0 - e) ** 3)
    inner = 1.0 / (4.0 * np.maximum(d, e) * (1.0 - np.maximum(d, e)))
    outer = f0 + f1 * (d - e) + 0.5 * f2 * (d - e) ** 2
    return np.where(bounded, np.where(d >= e, inner, outer), 0.0)


def range_centring_objective(q3: Array, q3_max: float) -> tuple[Array, Array]:
    """Secondary objective of Schill S3 and its derivative with respect to ``q3``.

    ``w(q) = -1/2 ((q3 - q3_max/2) / q3_max)^2`` (the textbook joint-range criterion for the
    range ``[0, q3_max]``; the paper's garbled formula reads this way). ``w`` is maximal at the
    range centre, so ``k > 0`` in Schill eq. (7) drives ``q3`` towards it.

    Returns:
        ``w`` and ``dw/dq3`` [1/m], each shaped like ``q3``.
    """
    centre = 0.5 * q3_max
    w = -0.5 * ((q3 - centre) / q3_max) ** 2
    return w, -(q3 - centre) / q3_max**2


def differentiate(y: Array, dt: float, axis: int = 0) -> Array:
    """Time derivative of uniformly sampled ``y`` along ``axis`` by finite differences.

    Second-order central differences inside, second-order one-sided differences at both ends
    (``numpy.gradient`` with ``edge_order=2``). Used for the joint accelerations of Schill
    Sec. III-B ("numeric differentiation").
    """
    return np.gradient(np.asarray(y, dtype=float), dt, axis=axis, edge_order=2)


def inverse_dynamics(model: ArmDynamics, q_m: Array, qdot_m: Array, qddot_m: Array) -> Array:
    """``tau = M(q) qddot + C(q, qdot) qdot + G(q)`` (Schill eq. (2)) at each sample.

    Args:
        model: the actuated-joint dynamics.
        q_m, qdot_m, qddot_m: actuated joint positions [rad], velocities [rad/s] and
            accelerations [rad/s^2], shape (N, m) (or (m,)).

    Returns:
        Joint torques [N m], same shape as ``q_m``.
    """
    shape = np.shape(q_m)
    q_m = np.atleast_2d(np.asarray(q_m, dtype=float))
    qdot_m = np.atleast_2d(np.asarray(qdot_m, dtype=float))
    qddot_m = np.atleast_2d(np.asarray(qddot_m, dtype=float))
    tau = np.empty_like(q_m)
    pin_model = getattr(model, "model", None)
    pin_data = getattr(model, "data", None)
    if pin_model is not None and pin_data is not None and getattr(pin_model, "nv", 0) == shape[-1]:
        # A tosscatch.robots.Robot: call Pinocchio's RNEA directly, once per sample (hot loop
        # of the optimisation; Robot.inverse_dynamics would re-validate every call).
        import pinocchio as pin

        for i in range(q_m.shape[0]):
            tau[i] = pin.rnea(pin_model, pin_data, q_m[i], qdot_m[i], qddot_m[i])
        return tau.reshape(shape)
    for i in range(q_m.shape[0]):
        q, qd = q_m[i], qdot_m[i]
        tau[i] = (
            model.mass_matrix(q) @ qddot_m[i] + model.coriolis_matrix(q, qd) @ qd + model.gravity(q)
        )
    return tau.reshape(shape)
