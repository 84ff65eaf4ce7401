"""The matched catch (at t_f the palm moves with the dough) and the approach's clearance.

The translation's closed form (cost, transversality) is checked against an independent
fixed-T solution (a 6x6 linear solve in ``{1, t, t^2, t^3, cosh kt, sinh kt}`` and Gauss
quadrature of the integrand), its slope against finite differences of that, and t_f against
brute-force minimisation of it; the rotation's end spin against ``solve_bvp``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
from catch_cases import random_problem
from numpy.polynomial.legendre import leggauss
from scipy.optimize import minimize_scalar
from test_plan_api import FLIGHT, REACH, TOOL

from tosscatch.errors import PlanningError
from tosscatch.planning import (
    CatchProblem,
    RotationProblem,
    ToolState,
    plan_catch,
    translation_cost,
)
from tosscatch.planning.catch import Approach, solve_rotation, solve_rotation_bvp
from tosscatch.planning.catch import plan as plan_module

NODES, WEIGHTS = leggauss(48)


def _target(problem: CatchProblem, T: float) -> tuple[np.ndarray, ...]:
    """g, g', g'', g''' (3,) from the prediction's own methods (not the planner's constants)."""
    f = problem.flight
    omega = f.precession
    n3 = np.cross(omega, f.normal_acceleration(T))
    dddg = -problem.l_h * n3
    return problem.catch_point(T), problem.catch_velocity(T), problem.catch_acceleration(T), dddg


def _basis(t: float, k: float, j: int) -> np.ndarray:
    """j-th derivative of {1, t, t^2, t^3, cosh kt, sinh kt} at t (6,)."""
    poly = [1.0, t, t * t, t**3]
    for _ in range(j):
        poly = [0.0, poly[0], 2.0 * poly[1], 3.0 * poly[2]]
    ch, sh = math.cosh(k * t), math.sinh(k * t)
    b4, b5 = (ch, sh) if j % 2 == 0 else (sh, ch)
    return np.array([*poly, k**j * b4, k**j * b5])


def reference_cost(problem: CatchProblem, T: float) -> float:
    """J(T) of the matched end by a linear solve per axis and Gauss quadrature."""
    alpha, beta = problem.weights
    k = math.sqrt(beta / alpha)
    tool = problem.tool
    g, dg, ddg, _ = _target(problem, T)
    A = np.array([_basis(0.0, k, j) for j in range(3)] + [_basis(T, k, j) for j in range(3)])
    rhs = np.stack([tool.p, tool.v, tool.a, g, dg, ddg])  # (6, 3)
    C = np.linalg.solve(A, rhs)  # (6, 3) coefficients per axis
    t = 0.5 * T * (NODES + 1.0)
    J = 0.0
    for ti, wi in zip(t, WEIGHTS, strict=True):
        p2, p3 = _basis(ti, k, 2) @ C, _basis(ti, k, 3) @ C
        J += wi * (alpha * p3 @ p3 + beta * p2 @ p2)
    return 0.5 * T * J


def _closed_form(problem: CatchProblem, T: float) -> tuple[float, float]:
    alpha, beta = problem.weights
    tool = problem.tool
    g, dg, ddg, dddg = _target(problem, T)
    return translation_cost(T, alpha, beta, tool.p, tool.v, tool.a, g, dg, ddg, dddg, "matched")


def _matched(**kw) -> CatchProblem:
    return CatchProblem(TOOL, FLIGHT, 0.01, l_h=0.025, t_max=2.0, mode="matched", **kw)


def test_closed_form_cost_and_slope_against_quadrature_and_finite_differences():
    rng = np.random.default_rng(14)
    problems = [_matched()] + [
        CatchProblem(p.tool, p.flight, min(max(p.alpha, 0.02), 0.5), l_h=p.l_h, mode="matched")
        for p in (random_problem(rng) for _ in range(6))
    ]
    for problem in problems:
        for T in (0.25, 0.4, 0.6):
            J, slope = _closed_form(problem, T)
            J_ref = reference_cost(problem, T)
            assert pytest.approx(J_ref, rel=1e-8) == J, T
            # (alpha <= 0.5 keeps the reference's 6x6 system well conditioned: cosh, sinh
            # are close to a cubic for small k T)
            h = 1e-4 * T
            J_at = [reference_cost(problem, T + m * h) for m in (-2, -1, 1, 2)]
            fd = (8 * (J_at[2] - J_at[1]) - (J_at[3] - J_at[0])) / (12 * h)  # 4th order
            assert slope == pytest.approx(fd, rel=1e-5, abs=1e-6 * abs(J)), T


def test_stop_formula_is_not_the_matched_slope():
    # the matched slope differs from the stop mode's: the test above can tell them apart
    problem = _matched()
    alpha, beta = problem.weights
    tool, T = problem.tool, 0.4
    g, dg, _, _ = _target(problem, T)
    _, stop_slope = translation_cost(T, alpha, beta, tool.p, tool.v, tool.a, g, dg)
    h = 1e-5
    fd = (reference_cost(problem, T + h) - reference_cost(problem, T - h)) / (2 * h)
    assert abs(stop_slope - fd) > 1e-2 * abs(fd)


def _brute(problem: CatchProblem, lo: float, hi: float) -> float:
    grid = np.linspace(lo, hi, 801)
    costs = [reference_cost(problem, float(T)) for T in grid]
    i = int(np.argmin(costs))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    res = minimize_scalar(
        lambda T: reference_cost(problem, T), bounds=(a, b), method="bounded",
        options={"xatol": 1e-10},
    )  # fmt: skip
    return float(res.x)


@pytest.mark.parametrize("workspace", [None, REACH])
def test_t_f_is_the_brute_force_minimiser_and_the_palm_moves_with_the_dough(workspace):
    plan = plan_catch(_matched(workspace=workspace))
    assert plan.ok, plan.reason
    lo, hi = plan.translation.window[0]
    assert plan.t_f == pytest.approx(_brute(plan.problem, lo, hi), abs=1e-6)
    if plan.t_f_bound.side == "none":
        assert abs(_closed_form(plan.problem, plan.t_f)[1]) <= 1e-8 * plan.cost_translation
    # the end relative motion, recomputed here from the samples and the prediction
    end = plan.sample(plan.t_f)
    R = end.T_world_tool[:3, :3]
    g, dg, ddg, _ = _target(plan.problem, plan.t_f)
    assert np.allclose(end.T_world_tool[:3, 3], g, atol=1e-9)
    assert np.allclose(R @ end.V_body[:3], dg, atol=1e-9)
    assert np.linalg.norm(plan.end_relative_velocity) <= 1e-9
    n = plan.problem.flight.normal(plan.t_f)
    spin_dough = float(plan.problem.flight.omega(plan.t_f)[2])
    assert float(R @ end.V_body[3:] @ n) == pytest.approx(spin_dough, abs=1e-9)
    assert abs(plan.end_relative_spin) <= 1e-9
    assert np.allclose(R[:, 2], n, atol=1e-9)
    # velocity and acceleration of the samples against finite differences at the end
    h = 1e-6
    a, b = plan.sample(plan.t_f - 2 * h), plan.sample(plan.t_f - h)
    acc = (end.T_world_tool[:3, 3] - 2 * b.T_world_tool[:3, 3] + a.T_world_tool[:3, 3]) / h**2
    assert np.allclose(acc, ddg, atol=1e-3)
    with pytest.raises(PlanningError, match=r"^t: must be <= t_f"):
        plan.sample(plan.t_f + 0.01)
    assert plan.to_dict()["mode"] == "matched"


def test_the_stop_plan_meets_the_dough_moving():
    stop = plan_catch(CatchProblem(TOOL, FLIGHT, 0.01, l_h=0.025, t_max=2.0, workspace=REACH))
    g_dot = stop.problem.catch_velocity(stop.t_f)
    assert np.allclose(stop.end_relative_velocity, -g_dot, atol=1e-9)
    assert np.linalg.norm(g_dot) > 1.0
    assert stop.end_relative_spin == pytest.approx(-float(FLIGHT.omega(stop.t_f)[2]), abs=1e-9)


def test_matched_rotation_agrees_with_solve_bvp():
    plan = plan_catch(_matched())
    tool = plan.problem.tool
    n, s = FLIGHT.normal(plan.t_f), float(FLIGHT.omega(plan.t_f)[2])
    problem = RotationProblem(tool.R, tool.omega, tool.omega_dot, n, plan.t_f, 0.01, 0.99, s)
    ours = solve_rotation(problem)
    ok, ref = solve_rotation_bvp(problem, tol=1e-6)
    assert ours.status == "ok" and ok
    T = plan.t_f
    X = ours.states(np.array([0.0, T]))
    assert np.allclose(X[1, 0:3], [0.0, 0.0, s], atol=1e-8)
    # the same solution: the conserved vector m(0) and the end states of both solvers
    assert np.allclose(ref.sol(0.0)[12:15], X[0, 12:15], rtol=1e-4, atol=1e-4 * s)
    assert np.allclose(ref.sol(T)[0:6], X[1, 0:6], atol=1e-4)
    assert plan.residuals["natural_yaw"] <= 1e-9


# -- the approach without collision ------------------------------------------------------

PHI = np.deg2rad([90.0, 210.0, 330.0])
# three fingertips 0.09 m from the palm's centre, 0.02 m above the tool origin (l_h - h / 2:
# at the catch they touch the dough's lower face), as the pizza scenario's fingers
TIPS = np.stack([0.09 * np.cos(PHI), 0.09 * np.sin(PHI), np.full(3, 0.02)], axis=1)
APPROACH = Approach(TIPS, palm_radius=0.05, dough_radius=0.15, dough_thickness=0.01, margin=0.005)


def _rising_tool(dz: float, dv: float) -> ToolState:
    """The tool dz [m] below the dough's centre, rising dv [m/s] faster than it, at rest
    otherwise: braking to the catch, it overshoots towards the dough."""
    z = np.zeros(3)
    up = np.array([0.0, 0.0, 1.0])
    return ToolState(FLIGHT.p0 + dz * up, FLIGHT.v0 + dv * up, z, FLIGHT.R0, z, z)


def reference_clearance(
    plan, t_end: float, n: int = 201, tips: np.ndarray = TIPS, t_start: float = 0.0
) -> float:
    """The least clearance of the fingertips and palm (centre, 12 rim points) below the lower
    face along the normal while under the disc, by a plain loop over plan samples."""
    phi = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)
    palm = [np.zeros(3)] + [0.05 * np.array([np.cos(a), np.sin(a), 0.0]) for a in phi]
    points = [*tips, *palm]
    least = math.inf
    for t in np.linspace(t_start, t_end, n):
        T_tool = plan.sample(float(t)).T_world_tool
        c, n_dough = FLIGHT.p(float(t)), FLIGHT.normal(float(t))
        for x in points:
            p = T_tool[:3, :3] @ x + T_tool[:3, 3]
            along = n_dough @ (c - p)
            if np.linalg.norm((c - p) - along * n_dough) <= 0.15:
                least = min(least, along - 0.005)
    return least


def _fixed(problem: CatchProblem, T: float, side: str):
    target = problem.flight.catch_target(problem.l_h)
    return plan_module._solve(problem, target, None, 0.0, (T, side))


def test_a_colliding_approach_is_moved_to_the_earliest_clear_catch_time():
    problem = CatchProblem(_rising_tool(-0.06, 0.1), FLIGHT, 0.01, l_h=0.025, t_max=1.0)
    free = plan_catch(problem)
    assert free.ok and free.t_f_bound.side == "none"
    t_star = free.t_f
    assert reference_clearance(free, t_star - 0.02) < APPROACH.margin  # it collides there
    clear = plan_catch(replace(problem, approach=APPROACH))
    assert clear.ok, clear.reason
    assert clear.t_f > t_star
    assert clear.t_f_bound.side == "lower" and clear.t_f_bound.constraint == "clearance"
    assert clear.t_f_bound.t_f_stationary == pytest.approx(t_star, abs=1e-9)
    ours = reference_clearance(clear, clear.t_f - 0.02)
    assert clear.clearance is not None and clear.clearance.minimum >= APPROACH.margin
    assert ours >= APPROACH.margin - 2e-4  # (the reference's denser sampling)
    # brute force over t_f: on a grid after t_star the least J among the catch times whose
    # approach keeps the margin is the grid point just after the planner's t_f (J grows)
    grid = np.linspace(t_star + 1e-3, t_star + 0.15, 40)
    plans = [_fixed(problem, float(T), "lower") for T in grid]
    keeps = [reference_clearance(p, float(T) - 0.02, 101) >= APPROACH.margin for p, T in
             zip(plans, grid, strict=True)]  # fmt: skip
    costs = [p.cost_translation for p in plans]
    assert all(b > a for a, b in itertools.pairwise(costs))
    first = int(np.argmax(keeps))
    assert keeps[first] and not any(keeps[:first])
    assert grid[first - 1] <= clear.t_f <= grid[first] + 1e-9


def test_an_approach_that_collides_at_every_catch_time_says_so():
    problem = CatchProblem(
        _rising_tool(-0.04, 0.2), FLIGHT, 0.01, l_h=0.025, t_max=1.0, approach=APPROACH
    )
    plan = plan_catch(problem)
    assert plan.status == "approach_collides" and not plan.ok
    assert plan.reason is not None and plan.reason.check == "clearance"
    assert plan.reason.value < plan.reason.tolerance == APPROACH.margin
    with pytest.raises(PlanningError, match="approach_collides"):
        plan.sample(0.0)
    # brute force: no catch time on a grid of the window keeps the margin
    lo, hi = plan.translation.window[0]
    for T in np.linspace(lo, hi, 12):
        p = _fixed(replace(problem, approach=None), float(T), "lower" if plan.t_f < T else "upper")
        if p.ok:
            assert reference_clearance(p, float(T) - 0.02, 101) < APPROACH.margin, T


def test_a_clear_approach_keeps_the_optimal_catch_time():
    problem = CatchProblem(_rising_tool(-0.06, 0.1), FLIGHT, 0.01, l_h=0.025, t_max=1.0)
    far = Approach(TIPS - [0.0, 0.0, 0.05], 0.05, 0.15, 0.01, margin=0.005)  # fingers low
    plan = plan_catch(replace(problem, approach=far))
    assert plan.ok and plan.t_f == plan_catch(problem).t_f
    assert plan.clearance is not None and plan.clearance.ok
    assert plan.clearance.minimum == pytest.approx(
        reference_clearance(plan, plan.t_f - 0.02, 101, far.fingertips_tool), abs=2e-4
    )


def test_matched_replan_along_the_plan_is_the_rest_of_the_plan():
    # Bellman: from the planned state at t = d with the flight shifted by d, the optimal plan
    # (free final time, same end conditions) is the remainder of this one, cold or warm
    plan = plan_catch(_matched())
    d = 0.1
    f = plan.problem.flight
    shifted = type(f)(f.p(d), f.v(d), f.R(d), f.omega(d), f.gravity, f.inertia_xy, f.inertia_z)
    s = plan.sample(d)
    tool = ToolState.from_body_twist(s.T_world_tool, s.V_body, s.dV_body)
    cold = plan_catch(replace(plan.problem, flight=shifted, tool=tool))
    warm = plan.replan(shifted, tool, elapsed=d)
    for new in (cold, warm):
        assert new.ok, new.reason
        assert new.t_f == pytest.approx(plan.t_f - d, abs=1e-8)
        for t in (0.0, 0.1, new.t_f):
            a, b = new.sample(t), plan.sample(t + d)
            assert np.allclose(a.T_world_tool, b.T_world_tool, atol=1e-7)
            assert np.allclose(a.V_body, b.V_body, atol=1e-6)
    assert warm.iterations["rotation_newton"] <= 2


def test_mode_is_validated():
    with pytest.raises(PlanningError, match=r"^mode: must be one of \['stop', 'matched'\]"):
        CatchProblem(TOOL, FLIGHT, 0.01, mode="soft")  # type: ignore[arg-type]


def test_the_first_seconds_can_be_left_out_of_the_check():
    # a release: the fingers start on the dough's lower face (clearance 0 at t = 0) and leave it
    z = np.zeros(3)
    tool = ToolState(FLIGHT.p0 - 0.025 * FLIGHT.normal(0.0), FLIGHT.v0, z, FLIGHT.R0, z, z)
    problem = CatchProblem(tool, FLIGHT, 0.01, l_h=0.025, t_max=1.0)
    plan = plan_catch(problem)
    assert reference_clearance(plan, 0.0, 2) == pytest.approx(0.0, abs=1e-9)
    later = replace(APPROACH, start_window=0.05)
    checked = plan_catch(replace(problem, approach=later))
    assert checked.clearance is not None and checked.clearance.time >= 0.05
    ref = reference_clearance(plan, plan.t_f - 0.02, 101, TIPS, 0.05)
    assert checked.clearance.minimum == pytest.approx(ref, abs=2e-4)
    # a tool that leaves with the dough and brakes to the catch point rises into it: as in
    # the pizza run, no catch time keeps this hand clear
    assert ref < 0.0 and checked.status == "approach_collides"
