"""Catch translation (Satici Sec. V-B): closed form, transversality, brute-force optimality."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from catch_cases import random_problem, reference_coefficients, reference_cost
from scipy.optimize import minimize_scalar

from tosscatch.planning import CatchProblem, FlightPrediction, solve_translation
from tosscatch.planning.catch.translation import _target, admissible_window, translation_cost

ALPHAS = [1.0, 0.9, 0.5, 0.1, 0.02]


def _consts(problem):
    return problem.flight.catch_target(problem.l_h)


def _solve(problem, **kw):
    tool = problem.tool
    return solve_translation(
        problem.alpha, problem.beta, tool.p, tool.v, tool.a, _consts(problem),
        problem.t_min, problem.t_max, None, **kw,
    )  # fmt: skip


def _J(problem, T):
    g, dg = _target(_consts(problem), T)
    tool = problem.tool
    return translation_cost(T, problem.alpha, problem.beta, tool.p, tool.v, tool.a, g, dg)


@pytest.mark.parametrize("alpha", [0.9, 0.5, 0.1, 0.02, 1e-3])
def test_closed_form_cost_matches_quadrature_of_independent_solution(alpha):
    rng = np.random.default_rng(1)
    beta = 1.0 - alpha
    for _ in range(10):
        T = rng.uniform(0.05, 1.5)
        p0, v0, a0, pf = (rng.normal(size=3) for _ in range(4))
        coef = reference_coefficients(T, alpha, beta, p0, v0, a0, pf)
        J_ref = reference_cost(T, alpha, beta, coef)
        J, _ = translation_cost(T, alpha, beta, p0, v0, a0, pf)
        assert pytest.approx(J_ref, rel=1e-9) == J


def test_pure_jerk_limit_is_the_quintic():
    # beta = 0: the minimum-jerk quintic; from rest to rest over distance d, J = 720 d^2 / T^5
    z = np.zeros(3)
    for T in (0.1, 0.7, 2.0):
        J, _ = translation_cost(T, 1.0, 0.0, z, z, z, np.array([0.3, 0.0, 0.0]))
        assert pytest.approx(720 * 0.09 / T**5, rel=1e-12) == J


@pytest.mark.parametrize("alpha", ALPHAS)
def test_slope_is_the_total_derivative_of_J(alpha):
    # dJ/dT = -2 c.g' - alpha |p'''(T)|^2 (our transversality) against central differences of
    # J(T) with the moving catch point
    rng = np.random.default_rng(2)
    for _ in range(5):
        problem = random_problem(rng)
        problem = type(problem)(problem.tool, problem.flight, alpha, 1 - alpha, problem.l_h)
        for T in (0.3, 0.6, 1.1):
            h = 1e-5
            fd = (_J(problem, T + h)[0] - _J(problem, T - h)[0]) / (2 * h)
            slope = _J(problem, T)[1]
            assert slope == pytest.approx(fd, rel=1e-6, abs=1e-6 * abs(_J(problem, T)[0]))


def test_regime_switch_is_continuous():
    # the two bases agree at the switch k T = 1.5
    rng = np.random.default_rng(3)
    p0, v0, a0, pf = (rng.normal(size=3) for _ in range(4))
    alpha = 0.2
    k = math.sqrt((1 - alpha) / alpha)
    T = 1.5 / k
    lo = translation_cost(T * (1 - 1e-12), alpha, 1 - alpha, p0, v0, a0, pf)
    hi = translation_cost(T * (1 + 1e-12), alpha, 1 - alpha, p0, v0, a0, pf)
    assert lo[0] == pytest.approx(hi[0], rel=1e-9)
    assert lo[1] == pytest.approx(hi[1], rel=1e-8)


def _brute_force_tf(problem, window, n=3000):
    best = (math.inf, math.nan)
    for lo, hi in window:
        ts = np.linspace(lo, hi, n)
        Js = np.array([_J(problem, t)[0] for t in ts])
        i = int(np.argmin(Js))
        a, b = ts[max(i - 1, 0)], ts[min(i + 1, n - 1)]
        res = minimize_scalar(
            lambda t: _J(problem, t)[0], bounds=(a, b), method="bounded",
            options={"xatol": 1e-11},
        )  # fmt: skip
        for t, J in ((res.x, res.fun), (lo, _J(problem, lo)[0]), (hi, _J(problem, hi)[0])):
            if best[0] > J:
                best = (J, t)
    return best[1], best[0]


def test_tf_is_the_brute_force_minimiser():
    rng = np.random.default_rng(4)
    for _ in range(30):
        problem = random_problem(rng)
        sol = _solve(problem)
        assert sol.status == "ok"
        t_bf, J_bf = _brute_force_tf(problem, sol.window)
        assert sol.cost <= J_bf * (1 + 1e-12) + 1e-12
        assert abs(sol.t_f - t_bf) <= 1e-6, (sol.t_f, t_bf, sol.cost, J_bf)


def test_tf_is_the_brute_force_minimiser_with_a_workspace():
    rng = np.random.default_rng(5)
    checked = 0
    while checked < 15:
        problem = random_problem(rng, workspace=True)
        ws = problem.workspace
        tool = problem.tool
        sol = solve_translation(
            problem.alpha, problem.beta, tool.p, tool.v, tool.a, _consts(problem),
            problem.t_min, problem.t_max, (tuple(ws.center), ws.radius),
        )  # fmt: skip
        if sol.status != "ok":
            assert sol.status == "unreachable"
            continue
        for lo, hi in sol.window:  # the window ends are on the workspace sphere or limits
            for t in (lo, hi):
                d = np.linalg.norm(problem.catch_point(t) - ws.center)
                on_limit = t in (problem.t_min, problem.t_max) or abs(problem.flight.v(t)[2]) < 1e-9
                assert on_limit or d == pytest.approx(ws.radius, abs=1e-9)
        t_bf, _ = _brute_force_tf(problem, sol.window)
        assert abs(sol.t_f - t_bf) <= 1e-6
        assert np.linalg.norm(problem.catch_point(sol.t_f) - ws.center) <= ws.radius + 1e-9
        checked += 1


def test_paper_transversality_is_not_the_optimality_condition():
    # At the brute-force optimum our dJ/dT vanishes, Satici eq. (14)'s version
    # (1/2 alpha |p'''|^2 + (alpha p^(5) - beta p''') . g') does not; the Sec. V-B form
    # p . p_d' + 1/2 |p'''|^2 is not even translation invariant.
    rng = np.random.default_rng(6)
    problem = random_problem(rng)
    sol = _solve(problem)
    assert sol.active_bound == ""
    T = sol.t_f
    d = sol.derivatives(T, order=5)[:, 0]
    _, dg = _target(_consts(problem), T)
    al, be = problem.alpha, problem.beta
    ours = (al * d[5] - be * d[3]) @ dg - 0.5 * al * d[3] @ d[3]
    paper14 = 0.5 * al * d[3] @ d[3] + (al * d[5] - be * d[3]) @ dg
    scale = 0.5 * al * d[3] @ d[3]
    assert abs(ours) <= 1e-8 * scale
    assert abs(paper14) >= 0.5 * scale
    # static target: J decreases with T (waiting longer cannot cost more); eq. (14) says +
    z = np.zeros(3)
    for T in (0.2, 0.5, 1.0):
        _, slope = translation_cost(T, 0.5, 0.5, z, np.ones(3), z, np.ones(3))
        assert slope < 0.0
    shift = np.array([10.0, 0.0, 0.0])
    secv = problem.tool.p @ problem.flight.v(T), (problem.tool.p + shift) @ problem.flight.v(T)
    assert secv[0] != pytest.approx(secv[1])


@pytest.mark.parametrize("alpha", [*ALPHAS, 1e-4])
def test_boundary_conditions_and_ode(alpha):
    rng = np.random.default_rng(7)
    for _ in range(10):
        problem = random_problem(rng)
        problem = type(problem)(problem.tool, problem.flight, alpha, 1 - alpha, problem.l_h)
        sol = _solve(problem)
        T = sol.t_f
        D = sol.derivatives(np.array([0.0, T]), order=2)
        tool = problem.tool
        for got, want in (
            (D[0, 0], tool.p), (D[1, 0], tool.v), (D[2, 0], tool.a),
            (D[0, 1], problem.catch_point(T)), (D[1, 1], 0.0), (D[2, 1], 0.0),
        ):  # fmt: skip
            assert np.max(np.abs(got - want)) <= 1e-9
        grid = np.linspace(0, T, 41)
        D6 = sol.derivatives(grid, order=6)
        residual = -alpha * D6[6] + (1 - alpha) * D6[4]
        scale = max(np.max(np.abs(alpha * D6[6])), np.max(np.abs(D6[4])), 1e-300)
        assert np.max(np.abs(residual)) <= 1e-9 * scale


def test_admissible_variations_raise_the_cost():
    # p + eps * delta with delta and its first two derivatives zero at both ends
    rng = np.random.default_rng(8)
    x, w = np.polynomial.legendre.leggauss(80)
    for _ in range(5):
        problem = random_problem(rng)
        sol = _solve(problem)
        T = sol.t_f
        t = 0.5 * T * (x + 1)
        s = t / T
        D = sol.derivatives(t, order=3)
        al, be = problem.alpha, problem.beta

        def cost(eps, direction, D=D, s=s, T=T, al=al, be=be):
            # delta = s^3 (1 - s)^3 (s - 0.3) direction, s = t / T
            P = np.polynomial.Polynomial
            poly = P([0, 0, 0, 1]) * P([1, -1]) ** 3 * P([-0.3, 1])
            d2 = poly.deriv(2)(s) / T**2
            d3 = poly.deriv(3)(s) / T**3
            acc = D[2] + eps * d2[:, None] * direction
            jerk = D[3] + eps * d3[:, None] * direction
            return 0.5 * T * (w @ (al * np.sum(jerk**2, 1) + be * np.sum(acc**2, 1)))

        J0 = cost(0.0, np.zeros(3))
        assert pytest.approx(sol.cost, rel=1e-9) == J0
        for _ in range(4):
            direction = rng.normal(size=3)
            for eps in (1e-3, -1e-3, 0.1, -0.1):
                assert cost(eps, direction) > J0


def test_warm_start_finds_the_same_time():
    rng = np.random.default_rng(9)
    for _ in range(20):
        problem = random_problem(rng)
        cold = _solve(problem)
        for guess in (cold.t_f, cold.t_f * 0.9, cold.t_f * 1.2):
            warm = _solve(problem, warm_t_f=guess)
            assert abs(warm.t_f - cold.t_f) <= 1e-9
            assert warm.cost == pytest.approx(cold.cost, rel=1e-12)


def test_window_statuses():
    R = np.eye(3)
    up = FlightPrediction([0, 0, 1], [0, 0, 2.0], R, [0, 0, 0], gravity=0.0)
    status, _ = admissible_window(up.catch_target(0.0), 1e-3, 3.0, None)
    assert status == "no_admissible_time"
    late = FlightPrediction([0, 0, 1], [0, 0, 40.0], R, [0, 0, 0])  # apex after t_max = 3 s
    assert admissible_window(late.catch_target(0.0), 1e-3, 3.0, None)[0] == "no_admissible_time"
    toss = FlightPrediction([0, 0, 1], [0, 0, 3.0], R, [0, 0, 0])
    far = ((10.0, 0.0, 0.0), 0.5)
    assert admissible_window(toss.catch_target(0.0), 1e-3, 3.0, far)[0] == "unreachable"
    status, window = admissible_window(toss.catch_target(0.0), 1e-3, 3.0, None)
    assert status == "ok" and window[0][0] == pytest.approx(3.0 / 9.81)


def _random_translation_problems(n, seed):
    rng = np.random.default_rng(seed)
    bad = []
    for i in range(n):
        problem = random_problem(rng, workspace=bool(i % 4 == 0))
        ws = problem.workspace
        tool = problem.tool
        sol = solve_translation(
            problem.alpha, problem.beta, tool.p, tool.v, tool.a, _consts(problem),
            problem.t_min, problem.t_max, None if ws is None else (tuple(ws.center), ws.radius),
        )  # fmt: skip
        if sol.status != "ok":
            if sol.status not in ("no_admissible_time", "unreachable", "solver_failed"):
                bad.append((i, sol.status))
            continue
        T = sol.t_f
        D = sol.derivatives(np.array([0.0, T]), order=2)
        err = max(
            np.max(np.abs(D[0, 0] - tool.p)), np.max(np.abs(D[1, 0] - tool.v)),
            np.max(np.abs(D[2, 0] - tool.a)), np.max(np.abs(D[0, 1] - problem.catch_point(T))),
            np.max(np.abs(D[1, 1])), np.max(np.abs(D[2, 1])),
        )  # fmt: skip
        lo_ok = any(lo <= T <= hi for lo, hi in sol.window)
        stat = abs(sol.slope) * T / sol.cost
        interior_ok = sol.active_bound != "" or stat <= 1e-6
        if not (err <= 1e-9 and lo_ok and interior_ok and math.isfinite(sol.cost)):
            bad.append((i, err, stat, sol.active_bound))
    return bad


def test_random_translational_problems():
    """10,000 seeded problems: each is a verified success or an explicit status."""
    assert _random_translation_problems(10_000, seed=2026) == []


@pytest.mark.soak
def test_soak_translational_problems():
    """10^6 problems (TOSSCATCH_SOAK_N overrides): ``pytest -m soak tests/planning``."""
    n = int(os.environ.get("TOSSCATCH_SOAK_N", "1000000"))
    assert _random_translation_problems(n, seed=7) == []


def test_jet_matches_derivatives_in_both_regimes():
    rng = np.random.default_rng(12)
    regimes = set()
    for alpha in (0.9, 0.3, 0.02, 1e-3):
        problem = random_problem(rng)
        problem = CatchProblem(problem.tool, problem.flight, alpha, 1.0 - alpha, problem.l_h)
        sol = _solve(problem)
        regimes.add(sol.regime)
        for t in np.linspace(0.0, sol.t_f, 9):
            D = sol.derivatives(t, order=2)[:, 0]
            assert np.allclose(sol.jet(float(t)), D, rtol=1e-13, atol=1e-13)
    assert regimes == {0, 1}


def test_warm_start_at_a_window_end_finds_the_same_time():
    rng = np.random.default_rng(13)
    checked = 0
    while checked < 10:
        problem = random_problem(rng, workspace=True)
        ws = problem.workspace
        tool = problem.tool

        def solve(warm, problem=problem, ws=ws, tool=tool):
            return solve_translation(
                problem.alpha, problem.beta, tool.p, tool.v, tool.a, _consts(problem),
                problem.t_min, problem.t_max, (tuple(ws.center), ws.radius), warm_t_f=warm,
            )  # fmt: skip

        cold = solve(None)
        if cold.status != "ok" or cold.active_bound == "" or len(cold.window) != 1:
            continue
        outside = 0.95 if cold.active_bound == "lower" else 1.05  # the end moved
        for guess in (cold.t_f, cold.t_f * outside):
            warm = solve(guess)
            assert warm.t_f == cold.t_f and warm.active_bound == cold.active_bound
            assert warm.cost == pytest.approx(cold.cost, rel=1e-12)
            assert warm.evaluations < cold.evaluations
        checked += 1
