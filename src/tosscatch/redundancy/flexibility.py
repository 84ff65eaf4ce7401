"""Flexibility of an optimised solution (Schill Sec. IV-C): sweeps and feasible intervals.

A study varies one scalar of the task (the relative acceleration ``gamma_rel``, the initial
speed ``v0`` or the position ``d`` of the start point on a line) while the redundancy
parameters ``c*`` stay fixed, and asks where every constraint still holds. The feasible set
is found in two steps:

1. a sweep on a grid (one vectorised batch simulation);
2. bisection of each boundary of the feasible run of grid points that contains the nominal
   value (or, when the nominal value itself is infeasible, the feasible grid point nearest
   to it), between its outermost feasible grid point and the next infeasible one.

Bisection assumes one crossing between the two bracketing grid points; the result reports
the final bracket ``(inside, outside)`` so that callers and tests can check it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RedundancyError

__all__ = ["Boundary", "FeasibleInterval", "bisect_boundary", "feasible_interval"]


@dataclass(frozen=True)
class Boundary:
    """A bracketed feasibility boundary: ``inside`` is feasible, ``outside`` is not.

    ``outside`` is None when the search range ended while still feasible (the boundary
    lies beyond the range). ``iterations`` counts the bisection steps.
    """

    inside: float
    outside: float | None
    iterations: int

    @property
    def width(self) -> float:
        """``|outside - inside|`` (``inf`` without an outside point)."""
        return float("inf") if self.outside is None else abs(self.outside - self.inside)


@dataclass(frozen=True)
class FeasibleInterval:
    """Outcome of :func:`feasible_interval`.

    Attributes:
        grid: the sweep values, (K,).
        grid_feasible: feasibility at each grid value, (K,).
        lower, upper: the bracketed boundaries, or None when no grid value is feasible.
        contains_nominal: the interval is the one around the nominal value.
    """

    grid: Array
    grid_feasible: Array
    lower: Boundary | None
    upper: Boundary | None
    contains_nominal: bool

    @property
    def interval(self) -> tuple[float, float] | None:
        """``(lower.inside, upper.inside)``, or None when nothing is feasible."""
        if self.lower is None or self.upper is None:
            return None
        return (self.lower.inside, self.upper.inside)


def bisect_boundary(
    feasible: Callable[[float], bool], inside: float, outside: float, tol: float
) -> Boundary:
    """Bisect between a feasible value ``inside`` and an infeasible value ``outside``.

    Stops when ``|outside - inside| <= tol``; at most 200 steps.

    Raises:
        RedundancyError: ``tol`` not positive.
    """
    tol = v.positive(tol, "tol", RedundancyError)
    a, b = float(inside), float(outside)
    it = 0
    while abs(b - a) > tol and it < 200:
        mid = 0.5 * (a + b)
        if feasible(mid):
            a = mid
        else:
            b = mid
        it += 1
    return Boundary(a, b, it)


def feasible_interval(
    feasible_many: Callable[[Array], Array],
    grid: Array,
    nominal: float,
    tol: float,
) -> FeasibleInterval:
    """Sweep ``grid`` and bisect the boundaries of the feasible run around ``nominal``.

    Args:
        feasible_many: maps values (K,) to feasibility (K,) bool (batch-simulated).
        grid: increasing sweep values, (K,) with K >= 2.
        nominal: the nominal value (Schill: ``gamma_rel = 0``, ``v0 = 4.2 m/s``, ``d = x1*(0)``).
        tol: bisection tolerance (same unit as ``grid``).

    Returns:
        The sweep and the two bracketed boundaries.
    """
    grid = np.asarray(grid, dtype=float)
    if grid.ndim != 1 or grid.size < 2 or np.any(np.diff(grid) <= 0):
        raise RedundancyError("grid", "must be a strictly increasing 1-D array of >= 2 values")
    tol = v.positive(tol, "tol", RedundancyError)
    feas = np.asarray(feasible_many(grid), dtype=bool)
    nominal_ok = bool(feasible_many(np.array([nominal]))[0])

    def one(x: float) -> bool:
        return bool(feasible_many(np.array([x]))[0])

    if nominal_ok:
        centre = nominal
    elif np.any(feas):
        idx = np.flatnonzero(feas)
        centre = float(grid[idx[np.argmin(np.abs(grid[idx] - nominal))]])
    else:
        return FeasibleInterval(grid, feas, None, None, False)
    # Outermost feasible grid points of the run containing ``centre`` and their neighbours.
    below = np.flatnonzero((grid < centre) & ~feas)
    above = np.flatnonzero((grid > centre) & ~feas)
    lo_out = float(grid[below[-1]]) if below.size else None
    hi_out = float(grid[above[0]]) if above.size else None
    run = (grid > (lo_out if lo_out is not None else -np.inf)) & (
        grid < (hi_out if hi_out is not None else np.inf)
    )
    lo_in = min(centre, float(grid[run].min())) if np.any(run) else centre
    hi_in = max(centre, float(grid[run].max())) if np.any(run) else centre
    lower = (
        bisect_boundary(one, lo_in, lo_out, tol) if lo_out is not None else Boundary(lo_in, None, 0)
    )
    upper = (
        bisect_boundary(one, hi_in, hi_out, tol) if hi_out is not None else Boundary(hi_in, None, 0)
    )
    return FeasibleInterval(grid, feas, lower, upper, nominal_ok)
