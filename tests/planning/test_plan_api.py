"""The plan's API: array sampling, failure reasons, alpha alone, the frozen-inertia flight and
the active bound of t_f (checked against brute force over t_f)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize_scalar

from tosscatch.bodies import Dough, DoughState, SpinStretchShape
from tosscatch.errors import PlanningError
from tosscatch.planning import (
    CatchProblem,
    FlightPrediction,
    ToolState,
    Workspace,
    plan_catch,
    translation_cost,
)

# the release of the default pizza run, rounded (as benchmarks/bench_plan.py)
FLIGHT = FlightPrediction(
    p0=[0.3242, -0.2502, 1.6426],
    v0=[0.0209, -0.0193, 3.1336],
    R0=pin.exp3(np.array([0.0201, -0.0300, 0.2760])),
    omega0=[0.7498, -0.4988, 49.1739],
    gravity=9.81,
    inertia_xy=0.0022533,
    inertia_z=0.0045,
)
TOOL = ToolState(
    p=[0.3251, -0.2506, 1.6176],
    v=[0.0278, 0.0021, 3.1334],
    a=[1.4691, 3.7254, 0.1419],
    R=FLIGHT.R0,
    omega=[0.7498, -0.4988, 0.0],
    omega_dot=[0.0954, -0.0003, 0.0],
)
REACH = Workspace([0.0, -0.3, 1.55], 0.558)


def _problem(**kw) -> CatchProblem:
    return CatchProblem(TOOL, FLIGHT, 0.01, l_h=0.025, t_max=2.0, **kw)


def _cost(problem: CatchProblem, T: float) -> float:
    """J(T) of the translation by the closed form at a fixed T (brute-force reference)."""
    tool = problem.tool
    alpha, beta = problem.weights
    g, dg = problem.catch_point(T), problem.catch_velocity(T)
    return translation_cost(T, alpha, beta, tool.p, tool.v, tool.a, g, dg)[0]


def _brute_minimiser(problem: CatchProblem, lo: float, hi: float) -> float:
    """argmin of J on [lo, hi]: a grid of 2001 points, then a bounded scalar minimisation."""
    grid = np.linspace(lo, hi, 2001)
    costs = [_cost(problem, float(T)) for T in grid]
    i = int(np.argmin(costs))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    res = minimize_scalar(
        lambda T: _cost(problem, T), bounds=(a, b), method="bounded", options={"xatol": 1e-10}
    )
    return float(res.x)


@pytest.fixture(scope="module")
def plan():
    result = plan_catch(_problem(workspace=REACH))
    assert result.ok, result.reason
    return result


def test_sample_many_is_sample_at_each_time(plan):
    times = np.concatenate([np.linspace(0.0, plan.t_f, 23), [plan.t_f + 0.1, plan.t_f + 1.0]])
    many = plan.sample_many(times)
    assert many.p_world.shape == (25, 3) and many.R_world_tool.shape == (25, 3, 3)
    for i, t in enumerate(times):
        one = plan.sample(float(t))
        assert np.allclose(many.T_world_tool[i], one.T_world_tool, atol=1e-12), t
        assert np.allclose(many.V_body[i], one.V_body, atol=1e-10), t
        assert np.allclose(many.dV_body[i], one.dV_body, atol=1e-8), t
        R = one.T_world_tool[:3, :3]
        assert np.allclose(many.v_world[i], R @ one.V_body[:3], atol=1e-10)
        assert np.allclose(many.omega_body[i], one.V_body[3:], atol=1e-12)


def test_sampled_velocity_is_the_derivative_of_the_sampled_position(plan):
    h = 1e-6
    t = np.linspace(0.02, plan.t_f - 0.02, 9)
    s, sp, sm = plan.sample_many(t), plan.sample_many(t + h), plan.sample_many(t - h)
    assert np.allclose((sp.p_world - sm.p_world) / (2 * h), s.v_world, atol=1e-6)
    assert np.allclose((sp.v_world - sm.v_world) / (2 * h), s.a_world, atol=1e-4)


def test_a_failed_plan_says_why_and_cannot_be_sampled():
    # the dough rises until v_z / g = 0.319 s: with t_max = 0.2 s it never descends in time
    failed = plan_catch(CatchProblem(TOOL, FLIGHT, 0.01, l_h=0.025, t_max=0.2))
    assert failed.status == "no_admissible_time"
    r = failed.reason
    assert r is not None and r.check == "descends"
    assert r.value == pytest.approx(FLIGHT.v0[2] / FLIGHT.gravity) and r.tolerance == 0.2
    assert r.value > r.tolerance
    with pytest.raises(PlanningError, match=r"no_admissible_time.*descends only from"):
        failed.sample(0.0)
    with pytest.raises(PlanningError, match="cannot be sampled"):
        failed.sample_many([0.0, 0.1])
    assert failed.to_dict()["reason"]["check"] == "descends"


def test_unreachable_reports_the_closest_approach_against_brute_force():
    far = Workspace([3.0, 0.0, 1.5], 0.5)
    failed = plan_catch(_problem(workspace=far))
    assert failed.status == "unreachable"
    r = failed.reason
    assert r is not None and r.check == "workspace" and r.tolerance == 0.5
    # brute force: the catch point's distance from the centre while the dough descends
    lo = FLIGHT.v0[2] / FLIGHT.gravity
    dist = [
        np.linalg.norm(_problem().catch_point(t) - far.center) for t in np.linspace(lo, 2, 4001)
    ]
    assert r.value > r.tolerance
    assert r.value == pytest.approx(min(dist), rel=1e-4)


def test_alpha_alone_is_beta_one_minus_alpha(plan):
    explicit = plan_catch(CatchProblem(TOOL, FLIGHT, 0.01, 0.99, 0.025, REACH, t_max=2.0))
    assert explicit.t_f == plan.t_f and explicit.cost_rotation == plan.cost_rotation
    with pytest.raises(PlanningError, match=r"^beta: must be 1 - alpha"):
        CatchProblem(TOOL, FLIGHT, 0.01, 0.5, 0.025)


def test_from_state_freezes_the_inertia_of_a_changing_dough():
    state = DoughState(FLIGHT.p0, FLIGHT.v0, FLIGHT.R0, FLIGHT.omega0, t=0.1)
    rigid = Dough(0.4, 0.15, 0.01)
    ours, theirs = (
        FlightPrediction.from_state(state, rigid.inertia(0.1)),
        FlightPrediction.from_dough(rigid, state),
    )
    for name in ("p0", "v0", "R0", "omega0", "gravity", "inertia_xy", "inertia_z"):
        assert np.array_equal(getattr(ours, name), getattr(theirs, name)), name
    growing = Dough(0.4, shape=SpinStretchShape(r0=0.15, h0=0.01, r_inf=0.2))
    with pytest.raises(PlanningError, match="from_state"):
        FlightPrediction.from_dough(growing, state)
    frozen = FlightPrediction.from_state(state, growing.inertia(0.3), 9.81)
    a, c = growing.principal_inertia(0.3)
    assert (frozen.inertia_xy, frozen.inertia_z) == (a, c)
    assert np.array_equal(frozen.p(0.0), state.p) and np.allclose(frozen.R(0.0), state.R)
    with pytest.raises(PlanningError, match=r"^inertia_body: must be diagonal"):
        FlightPrediction.from_state(state, np.diag([1.0, 2.0, 3.0]))
    with pytest.raises(PlanningError, match=r"^inertia_body: must be a finite"):
        FlightPrediction.from_state(state, np.eye(2))


def test_t_f_on_the_reach_edge_reports_it_and_the_stationary_point(plan):
    bound = plan.t_f_bound
    lo, hi = plan.translation.window[0]
    assert bound.side == "lower" and bound.constraint == "workspace" and plan.t_f == lo
    # the reach ball's surface at t_f: |g(t_f) - c| = r
    assert np.linalg.norm(plan.problem.catch_point(plan.t_f) - REACH.center) == pytest.approx(
        REACH.radius, abs=1e-9
    )
    # brute force: J over the window is smallest at its lower edge, and J's stationary point on
    # [t_min, t_max] without the window's constraints is the reported one, earlier than t_f
    assert _brute_minimiser(plan.problem, lo, hi) == pytest.approx(lo, abs=1e-6)
    t_star = _brute_minimiser(plan.problem, plan.problem.t_min, plan.problem.t_max)
    assert bound.t_f_stationary == pytest.approx(t_star, abs=1e-6)
    assert bound.t_f_stationary < plan.t_f - 0.05


def test_without_the_reach_ball_t_f_is_stationary_and_bound_none():
    free = plan_catch(_problem())
    assert free.ok and free.t_f_bound.side == "none" and free.t_f_bound.constraint == ""
    lo, hi = free.translation.window[0]
    assert lo < free.t_f < hi
    assert free.t_f == pytest.approx(_brute_minimiser(free.problem, lo, hi), abs=1e-6)
    assert free.t_f_bound.t_f_stationary == free.t_f


def test_descent_and_t_max_edges_are_named():
    # thrown up slowly from far above the hand: J falls until after the apex, and with
    # t_max before J's stationary point the upper edge holds t_f
    tool = ToolState(
        [0.0, 0.0, 0.0], np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3)
    )  # fmt: skip
    flight = FlightPrediction([0.0, 0.0, 1.5], [0.0, 0.0, 0.5], np.eye(3), [0, 0, 5.0])
    late = plan_catch(CatchProblem(tool, flight, 0.5, t_max=0.2))
    assert late.ok, late.reason
    lo, hi = late.translation.window[0]
    assert lo == pytest.approx(0.5 / 9.81) and hi == 0.2
    assert late.t_f_bound.side == "upper" and late.t_f_bound.constraint == "t_max"
    assert _brute_minimiser(late.problem, lo, hi) == pytest.approx(hi, abs=1e-6)
    t_star = late.t_f_bound.t_f_stationary
    assert math.isnan(t_star) or t_star > hi
    # the tool waits at rest where the rising dough passes at t = 0.04 s: J(0.04) = 0 is J's
    # minimum, before the apex at 0.051 s; in [apex, 0.06 s] J rises, so the descent
    # constraint holds t_f at the apex
    rising = FlightPrediction([0.0, 0.0, 1.5], [1.0, 0.0, 0.5], np.eye(3), [0.0, 0.0, 5.0])
    waiting = ToolState(
        rising.p(0.04), np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3)
    )  # fmt: skip
    early = plan_catch(CatchProblem(waiting, rising, 0.5, t_max=0.06))
    assert early.ok, early.reason
    bound = early.t_f_bound
    assert bound.side == "lower" and bound.constraint == "descends"
    assert early.t_f == pytest.approx(0.5 / 9.81)
    lo, hi = early.translation.window[0]
    assert _brute_minimiser(early.problem, lo, hi) == pytest.approx(lo, abs=1e-6)
    t_star = _brute_minimiser(early.problem, early.problem.t_min, hi)
    assert t_star == pytest.approx(0.04, abs=1e-6)
    assert bound.t_f_stationary == pytest.approx(t_star, abs=1e-6)
