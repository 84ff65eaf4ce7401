"""The offline optimisation of Schill eq. (10), checked by independent re-simulation,
brute-force neighbourhoods and a coarse grid."""

from __future__ import annotations

import math

import numpy as np
import pytest
from redundancy_support import ClosedForm2R, make_task
from scipy.integrate import solve_ivp

from tosscatch.errors import RedundancyError
from tosscatch.redundancy.optimisation import OptimisationResult, optimise_redundancy
from tosscatch.redundancy.resolution import PaddleTask, RedundancyParameters, simulate_batch

G = 9.81


@pytest.fixture(scope="module")
def results() -> dict[str, tuple[PaddleTask, OptimisationResult]]:
    out = {}
    for case in ("S2a", "S2b", "S3a", "S3b"):
        task = make_task(0.015 if case[2] == "a" else 0.05)
        out[case] = (task, optimise_redundancy(task, case[:2], starts=1))
    return out


def _independent_h(task: PaddleTask, method: str, p: RedundancyParameters) -> np.ndarray:
    """Re-simulate with other tools: the analytic free-flight task velocity (gamma_rel = 0),
    ``qdot = W^-1/2 pinv(J W^-1/2) xdot`` (SVD pseudo-inverse), DOP853 at tight tolerances,
    accelerations by differentiating the ODE right-hand side, torques of the closed form."""
    path, arm, q3m = task.path, task.arm, task.q3_max
    w_half_inv = np.diag(1.0 / np.sqrt(p.weights))

    def qdot(t: float, q: np.ndarray) -> np.ndarray:
        xd = np.array([path.horizontal_speed, path.initial_vertical_speed - G * t])
        J = arm.jacobian(q)
        JWp = w_half_inv @ np.linalg.pinv(J @ w_half_inv)
        out = JWp @ xd
        if method == "S3":
            grad = np.array([0.0, 0.0, -(q[2] - q3m / 2) / q3m**2])
            out += p.k * (np.eye(3) - JWp @ J) @ grad
        return out

    q0 = arm.inverse(np.array(path.x0), p.q3_0)
    t = np.linspace(0.0, task.t_f, 61)
    sol = solve_ivp(
        qdot, (0, task.t_f), q0, method="DOP853", rtol=1e-11, atol=1e-13, dense_output=True
    )
    q = sol.sol(t).T
    qd = np.array([qdot(tk, qk) for tk, qk in zip(t, q, strict=True)])
    h = 1e-6
    qdd = np.array(
        [
            (qdot(tk + h, sol.sol(tk + h)) - qdot(tk - h, sol.sol(tk - h))) / (2 * h)
            for tk in np.clip(t, h, task.t_f - h)
        ]
    )
    dyn = ClosedForm2R()
    tau = np.array(
        [
            dyn.mass_matrix(a) @ b + dyn.coriolis_matrix(a, c) @ c + dyn.gravity(a)
            for a, b, c in zip(q[:, :2], qdd[:, :2], qd[:, :2], strict=True)
        ]
    )
    return np.column_stack([q, qd[:, :2], tau])


@pytest.mark.parametrize("case", ["S2b", "S3b"])
def test_optimum_satisfies_every_constraint_when_resimulated(results, case) -> None:
    task, res = results[case]
    assert res.feasible and res.status in ("optimal", "feasible")
    h = _independent_h(task, case[:2], res.params)
    lo, hi = task.limits.lower, task.limits.upper
    assert np.all(h >= lo) and np.all(h <= hi)
    # Our trajectory agrees with the independent one (torques up to the differentiation error).
    ours = res.trajectory.h
    assert np.max(np.abs(ours[:, :5] - h[:, :5])) < 1e-7
    assert np.max(np.abs(ours[:, 5:] - h[:, 5:])) < 0.05 * np.max(np.abs(h[:, 5:]))
    assert res.min_margin > 0


@pytest.mark.parametrize("case", ["S2b", "S3b"])
def test_no_better_feasible_point_nearby(results, case) -> None:
    task, res = results[case]
    p = res.params
    rng = np.random.default_rng(5)
    n = 40
    z = np.column_stack(
        [
            p.q3_0 / task.q3_max + rng.normal(0, 0.01, n),
            np.log(p.weights[1]) + rng.normal(0, 0.03, n),
            np.log(p.weights[2]) + rng.normal(0, 0.03, n),
        ]
    )
    k = p.k + rng.normal(0, 0.002, n) if case[:2] == "S3" else None
    W = np.column_stack([np.ones(n), np.exp(z[:, 1]), np.exp(z[:, 2])])
    sim = simulate_batch(task, case[:2], z[:, 0] * task.q3_max, W, k)
    feas = sim.feasible(task.limits)
    assert feas.sum() > 5
    f = sim.barrier_integral(task.limits)[feas]
    assert np.all(f >= res.objective - 1e-6 * res.objective)


def test_weight_scale_does_not_change_the_solution(results) -> None:
    task, res = results["S2b"]
    p = res.params
    w = np.array([p.weights, 13.0 * np.array(p.weights)])
    sim = simulate_batch(task, "S2", np.full(2, p.q3_0), w)
    assert np.allclose(sim.q[0], sim.q[1], atol=1e-13)


def test_short_paddle_least_infeasible_beats_a_grid(results) -> None:
    # On our model no parameter set keeps S2a (1.5 cm) inside every limit; the optimiser
    # then returns the least-infeasible parameters. A coarse grid must not do better.
    task, res = results["S2a"]
    s0, r2, r3 = np.linspace(0.05, 0.999, 6), np.linspace(-2, 2, 7), np.linspace(-2, 6, 9)
    Z = np.array(np.meshgrid(s0, r2, r3, indexing="ij")).reshape(3, -1).T
    W = np.column_stack([np.ones(len(Z)), np.exp(Z[:, 1]), np.exp(Z[:, 2])])
    sim = simulate_batch(task, "S2", Z[:, 0] * task.q3_max, W)
    grid_best = sim.margins(task.limits).min(axis=1).max()
    assert not np.any(sim.feasible(task.limits))
    assert not res.feasible and res.status == "infeasible"
    assert res.min_margin >= grid_best - 1e-9
    _, s3 = results["S3a"]
    assert s3.min_margin >= res.min_margin - 0.02  # S3 contains S2 (k = 0)


def test_result_layout(results) -> None:
    _, res = results["S3b"]
    assert res.c.shape == (5,) and res.c[1] == 1.0
    assert math.isclose(res.c[0], res.params.q3_0)
    _, res2 = results["S2b"]
    assert res2.c.shape == (4,)


def test_bad_settings() -> None:
    task = make_task(0.05)
    with pytest.raises(RedundancyError, match="method"):
        optimise_redundancy(task, "S1")
    with pytest.raises(RedundancyError, match="starts"):
        optimise_redundancy(task, "S2", starts=0)
