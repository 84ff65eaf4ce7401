"""Benchmarks of the paddle study (Schill and Buss eq. (10)).

``paddle_optimisation``: wall time of the four offline optimisations S2a, S2b, S3a, S3b
(DESIGN.md target: seconds, not minutes). Baseline: the same number of objective evaluations
done one parameter set at a time (one simulation per evaluation, the straightforward
implementation), i.e. ``evaluations x`` the time of one unbatched simulation.

``paddle_objective``: one objective-and-gradient evaluation of the optimiser (the nominal
point plus its 2n central finite-difference neighbours, n = 3 for S2, simulated as one
batch). Baseline: the same 2n + 1 simulations one after the other.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from benchmarks._timing import median_time
from tosscatch.redundancy.optimisation import optimise_redundancy
from tosscatch.redundancy.resolution import simulate_batch
from tosscatch.scenarios.paddle import PaddleConfig, make_tasks


def _tasks() -> dict[str, Any]:
    return make_tasks(PaddleConfig())


def bench_optimisation() -> dict[str, Any]:
    tasks = _tasks()
    t0 = time.perf_counter()
    evaluations = 0
    per_case = {}
    for case in ("S2a", "S2b", "S3a", "S3b"):
        t1 = time.perf_counter()
        res = optimise_redundancy(
            tasks[case[2]], case[:2], starts=PaddleConfig().optimisation.starts
        )
        per_case[case] = {
            "seconds": time.perf_counter() - t1,
            "status": res.status,
            "evaluations": res.evaluations,
        }
        evaluations += res.evaluations
    total = time.perf_counter() - t0
    task = tasks["b"]
    single = median_time(
        lambda: simulate_batch(task, "S2", np.array([0.04]), np.array([[1.0, 0.8, 2.0]])),
        repeat=5,
        number=5,
    )
    return {
        "median_s": total,
        "baseline": "same evaluations, one unbatched simulation each",
        "baseline_median_s": evaluations * single,
        "evaluations": evaluations,
        "per_evaluation_s": total / evaluations,
        "single_simulation_s": single,
        "cases": per_case,
    }


def bench_objective() -> dict[str, Any]:
    task = _tasks()["b"]
    n = 7  # 2 * 3 + 1 parameter sets of one S2 objective-and-gradient evaluation
    q3 = np.full(n, 0.04)
    W = np.tile([1.0, 0.8, 2.0], (n, 1))

    def batched() -> None:
        sim = simulate_batch(task, "S2", q3, W)
        sim.barrier_integral(task.limits, 1e-3)

    def sequential() -> None:
        for i in range(n):
            sim = simulate_batch(task, "S2", q3[i : i + 1], W[i : i + 1])
            sim.barrier_integral(task.limits, 1e-3)

    ours = median_time(batched, repeat=5, number=3)
    base = median_time(sequential, repeat=3, number=1)
    steps = round(task.t_f / task.dt)
    return {
        "median_s": ours,
        "baseline": "the 7 simulations one after the other",
        "baseline_median_s": base,
        "parameter_sets": n,
        "rk4_steps": steps,
        "per_parameter_set_s": ours / n,
        "finite": math.isfinite(ours),
    }


BENCHMARKS: dict[str, Callable[[], dict[str, Any]]] = {
    "paddle_optimisation": bench_optimisation,
    "paddle_objective": bench_objective,
}
