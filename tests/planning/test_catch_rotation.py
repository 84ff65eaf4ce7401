"""Catch rotation on SO(3): the Euler-Lagrange equation, the BVP solver and its optimality."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin
import pytest
from direct_so3 import DirectProblem
from numpy.polynomial.legendre import leggauss

from tosscatch.errors import PlanningError
from tosscatch.planning import RotationProblem, solve_rotation
from tosscatch.planning.catch import solve_rotation_bvp
from tosscatch.planning.catch.rotation import shifted_unknowns
from tosscatch.planning.catch.rotation_reference import el_residual, el_residual_paper
from tosscatch.planning.catch.rotation_shooting import evaluate, initial_guess, setup_problem
from tosscatch.planning.catch.rotation_system import _bilinear_structure, rotation_rhs

E3 = np.array([0.0, 0.0, 1.0])


def _case(seed: int, scale: float = 1.0):
    rng = np.random.default_rng(seed)
    R0 = np.asarray(pin.exp3(rng.normal(size=3) * 0.5))
    n = np.asarray(pin.exp3(rng.normal(size=3) * 0.4 * scale) @ (R0 @ E3))
    w0 = rng.normal(size=3) * scale
    dw0 = rng.normal(size=3) * 2 * scale
    T = float(rng.uniform(0.4, 0.9))
    alpha = float(rng.uniform(0.1, 0.9))
    return R0, w0, dw0, n, T, alpha, 1.0 - alpha


def test_ours_and_the_papers_equation_agree_on_random_jets():
    # the two fifth-order operators in w are equal up to the overall sign (Jacobi identity)
    rng = np.random.default_rng(0)
    for _ in range(200):
        jet = rng.normal(size=(6, 3)) * rng.uniform(0.1, 10.0, size=(6, 1))
        alpha = rng.uniform(0.01, 1.0)
        ours = el_residual(jet, alpha, 1 - alpha)
        paper = el_residual_paper(jet, alpha, 1 - alpha)
        scale = np.max(np.abs(jet)) ** 4 + np.max(np.abs(jet))
        assert np.max(np.abs(ours + paper)) <= 1e-12 * scale


def test_expanded_operator_is_z_dot_plus_w_cross_z():
    # el_residual (expanded by hand) equals z' + w x z built from the definitions of b, y, z,
    # differentiated along a random polynomial curve w(t) by exact polynomial calculus
    rng = np.random.default_rng(1)
    alpha, beta = 0.3, 0.7
    P = np.polynomial.Polynomial
    w = [P(rng.normal(size=8)) for _ in range(3)]

    def cross(u, v):
        return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]

    def d(u):
        return [c.deriv() for c in u]

    def add(*terms):
        return [sum(parts[i] for parts in terms) for i in range(3)]

    def mul(s, u):
        return [s * c for c in u]

    a = d(w)
    b = add(d(a), mul(0.5, cross(w, a)))
    Db = add(d(b), mul(0.5, cross(w, b)))
    y = add(mul(beta, a), mul(-alpha, Db))
    z = add(mul(-1.0, d(y)), mul(0.5 * alpha, cross(a, b)))
    E = add(d(z), cross(w, z))
    for t in (0.0, 0.3, 0.9):
        jet = np.array([[c.deriv(j)(t) if j else c(t) for c in w] for j in range(6)])
        assert np.allclose(el_residual(jet, alpha, beta), [c(t) for c in E], rtol=1e-10, atol=1e-9)


def test_bilinear_table_matches_the_written_out_system():
    rng = np.random.default_rng(2)
    S, ia, ib = _bilinear_structure(0.37, 0.63)
    for _ in range(20):
        X = rng.normal(size=(21, 1))
        X[20] = 1.0
        fast = S @ (X[ia] * X[ib])
        assert np.allclose(fast[:, 0], rotation_rhs(X[:20], 0.37, 0.63)[:, 0], atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_boundary_conditions_and_ode_residual(seed):
    R0, w0, dw0, n, T, alpha, beta = _case(seed)
    sol = solve_rotation(RotationProblem(R0, w0, dw0, n, T, alpha, beta))
    assert sol.status == "ok"
    X = sol.states(np.array([0.0, T]))
    R = sol.rotation(np.array([0.0, T]))
    assert np.max(np.abs(R[0] - R0)) <= 1e-12
    assert np.max(np.abs(X[0, 0:3] - w0)) <= 1e-12
    assert np.max(np.abs(X[0, 3:6] - dw0)) <= 1e-12
    assert np.linalg.norm(R[1][:, 2] - n) <= 1e-9
    assert np.max(np.abs(X[1, 0:6])) <= 1e-9
    assert abs(sol.mu @ n) <= 1e-12 * max(1.0, np.linalg.norm(sol.mu))  # free yaw
    # ODE residual of the dense output on a fine grid, and the paper's equation along it
    t = np.linspace(0.0, T, 101)
    f = rotation_rhs(sol.states(t).T, alpha, beta).T
    dX = sol.states(t, derivative=1)
    assert np.max(np.abs(dX - f)) <= 1e-8 * np.max(np.abs(dX))
    for tk in t[5:-5:10]:
        jet = sol.omega_derivatives(float(tk))
        scale = alpha * np.max(np.abs(jet[5])) + beta * np.max(np.abs(jet[3])) + 1.0
        assert np.max(np.abs(el_residual_paper(jet, alpha, beta))) <= 1e-7 * scale
    # Noether: mu = R z with z from the dense output (z = m) is constant
    Rg = sol.rotation(t)
    mu_t = np.einsum("nij,nj->ni", Rg, sol.states(t)[:, 12:15])
    assert np.max(np.abs(mu_t - sol.mu)) <= 1e-8 * max(1.0, np.linalg.norm(sol.mu))


@pytest.mark.parametrize("seed", range(3))
def test_agrees_with_solve_bvp(seed):
    R0, w0, dw0, n, T, alpha, beta = _case(seed, scale=0.5)
    sol = solve_rotation(RotationProblem(R0, w0, dw0, n, T, alpha, beta))
    ok, ref = solve_rotation_bvp(RotationProblem(R0, w0, dw0, n, T, alpha, beta), tol=1e-6)
    assert ok
    t = np.linspace(0.0, T, 31)
    ours = sol.states(t)[:, 0:3]
    theirs = ref.sol(t)[0:3].T
    assert np.max(np.abs(ours - theirs)) <= 1e-5 * max(1.0, np.max(np.abs(ours)))


def test_direct_minimisation_of_the_discretised_functional_on_so3():
    """SLSQP on w(t) = Hermite start + sum_j c_j s^2 (1-s)^2 P_j(2s-1) (18 parameters), with
    R(T) e3 = n by a fourth-order Magnus integrator (:mod:`direct_so3`), reaches the BVP's
    cost from above and the same angular velocity (the BVP is the minimiser)."""
    R0, w0, dw0, n, T, alpha, beta = _case(11, scale=0.6)
    sol = solve_rotation(RotationProblem(R0, w0, dw0, n, T, alpha, beta))
    direct = DirectProblem(R0, w0, dw0, n, T, alpha, beta, m=6, steps=200)
    J_direct, c, success, angle = direct.minimise(np.zeros(18))
    assert success and angle <= 1e-9
    assert J_direct >= sol.cost * (1 - 1e-6)
    assert (J_direct - sol.cost) / sol.cost <= 2e-3
    t = np.linspace(0, T, 41)
    w_direct = direct.omega_at(t, c)
    w_bvp = sol.states(t)[:, 0:3]
    assert np.max(np.abs(w_direct - w_bvp)) <= 2e-2 * np.max(np.abs(w_bvp))


def _perturbed_cost(sol, eta, deta, eps, t):
    """J of R(t) exp(eps eta(t)^) from its body velocity, by finite differences in t."""
    w = sol.states(t)[:, 0:3]
    we = np.empty_like(w)
    for i in range(t.size):
        xi = eps * eta[i]
        E = np.asarray(pin.exp3(xi))
        we[i] = E.T @ w[i] + np.asarray(pin.Jexp3(xi)) @ (eps * deta[i])
    a = np.gradient(we, t, axis=0, edge_order=2)
    da = np.gradient(a, t, axis=0, edge_order=2)
    b = da + 0.5 * np.cross(we, a)
    f = sol.alpha * np.sum(b * b, 1) + sol.beta * np.sum(a * a, 1)
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))


def test_admissible_variations_on_so3_raise_the_cost():
    # eta(0) = eta'(0) = eta''(0) = 0, eta(T) = phi e3 (free yaw), eta'(T) = eta''(T) = 0
    R0, w0, dw0, n, T, alpha, beta = _case(5, scale=0.7)
    sol = solve_rotation(RotationProblem(R0, w0, dw0, n, T, alpha, beta))
    t = np.linspace(0.0, T, 3001)
    s = t / T
    bump = (s * (1 - s)) ** 3
    dbump = 3 * (s * (1 - s)) ** 2 * (1 - 2 * s) / T
    step = 10 * s**3 - 15 * s**4 + 6 * s**5
    dstep = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    J0 = _perturbed_cost(sol, np.zeros((t.size, 3)), np.zeros((t.size, 3)), 0.0, t)
    assert pytest.approx(sol.cost, rel=1e-4) == J0
    rng = np.random.default_rng(3)
    for v, phi in ((rng.normal(size=3), 0.0), (np.zeros(3), 1.0), (rng.normal(size=3), -0.7)):
        eta = np.outer(bump, v) * 20 + np.outer(step, phi * E3)
        deta = np.outer(dbump, v) * 20 + np.outer(dstep, phi * E3)
        Jp = _perturbed_cost(sol, eta, deta, 1e-2, t)
        Jm = _perturbed_cost(sol, eta, deta, -1e-2, t)
        assert Jp > J0 and Jm > J0
        second = 0.5 * (Jp + Jm) - J0
        first = 0.5 * (Jp - Jm)
        assert abs(first) <= 0.05 * second  # the first variation vanishes (incl. free yaw)
        for eps in (0.1, -0.1):
            assert _perturbed_cost(sol, eta, deta, eps, t) > J0


def test_large_rotation_and_warm_start():
    R0 = np.eye(3)
    n = np.array([math.sin(2.5), 0.0, math.cos(2.5)])  # 143 degrees away
    sol = solve_rotation(
        RotationProblem(R0, np.array([0.0, 3.0, 1.0]), np.zeros(3), n, 0.8, 0.5, 0.5)
    )
    assert sol.status == "ok"
    assert sol.rotation(0.8)[0][:, 2] @ n == pytest.approx(1.0, abs=1e-12)
    warm = solve_rotation(
        RotationProblem(R0, np.array([0.0, 3.0, 1.0]), np.zeros(3), n, 0.8, 0.5, 0.5),
        warm_unknowns=sol.unknowns,
    )
    assert warm.status == "ok" and warm.iterations <= 2
    assert warm.cost == pytest.approx(sol.cost, rel=1e-10)


def test_shooting_jacobian_matches_central_differences():
    # the dual (variational) integration against central differences of the end residual
    R0, w0, dw0, n, T, alpha, beta = _case(7)
    P = setup_problem(RotationProblem(R0, w0, dw0, n, T, alpha, beta))
    u = initial_guess(P)
    E = evaluate(P, u, 1e-13, jacobian=True)
    plain = evaluate(P, u, 1e-13, jacobian=False)
    assert np.max(np.abs(E.F - plain.F)) <= 1e-10 * max(1.0, np.max(np.abs(E.F)))
    h = 1e-6
    fd = np.empty((8, 8))
    for j in range(8):
        du = np.zeros(8)
        du[j] = h
        fp = evaluate(P, u + du, 1e-13, jacobian=False).F
        fm = evaluate(P, u - du, 1e-13, jacobian=False).F
        fd[:, j] = (fp - fm) / (2 * h)
    assert np.max(np.abs(E.jacobian - fd)) <= 1e-6 * np.max(np.abs(fd))


def test_cost_row_is_the_integral_of_the_lagrangian():
    # J(T) filled in after the integration equals a Gauss-Legendre quadrature of
    # alpha |b|^2 + beta |a|^2 on the dense output
    R0, w0, dw0, n, T, alpha, beta = _case(8)
    sol = solve_rotation(RotationProblem(R0, w0, dw0, n, T, alpha, beta))
    x, wq = leggauss(40)
    total = 0.0
    for t0, h in zip(sol.t_steps, sol.h_steps, strict=True):
        t = t0 + 0.5 * h * (x + 1)
        X = sol.states(t)
        total += (
            0.5 * h * (wq @ (alpha * np.sum(X[:, 6:9] ** 2, 1) + beta * np.sum(X[:, 3:6] ** 2, 1)))
        )
    assert sol.cost == pytest.approx(total, rel=1e-11)
    assert sol.states(T)[0, 19] == pytest.approx(sol.cost, rel=1e-14)


def test_single_time_sampling_matches_the_batch_methods():
    R0, w0, dw0, n, T, alpha, beta = _case(9)
    sol = solve_rotation(RotationProblem(R0, w0, dw0, n, T, alpha, beta))
    for t in np.linspace(0.0, T, 23):
        X, R = sol.state_and_rotation(float(t))
        assert np.allclose(X, sol.states(t)[0], rtol=1e-13, atol=1e-13)
        assert np.allclose(R, sol.rotation(t)[0], rtol=0, atol=1e-13)


def test_bellman_shift_is_an_exact_warm_start():
    # the remainder of a solution after d solves the problem from its own state at d: the
    # shifted unknowns converge at once; a changed problem still converges
    R0, w0, dw0, n, T, alpha, beta = _case(10)
    sol = solve_rotation(RotationProblem(R0, w0, dw0, n, T, alpha, beta))
    d = 0.1
    X, R = sol.state_and_rotation(d)
    u = shifted_unknowns(sol, d, RotationProblem(R, X[0:3], X[3:6], n, T - d, alpha, beta))
    rest = solve_rotation(
        RotationProblem(R, X[0:3], X[3:6], n, T - d, alpha, beta), warm_unknowns=u
    )
    assert rest.status == "ok" and rest.iterations == 1
    assert rest.cost == pytest.approx(sol.cost - sol.states(d)[0, 19], rel=1e-9)
    n2 = np.asarray(pin.exp3(np.array([0.05, -0.03, 0.0])) @ n)
    u2 = shifted_unknowns(
        sol, d, RotationProblem(R, X[0:3], 0.9 * X[3:6], n2, T - d + 0.02, alpha, beta)
    )
    moved = solve_rotation(
        RotationProblem(R, X[0:3], 0.9 * X[3:6], n2, T - d + 0.02, alpha, beta), warm_unknowns=u2
    )
    cold = solve_rotation(RotationProblem(R, X[0:3], 0.9 * X[3:6], n2, T - d + 0.02, alpha, beta))
    assert moved.status == "ok" and cold.status == "ok"
    assert np.allclose(moved.unknowns, cold.unknowns, rtol=1e-8, atol=1e-9)
    assert (
        shifted_unknowns(sol, T + 0.1, RotationProblem(R, X[0:3], X[3:6], n, 0.5, alpha, beta))
        is None
    )
    assert (
        shifted_unknowns(sol, d, RotationProblem(R, X[0:3], X[3:6], n, T - d, 0.5, 0.5)) is None
        or alpha == 0.5
    )


def test_failed_integration_has_no_trajectory():
    # k T ~ 45: single shooting cannot integrate the exp(k t) modes; the solution says so
    # without a fake trajectory (sampling raises, no NaN from normalising a zero quaternion)
    R0, w0, dw0, n, _, _, _ = _case(12)
    alpha = 3e-4
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sol = solve_rotation(RotationProblem(R0, w0, dw0, n, 0.8, alpha, 1.0 - alpha))
    assert sol.status == "outside_envelope" and "kT = " in sol.envelope_violation
    assert not sol.has_trajectory and math.isnan(sol.cost)
    with pytest.raises(PlanningError, match="rotation"):
        sol.states(0.1)


def test_a_nearby_warm_start_needs_one_jacobian(monkeypatch):
    """A warm start close to the solution (the Bellman shift of a slightly changed problem)
    takes chord steps with its first Jacobian: one dual integration, and the cold solve's
    solution; the cold solve needs more than one."""
    import tosscatch.planning.catch.rotation_shooting as shooting

    R0, w0, dw0, n, T, alpha, beta = _case(11)
    sol = solve_rotation(RotationProblem(R0, w0, dw0, n, T, alpha, beta))
    d = 0.01
    X, R = sol.state_and_rotation(d)
    moved = RotationProblem(R, X[0:3], 1.01 * X[3:6], n, T - d, alpha, beta)
    duals: list[int] = []
    real_newton = shooting.newton_rotation

    def counting(*args):
        out = real_newton(*args)
        duals.append(out[-1])  # the iteration's integrations with the Jacobian
        return out

    monkeypatch.setattr(shooting, "newton_rotation", counting)
    warm = solve_rotation(moved, warm_unknowns=shifted_unknowns(sol, d, moved))
    warm_duals, duals[:] = sum(duals), []
    cold = solve_rotation(moved)
    assert warm.status == "ok" and cold.status == "ok"
    assert warm_duals == 1 < sum(duals)
    assert np.allclose(warm.unknowns, cold.unknowns, rtol=1e-8, atol=1e-9)
