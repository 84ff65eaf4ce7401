"""Shape laws of the dough: radius r(t) and thickness h(t) on the scenario clock.

Satici Sec. IV represents the deformation of the dough by two parameters, the radius ``r``
and the height ``h`` of the disc. The paper gives no law for them (it assumes they are
measured by a vision sensor), so this module offers three:

- :class:`ConstantShape` — a rigid disc.
- :class:`SpinStretchShape` — a documented default (an assumption, not from the paper): the
  spinning dough relaxes exponentially towards a larger radius, at constant volume.
- :class:`MeasuredShape` — sampled ``(t, r, h)`` from a sensor, interpolated smoothly.

Every law is a function of the scenario clock ``t`` [s] (the clock that
:class:`~tosscatch.bodies.DoughState` carries in ``t``). Methods accept a float or a numpy
array of times and return the same shape (the flight predictor evaluates them on quadrature
nodes in one call).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from tosscatch._validate import Array, positive, scalar, vector
from tosscatch.errors import BodyError

TimeLike = float | Array
"""A time [s] or an array of times [s]."""


@runtime_checkable
class ShapeLaw(Protocol):
    """Radius and thickness of the dough disc as functions of time.

    Implementations must accept a float or an ndarray of times [s] and broadcast. Values must
    stay positive and finite for every time they are asked about. A piecewise law may also
    expose ``knots`` (1-D array of times [s] where it is only C^1); the inertia quadratures
    then never straddle a knot.
    """

    def radius(self, t: TimeLike) -> TimeLike:
        """Disc radius r(t) [m]."""
        ...

    def thickness(self, t: TimeLike) -> TimeLike:
        """Disc thickness h(t) [m]."""
        ...

    def radius_rate(self, t: TimeLike) -> TimeLike:
        """dr/dt [m/s]."""
        ...

    def thickness_rate(self, t: TimeLike) -> TimeLike:
        """dh/dt [m/s]."""
        ...


def _like(t: TimeLike, value: float) -> TimeLike:
    """``value`` broadcast to the shape of ``t`` (a float for a float)."""
    if isinstance(t, np.ndarray):
        return np.full(t.shape, value)
    return value


@dataclass(frozen=True)
class ConstantShape:
    """A rigid disc of radius ``r`` [m] and thickness ``h`` [m].

    Raises:
        BodyError: if ``r`` or ``h`` is not a finite positive number.
    """

    r: float
    h: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "r", positive(self.r, "radius", BodyError))
        object.__setattr__(self, "h", positive(self.h, "thickness", BodyError))

    def radius(self, t: TimeLike) -> TimeLike:
        return _like(t, self.r)

    def thickness(self, t: TimeLike) -> TimeLike:
        return _like(t, self.h)

    def radius_rate(self, t: TimeLike) -> TimeLike:
        return _like(t, 0.0)

    def thickness_rate(self, t: TimeLike) -> TimeLike:
        return _like(t, 0.0)


@dataclass(frozen=True)
class SpinStretchShape:
    """Default deformation law: the spinning dough stretches, at constant volume.

    Assumption (the paper gives no law): from the release time ``t0`` [s] on, the centrifugal
    load of the spin makes the radius relax exponentially from ``r0`` towards ``r_inf`` with
    time constant ``tau`` [s],

        r(t) = r_inf - (r_inf - r0) exp(-(t - t0) / tau),        t >= t0,

    and the dough is incompressible, so the volume ``pi r^2 h`` stays constant:

        h(t) = h0 (r0 / r(t))^2,      dr/dt = (r_inf - r) / tau,      dh/dt = -2 h (dr/dt) / r.

    Before ``t0`` the shape is held at ``(r0, h0)`` (the rate jumps at ``t0``; start flights
    at or after ``t0`` for full integrator accuracy). The defaults ``r_inf = 1.1 r0`` and
    ``tau = 0.5 s`` are chosen so that a 0.6 s toss grows the radius by about 7 %; they are
    assumptions, stated in every run summary that uses this law.

    Raises:
        BodyError: if any parameter is non-finite or out of range (``r0, h0, tau > 0``,
            ``r_inf > 0``).
    """

    r0: float
    h0: float
    r_inf: float | None = None
    tau: float = 0.5
    t0: float = 0.0

    def __post_init__(self) -> None:
        r0 = positive(self.r0, "r0", BodyError)
        object.__setattr__(self, "r0", r0)
        object.__setattr__(self, "h0", positive(self.h0, "h0", BodyError))
        r_inf = 1.1 * r0 if self.r_inf is None else positive(self.r_inf, "r_inf", BodyError)
        object.__setattr__(self, "r_inf", r_inf)
        object.__setattr__(self, "tau", positive(self.tau, "tau", BodyError))
        object.__setattr__(self, "t0", scalar(self.t0, "t0", BodyError))

    def _decay(self, t: TimeLike) -> TimeLike:
        # exp(-(t - t0)/tau) for t >= t0, 1 before t0 (shape held).
        if isinstance(t, np.ndarray):
            return np.exp(-np.maximum(t - self.t0, 0.0) / self.tau)
        return math.exp(-max(t - self.t0, 0.0) / self.tau)

    def radius(self, t: TimeLike) -> TimeLike:
        r_inf = float(self.r_inf)  # type: ignore[arg-type]  # set in __post_init__
        return r_inf - (r_inf - self.r0) * self._decay(t)

    def thickness(self, t: TimeLike) -> TimeLike:
        r = self.radius(t)
        return self.h0 * (self.r0 / r) ** 2

    def radius_rate(self, t: TimeLike) -> TimeLike:
        r_inf = float(self.r_inf)  # type: ignore[arg-type]
        rate = (r_inf - self.r0) / self.tau * self._decay(t)
        if isinstance(t, np.ndarray):
            return np.where(t >= self.t0, rate, 0.0)
        return rate if t >= self.t0 else 0.0

    def thickness_rate(self, t: TimeLike) -> TimeLike:
        return -2.0 * self.thickness(t) * self.radius_rate(t) / self.radius(t)


@dataclass(frozen=True, eq=False)
class MeasuredShape:
    """Radius and thickness sampled by a sensor, interpolated with monotone cubic Hermite.

    ``PchipInterpolator`` (C^1, shape preserving) is used rather than a C^2 cubic spline
    because it never overshoots between samples: a positive sampled radius gives a positive
    interpolated radius, which the inertia needs. Outside the sampled interval the shape is
    held at the end values with zero rate.

    Args:
        t: sample times [s], strictly increasing, at least 2.
        r: radii [m], positive.
        h: thicknesses [m], positive.

    Raises:
        BodyError: naming ``t``, ``r`` or ``h`` for bad shapes, non-finite or non-positive
            values, or times that do not increase.
    """

    t: Array
    r: Array
    h: Array
    _interp: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        from scipy.interpolate import PchipInterpolator

        n = int(np.size(np.asarray(self.t)))
        if n < 2:
            raise BodyError("t", f"needs at least 2 samples, got {n}")
        t = vector(self.t, n, "t", BodyError)
        r = vector(self.r, n, "r", BodyError)
        h = vector(self.h, n, "h", BodyError)
        if np.any(np.diff(t) <= 0.0):
            raise BodyError("t", "sample times must be strictly increasing")
        if np.any(r <= 0.0):
            raise BodyError("r", f"radii must be > 0, got min {float(r.min())}")
        if np.any(h <= 0.0):
            raise BodyError("h", f"thicknesses must be > 0, got min {float(h.min())}")
        for name, arr in (("t", t), ("r", r), ("h", h)):
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        interp = PchipInterpolator(t, np.stack([r, h], axis=1), axis=0, extrapolate=False)
        object.__setattr__(self, "_interp", (interp, interp.derivative()))

    @property
    def knots(self) -> Array:
        """Sample times [s]: the law is only C^1 there (quadratures split at them)."""
        return self.t

    def _eval(self, t: TimeLike, column: int, rate: bool) -> TimeLike:
        value, deriv = self._interp
        tt = np.asarray(t, dtype=np.float64)
        clipped = np.clip(tt, self.t[0], self.t[-1])
        if rate:
            out = deriv(clipped)[..., column]
            out = np.where((tt < self.t[0]) | (tt > self.t[-1]), 0.0, out)
        else:
            out = value(clipped)[..., column]
        if isinstance(t, np.ndarray):
            return np.asarray(out, dtype=np.float64)
        return float(out)

    def radius(self, t: TimeLike) -> TimeLike:
        return self._eval(t, 0, rate=False)

    def thickness(self, t: TimeLike) -> TimeLike:
        return self._eval(t, 1, rate=False)

    def radius_rate(self, t: TimeLike) -> TimeLike:
        return self._eval(t, 0, rate=True)

    def thickness_rate(self, t: TimeLike) -> TimeLike:
        return self._eval(t, 1, rate=True)
