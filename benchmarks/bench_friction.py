"""The exact friction requirement (:mod:`tosscatch.grasp.friction`) of a toss's wrenches.

The workload: :func:`~tosscatch.grasp.min_friction_along` of the default planned toss's
executed body wrenches (1 kHz; the pizza pipeline's toss phase, computed once here), scanned
in the order of their demand estimate (as the toss planner's screen visits them), plus
:func:`~tosscatch.grasp.min_friction` of 40 random wrenches on the same grasp (three fingers
under the dough: the wrench fixes the normal forces).

``friction_requirement``:

- ``median_s``: the default method, the compiled optimum at fixed normal forces.
- baseline: the conic bisection (``method="bisection"``, Clarabel, with its bracket), the
  independent reference, timed in interleaved rounds.
- extra keys: ``solves`` and ``baseline_solves`` (solves of one round), ``mu_required`` of
  both (the bisection's may lie below the optimum by its tolerance's share, module docstring
  of :mod:`tosscatch.grasp.friction`), ``samples``.

``friction_bracket``: the bisection with its bracket against the same bisection with the
bracket switched off (every step below the certificates solved by Clarabel), as above.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from benchmarks._timing import paired_median_times
from tosscatch.grasp.friction import Method


def _workload() -> tuple[Callable[[Method], tuple[float, int]], int]:
    from tosscatch.grasp import min_friction, min_friction_along
    from tosscatch.robots import rodyman_right_arm
    from tosscatch.scenarios.pizza import PizzaConfig
    from tosscatch.scenarios.pizza.absorb_plan import friction_order
    from tosscatch.scenarios.pizza.config import make_dough
    from tosscatch.scenarios.pizza.planned_toss import planned_toss_phase
    from tosscatch.scenarios.pizza.toss import make_toss_grasp

    cfg = PizzaConfig()
    dough = make_dough(cfg.dough)
    _, done = planned_toss_phase(cfg.toss_setup(), rodyman_right_arm(), dough)
    assert done is not None  # the default start is not singular
    grasp, F = make_toss_grasp(cfg, dough), done.executed.F_o
    gamma = cfg.fingers.torsional_friction
    W = F[friction_order(F, grasp)]
    rng = np.random.default_rng(0)
    singles = []  # pushed up, sheared and twisted: [N], [N m] at the dough's radius 0.15 m
    for _ in range(40):
        F_z = rng.uniform(2.0, 8.0)
        moments = rng.normal(size=3) * [0.05, 0.05, 0.1] * F_z * 0.15
        singles.append(np.array([*rng.normal(size=2), F_z, *moments]))

    def run(method: Method) -> tuple[float, int]:
        along = min_friction_along(grasp, W, gamma, method=method)
        each = [min_friction(grasp, s, gamma, method=method) for s in singles]
        mus = [along.mu] + [r.mu for r in each if math.isfinite(r.mu)]
        return float(np.max(mus)), along.solves + sum(r.solves for r in each)

    return run, len(W) + len(singles)


def _paired(
    ours: Callable[[], tuple[float, int]], base: Callable[[], tuple[float, int]], what: str,
    samples: int,
) -> dict[str, Any]:  # fmt: skip
    """``ours`` against the baseline ``base`` (described by ``what``) in interleaved rounds."""
    (median, base_median), _ = paired_median_times((ours, base), repeat=5, number=1)
    (mu, solves), (mu_base, solves_base) = ours(), base()
    return {
        "median_s": median,
        "baseline": what,
        "baseline_median_s": base_median,
        "solves": solves,
        "baseline_solves": solves_base,
        "mu_required": mu,
        "baseline_mu_required": mu_base,
        "samples": samples,
    }


def bench_friction_requirement() -> dict[str, Any]:
    run, samples = _workload()
    what = "the conic bisection (Clarabel), method='bisection'"
    return _paired(lambda: run("auto"), lambda: run("bisection"), what, samples)


def bench_friction_bracket() -> dict[str, Any]:
    from tosscatch.grasp import friction

    run, samples = _workload()
    bracket = friction._bracket

    def plain() -> tuple[float, int]:
        friction._bracket = lambda problem, F_o, lo, certified: (*certified, -math.inf, 0.0)
        try:
            return run("bisection")
        finally:
            friction._bracket = bracket

    what = "the same bisection with the bracket switched off"
    return _paired(lambda: run("bisection"), plain, what, samples)


BENCHMARKS = {
    "friction_requirement": bench_friction_requirement,
    "friction_bracket": bench_friction_bracket,
}
