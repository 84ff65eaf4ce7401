"""Feasible intervals by sweep and bisection (Schill Sec. IV-C)."""

from __future__ import annotations

import numpy as np
import pytest
from redundancy_support import make_task

from tosscatch.errors import RedundancyError
from tosscatch.redundancy.flexibility import bisect_boundary, feasible_interval
from tosscatch.redundancy.resolution import RedundancyParameters, resolve, simulate_batch

G = 9.81


def test_bisection_brackets_a_known_threshold() -> None:
    b = bisect_boundary(lambda x: x < 0.3712, 0.0, 1.0, 1e-6)
    assert b.inside < 0.3712 <= b.outside and b.width <= 1e-6


def test_interval_of_a_known_set() -> None:
    fn = lambda x: (x >= -0.37) & (x <= 2.71)  # noqa: E731
    fi = feasible_interval(fn, np.arange(-4.0, 10.5, 0.5), 0.0, 1e-4)
    assert fi.contains_nominal
    lo, hi = fi.lower, fi.upper
    assert lo is not None and hi is not None
    assert lo.outside < -0.37 <= lo.inside and hi.inside <= 2.71 < hi.outside
    # Nominal infeasible: the run nearest to it; nothing feasible: None.
    fi2 = feasible_interval(lambda x: x > 3.2, np.arange(0.0, 5.0, 1.0), 0.0, 1e-3)
    assert not fi2.contains_nominal and fi2.interval is not None
    assert fi2.interval[0] == pytest.approx(3.2, abs=1e-3) and fi2.upper.outside is None
    assert feasible_interval(lambda x: x > 99, np.arange(3.0), 0.0, 1e-3).interval is None
    with pytest.raises(RedundancyError):
        feasible_interval(fn, np.array([1.0, 0.0]), 0.0, 1e-3)


def test_gamma_interval_brackets_the_feasibility_boundary() -> None:
    task = make_task(0.05)
    p = RedundancyParameters(0.041, (81.2, 65.7, 163.5))  # Schill c*_S2b

    def feasible(gs: np.ndarray) -> np.ndarray:
        n = len(gs)
        sim = simulate_batch(
            task, "S2", np.full(n, p.q3_0), np.tile(p.weights, (n, 1)), gammas=[g * G for g in gs]
        )
        return sim.feasible(task.limits)

    fi = feasible_interval(feasible, np.arange(-4.0, 15.0, 1.0), 0.0, 0.01)
    assert fi.contains_nominal
    for b in (fi.lower, fi.upper):
        assert b is not None and b.outside is not None and b.width <= 0.01
        # Re-check both sides with single resolutions.
        assert resolve(task, "S2", p, gamma_rel=b.inside * G).feasible
        assert not resolve(task, "S2", p, gamma_rel=b.outside * G).feasible
