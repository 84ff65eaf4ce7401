"""The compiled S2/S3 integration of ``simulate_batch`` against an independent NumPy one.

The reference integrates the planner and the joints as one coupled ODE with RK4, every stage
through the vectorised NumPy functions (``ballistic_ds_rhs``, ``AugmentedPlanarArm.jacobian``,
``gradient_projection_rates_fast``, ``range_centring_objective``); ``simulate_batch``
integrates the planner alone and the joints in a numba kernel.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from fractions import Fraction

import numpy as np
import pytest
from redundancy_support import make_task, nominal_path

from tosscatch.redundancy._batch_planner import planned_stages
from tosscatch.redundancy.ballistic_path import BallisticPath, ballistic_ds_rhs
from tosscatch.redundancy.constraints import range_centring_objective
from tosscatch.redundancy.pseudo_inverse import gradient_projection_rates_fast
from tosscatch.redundancy.resolution import PaddleTask, simulate_batch


def _numpy_rk4(
    task: PaddleTask,
    method: str,
    q3_0: np.ndarray,
    w: np.ndarray,
    k: np.ndarray,
    paths: Sequence[BallisticPath],
    gamma: Callable[[float], np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``xi``, ``q`` and ``qdot`` (B, n + 1, 3) of the coupled ODE ``[xi, q]`` by RK4."""
    arm, dt, n = task.arm, task.dt, task.n_steps
    x1_0 = np.array([p.x0[0] for p in paths])
    u = np.array([p.horizontal_speed for p in paths])
    w0 = np.array([p.initial_vertical_speed for p in paths])

    def rhs(t: float, xi: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dxi = ballistic_ds_rhs(xi, gamma(t), x1_0, u, w0, paths[0].g)
        grad = None
        if method == "S3":
            grad = np.zeros_like(q)
            grad[:, 2] = range_centring_objective(q[:, 2], task.q3_max)[1]
        return dxi, gradient_projection_rates_fast(arm.jacobian(q), w, dxi[:, 1:], grad, k)

    B = len(q3_0)
    xi, q, qdot = np.empty((B, n + 1, 3)), np.empty((B, n + 1, 3)), np.empty((B, n + 1, 3))
    xi[:, 0] = np.stack([-np.array([p.v0 for p in paths]), x1_0, [p.x0[1] for p in paths]], -1)
    q[:, 0] = arm.inverse(xi[:, 0, 1:], q3_0)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        for i in range(n):
            t = i * dt
            a1, b1 = rhs(t, xi[:, i], q[:, i])
            a2, b2 = rhs(t + 0.5 * dt, xi[:, i] + 0.5 * dt * a1, q[:, i] + 0.5 * dt * b1)
            a3, b3 = rhs(t + 0.5 * dt, xi[:, i] + 0.5 * dt * a2, q[:, i] + 0.5 * dt * b2)
            a4, b4 = rhs(t + dt, xi[:, i] + dt * a3, q[:, i] + dt * b3)
            xi[:, i + 1] = xi[:, i] + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
            q[:, i + 1] = q[:, i] + dt / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4)
        for i in range(n + 1):
            qdot[:, i] = rhs(i * dt, xi[:, i], q[:, i])[1]
    return xi, q, qdot


def _case(rng: np.random.Generator, task: PaddleTask, B: int) -> tuple[np.ndarray, ...]:
    q3_0 = rng.uniform(0.1, 0.9, B) * task.q3_max
    w = np.column_stack([rng.uniform(0.5, 2.0, B), np.exp(rng.uniform(-2.0, 3.0, (B, 2)))])
    k = rng.uniform(-3.0, 3.0, B) * task.q3_max**2 / task.t_f
    return q3_0, w, k


def _fma_chain(a: np.ndarray, b: np.ndarray) -> float:
    """``fma(a[-1], b[-1], ... fma(a[1], b[1], a[0] b[0]))``, exactly by rational arithmetic."""
    acc = a[0] * b[0]
    for x, y in zip(a[1:], b[1:], strict=True):
        acc = float(Fraction(x) * Fraction(y) + Fraction(acc))
    return acc


def _blas_rounds_with_fma_chains() -> bool:
    """Whether NumPy's products of the kernel's shapes sum as the kernel does here: ``(2, 3) @
    (3, 2)`` and ``(3, 2) @ (2, 2)`` from the first term, ``(3, 2) @ (2, 1)`` from the last."""
    rng = np.random.default_rng(0)
    for (m, k, n), reverse in (((2, 3, 2), False), ((3, 2, 2), False), ((3, 2, 1), True)):
        A, Bm = rng.normal(size=(32, m, k)), rng.normal(size=(32, k, n))
        C = A @ Bm
        for e, i, j in np.ndindex(32, m, n):
            a, b = (A[e, i, ::-1], Bm[e, ::-1, j]) if reverse else (A[e, i], Bm[e, :, j])
            if _fma_chain(a, b) != C[e, i, j]:
                return False
    return True


@pytest.mark.parametrize("method", ["S2", "S3"])
@pytest.mark.parametrize("q3_max", [0.015, 0.05])
def test_kernel_matches_the_numpy_integration(method: str, q3_max: float) -> None:
    task = make_task(q3_max)
    q3_0, w, k = _case(np.random.default_rng(1), task, 12)
    sim = simulate_batch(task, method, q3_0, w, k)
    xi, q, qdot = _numpy_rk4(task, method, q3_0, w, k, [task.path] * 12, lambda _t: 0.0)
    assert np.all(sim.finite)
    scale = np.max(np.abs(qdot), axis=(0, 1))
    assert np.max(np.abs(sim.xi - xi)) < 1e-14
    assert np.max(np.abs(sim.q - q)) < 1e-13
    assert np.all(np.max(np.abs(sim.qdot - qdot), axis=(0, 1)) < 1e-12 * scale)
    if _blas_rounds_with_fma_chains():
        # The same roundings: the finite-difference gradients of the optimiser see the same
        # objective to the last bit, whichever integration runs.
        assert np.array_equal(sim.q, q) and np.array_equal(sim.qdot, qdot)


@pytest.mark.parametrize("method", ["S2", "S3"])
def test_kernel_with_other_paths_and_inputs(method: str) -> None:
    """Per-element paths, constant inputs and a time-varying input, against the reference."""
    rng = np.random.default_rng(2)
    task, B = make_task(0.05), 8
    q3_0, w, k = _case(rng, task, B)
    paths = [
        BallisticPath((0.13, 0.56), v0, math.radians(h))
        for v0, h in zip(rng.uniform(3.0, 5.0, B), rng.uniform(-45.0, -30.0, B), strict=True)
    ]
    consts = rng.uniform(-20.0, 40.0, B)
    cases: list[tuple[list[BallisticPath], list[object], Callable[[float], np.ndarray]]] = [
        (paths, [0.0], lambda _t: np.zeros(B)),
        ([task.path], list(consts), lambda _t: consts),
        ([task.path], [lambda t: 300.0 * t - 5.0], lambda t: np.full(B, 300.0 * t - 5.0)),
    ]
    for p, gammas, gamma in cases:
        sim = simulate_batch(task, method, q3_0, w, k, paths=p, gammas=gammas)  # type: ignore[arg-type]
        xi, q, qdot = _numpy_rk4(task, method, q3_0, w, k, p * (B // len(p)), gamma)
        assert np.max(np.abs(sim.xi - xi)) < 1e-14
        assert np.max(np.abs(sim.q - q)) < 1e-13
        assert np.max(np.abs(sim.qdot - qdot)) < 1e-12 * np.max(np.abs(qdot))
        assert np.array_equal(sim.gamma_rel[:, 7], gamma(7 * task.dt))


def test_unreachable_and_singular_elements_are_not_finite() -> None:
    """A start out of reach (NaN) and a stretched arm (singular J W^-1 J^T) in one batch."""
    task = make_task(0.05)
    far = BallisticPath((0.7, 0.3), 4.2, math.radians(-39.0))
    sim = simulate_batch(task, "S2", np.array([0.01, 0.04]), np.ones((2, 3)), paths=[far, far])
    assert not np.any(sim.finite)
    ok = simulate_batch(task, "S2", np.array([0.04]), np.ones((1, 3)))
    assert ok.finite[0]


def test_shared_plan_is_the_batched_plan_and_read_only() -> None:
    path, dt, n = nominal_path(), 1e-3, 60
    xi1, xdot1, _, idx1 = planned_stages([path], [0.0], 3, dt, n)
    xi3, xdot3, _, idx3 = planned_stages([path] * 3, [0.0], 3, dt, n)
    assert list(idx1) == [0, 0, 0] and list(idx3) == [0, 1, 2]
    assert np.array_equal(xi1[0], xi3[2]) and np.array_equal(xdot1[0], xdot3[1])
    assert not xi1.flags.writeable and not xdot1.flags.writeable
    # Stage 0 of every step is the velocity at the sample: the free flight's (gamma_rel = 0).
    t = dt * np.arange(n + 1)
    free = np.column_stack(
        [np.full(n + 1, path.horizontal_speed), path.initial_vertical_speed - path.g * t]
    )
    assert np.max(np.abs(xdot1[0, :, 0] - free)) < 1e-9
    sim = simulate_batch(make_task(0.05), "S2", np.array([0.04]), np.ones((1, 3)))
    assert sim.xi.flags.writeable and np.array_equal(sim.xi[0], xi1[0])
