"""Benchmarks of the paddle study (Schill and Buss eq. (10)).

``paddle_optimisation``: wall time of the four offline optimisations S2a, S2b, S3a, S3b
(DESIGN.md target: at most 2 s). Baseline: the same four optimisations with the joints of
every simulation integrated by the vectorised NumPy functions, one call per RK4 stage over the
batch (the implementation before the compiled kernel), timed in alternating rounds with ours;
``same_results`` says whether both give the same optimised parameters, objectives, statuses
and evaluation counts bit for bit. ``unbatched_numpy_s`` is the older reference: the same
number of evaluations, each one NumPy simulation of one parameter set.

``paddle_objective``: one objective-and-gradient evaluation of the optimiser (the nominal
point plus its 2n central finite-difference neighbours, n = 3 for S2, simulated as one
batch). Baseline: the same 2n + 1 simulations one after the other.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from benchmarks._timing import median_time, paired_median_times
from tosscatch.redundancy import resolution
from tosscatch.redundancy.augmented_kinematics import AugmentedPlanarArm
from tosscatch.redundancy.constraints import range_centring_objective
from tosscatch.redundancy.optimisation import optimise_redundancy
from tosscatch.redundancy.pseudo_inverse import gradient_projection_rates_fast
from tosscatch.redundancy.resolution import simulate_batch
from tosscatch.scenarios.paddle import PaddleConfig, make_tasks

_CASES = ("S2a", "S2b", "S3a", "S3b")


def _tasks() -> dict[str, Any]:
    return make_tasks(PaddleConfig())


def _numpy_joints(
    q0: np.ndarray,
    xdot: np.ndarray,
    plan: np.ndarray,
    par: np.ndarray,
    geo: np.ndarray,
    dt: float,
    use_grad: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """``resolution.integrate_joints`` by the NumPy functions, vectorised over the batch."""
    arm = AugmentedPlanarArm(float(geo[0]), float(geo[1]), float(geo[2]))
    w, k, x = par[:, :3], par[:, 3], xdot[plan]

    def rates(q: np.ndarray, xd: np.ndarray) -> np.ndarray:
        grad = None
        if use_grad:
            grad = np.zeros_like(q)
            grad[:, 2] = range_centring_objective(q[:, 2], float(geo[3]))[1]
        return gradient_projection_rates_fast(arm.jacobian(q), w, xd, grad, k)

    n = x.shape[1] - 1
    q = np.empty((len(q0), n + 1, 3))
    qdot = np.empty_like(q)
    q[:, 0] = q0
    for i in range(n):
        qdot[:, i] = rates(q[:, i], x[:, i, 0])
        b2 = rates(q[:, i] + 0.5 * dt * qdot[:, i], x[:, i, 1])
        b3 = rates(q[:, i] + 0.5 * dt * b2, x[:, i, 2])
        b4 = rates(q[:, i] + dt * b3, x[:, i, 3])
        q[:, i + 1] = q[:, i] + dt / 6.0 * (qdot[:, i] + 2 * b2 + 2 * b3 + b4)
    qdot[:, n] = rates(q[:, n], x[:, n, 0])
    return q, qdot


@contextmanager
def _numpy_integration() -> Iterator[None]:
    kernel = resolution.integrate_joints
    resolution.integrate_joints = _numpy_joints  # type: ignore[assignment]
    try:
        yield
    finally:
        resolution.integrate_joints = kernel


def _optimise_all(tasks: dict[str, Any]) -> dict[str, Any]:
    starts = PaddleConfig().optimisation.starts
    return {case: optimise_redundancy(tasks[case[2]], case[:2], starts=starts) for case in _CASES}


def bench_optimisation() -> dict[str, Any]:
    tasks = _tasks()
    ours = _optimise_all(tasks)
    with _numpy_integration():
        theirs = _optimise_all(tasks)
        single = median_time(
            lambda: simulate_batch(tasks["b"], "S2", np.array([0.04]), np.array([[1.0, 0.8, 2.0]])),
            repeat=3,
            number=3,
        )

    def baseline() -> None:
        with _numpy_integration():
            _optimise_all(tasks)

    (t_ours, t_base), _ = paired_median_times([lambda: _optimise_all(tasks), baseline], 3, 1)
    same = all(
        (a.c.tobytes(), a.objective, a.status, a.evaluations)
        == (b.c.tobytes(), b.objective, b.status, b.evaluations)
        for a, b in ((ours[c], theirs[c]) for c in _CASES)
    )
    evaluations = sum(r.evaluations for r in ours.values())
    return {
        "median_s": t_ours,
        "baseline": "the same optimisations, joints integrated per RK4 stage in NumPy",
        "baseline_median_s": t_base,
        "same_results": same,
        "evaluations": evaluations,
        "unbatched_numpy_s": evaluations * single,
        "cases": {c: {"status": r.status, "evaluations": r.evaluations} for c, r in ours.items()},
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
