"""The matched catch rotation: the tool ends with the dough's full angular velocity.

The end state recomputed from the dense output (z-axis on the normal, ``R(T) w(T)`` the
dough's angular velocity, ``w'(T) = 0``); the same trajectory from ``solve_bvp`` at the body
end rate found; the exact free-yaw problem (end rate tied to the yaw, its own natural
condition) by ``solve_bvp``, whose cost can only be lower, against ours; a dough without tilt
rates reduces to the spin-only plan; a warm start from a previous plan's end rate.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from tosscatch.planning.catch import solve_rotation, solve_rotation_bvp
from tosscatch.planning.catch.rotation import RotationProblem
from tosscatch.planning.catch.rotation_matched import end_frame, solve_rotation_matched
from tosscatch.planning.catch.rotation_reference import solve_rotation_bvp_matched

E3 = np.array([0.0, 0.0, 1.0])


def _case(seed: int) -> tuple[RotationProblem, np.ndarray]:
    """A catch-like problem (the tool spinning up towards a dough spinning at up to 50 rad/s
    about its normal, tilt rates up to 1.5 rad/s) and the dough's angular velocity (world)."""
    rng = np.random.default_rng(seed)
    R0 = np.asarray(pin.exp3(rng.normal(size=3) * 0.3))
    n = np.asarray(pin.exp3(rng.normal(size=3) * 0.1) @ (R0 @ E3))
    spin = float(rng.uniform(0.0, 50.0))
    perp = rng.normal(size=3)
    perp -= (perp @ n) * n
    perp *= rng.uniform(0.2, 1.5) / np.linalg.norm(perp)
    w0 = np.array([0.0, 0.0, spin * rng.uniform(0.5, 1.0)]) + rng.normal(size=3) * 0.5
    dw0 = rng.normal(size=3) * 5.0
    T = float(rng.uniform(0.08, 0.3))
    alpha = float(rng.uniform(0.01, 0.3))
    return RotationProblem(R0, w0, dw0, n, T, alpha, 1.0 - alpha), spin * n + perp


@pytest.mark.parametrize("seed", range(6))
def test_the_end_state_is_the_dough_s_angular_velocity(seed):
    problem, omega = _case(seed)
    sol = solve_rotation_matched(problem, omega)
    assert sol.status == "ok"
    X, R_T = sol.state_and_rotation(sol.T)
    assert R_T[:, 2] @ problem.n == pytest.approx(1.0, abs=1e-12)
    scale = float(np.linalg.norm(omega))
    assert np.allclose(R_T @ X[0:3], omega, atol=1e-8 * scale)  # tilt rates included
    assert np.allclose(X[3:6], 0.0, atol=1e-8 * scale / sol.T)
    # the tilt rates are not zero in the tool's end frame: they were matched, not dropped
    assert np.linalg.norm(X[0:2]) == pytest.approx(
        np.linalg.norm(omega - (omega @ problem.n) * problem.n)
    )


@pytest.mark.parametrize("seed", range(3))
def test_agrees_with_solve_bvp_at_the_end_rate_found(seed):
    problem, omega = _case(seed)
    sol = solve_rotation_matched(problem, omega)
    fixed = replace(problem, omega_end_z=sol.omega_end_z, omega_end_xy=sol.omega_end_xy)
    ok, ref = solve_rotation_bvp(fixed, nodes=41, tol=1e-7, guess=sol)
    assert ok
    T = sol.T
    X = sol.states(np.array([0.0, T]))
    scale = float(np.linalg.norm(omega))
    assert np.allclose(ref.sol(T)[0:3], X[1, 0:3], atol=1e-5 * scale)
    assert np.allclose(
        ref.sol(0.0)[12:15], X[0, 12:15], rtol=1e-4, atol=1e-4 * np.abs(X[0, 12:15]).max()
    )


def _cost(sol_fn, T: float, alpha: float, beta: float) -> float:
    t = np.linspace(0.0, T, 4001)
    Y = sol_fn(t)
    f = alpha * np.sum(Y[6:9] ** 2, 0) + beta * np.sum(Y[3:6] ** 2, 0)
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))


@pytest.mark.parametrize("seed", range(3))
def test_the_exact_free_yaw_optimum_costs_at_most_ours(seed):
    # the end rate tied to the yaw: its own natural condition (rotation_matched's docstring);
    # both meet the same end state, so the exact optimum's cost can only be lower
    problem, omega = _case(seed)
    sol = solve_rotation_matched(problem, omega)
    ok, ref = solve_rotation_bvp_matched(problem, omega, sol, tol=1e-5)
    assert ok
    T, alpha, beta = problem.T, problem.alpha, problem.beta
    yb = ref.sol(T)
    q = yb[15:19] / np.linalg.norm(yb[15:19])
    R_T = problem.R0 @ np.asarray(pin.Quaternion(q[0], q[1], q[2], q[3]).toRotationMatrix())
    assert np.allclose(R_T @ yb[0:3], omega, atol=1e-5 * np.linalg.norm(omega))
    ours = _cost(lambda t: sol.states(t).T, T, alpha, beta)
    assert ours == pytest.approx(sol.cost, rel=1e-5)
    exact = _cost(ref.sol, T, alpha, beta)
    assert exact <= ours * (1.0 + 1e-5)
    assert ours <= exact * (1.0 + 1e-2)  # the bound rotation_matched's docstring states
    print(f"seed {seed}: cost ours {ours:.6g}, exact {exact:.6g}, gap {ours / exact - 1.0:.3g}")


def test_without_tilt_rates_it_is_the_spin_only_plan():
    problem, omega = _case(1)
    n = problem.n
    spin = float(omega @ n)
    sol = solve_rotation_matched(problem, spin * n)
    plain = solve_rotation(replace(problem, omega_end_z=spin))
    assert sol.status == plain.status == "ok"
    assert np.array_equal(sol.unknowns, plain.unknowns)


def test_a_warm_start_from_the_end_rate_found_lands_on_the_same_plan():
    problem, omega = _case(2)
    cold = solve_rotation_matched(problem, omega)
    warm = solve_rotation_matched(problem, omega, cold.unknowns, cold.omega_end_xy)
    assert warm.status == "ok"
    assert np.allclose(warm.unknowns, cold.unknowns, rtol=1e-6, atol=1e-9)
    assert warm.iterations <= cold.iterations


def test_end_frame_puts_e3_on_the_normal():
    rng = np.random.default_rng(4)
    for _ in range(20):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        R = end_frame(n)
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0)
        assert np.allclose(R[:, 2], n)
    assert math.isfinite(float(end_frame(np.array([1.0, 0.0, 0.0]))[0, 0]))
