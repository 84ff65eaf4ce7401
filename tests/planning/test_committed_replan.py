"""A committed catch time (``CatchPlan.replan(..., t_f_mode="fixed")``) and why it is needed.

The fixed-time re-solve from a state on the plan must be the rest of the plan, and agree with
the free re-solve there (Bellman); the free re-solve's hopping comes from the ripples of the
matched J(T), whose local minima are one precession period of the dough's normal apart
(checked on the independent reference cost, a linear solve plus quadrature).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_matched_catch import _matched, reference_cost

from tosscatch.errors import PlanningError
from tosscatch.planning import FlightPrediction, ToolState, plan_catch


def _shifted(f: FlightPrediction, d: float, dv: float = 0.0) -> FlightPrediction:
    """The flight ``d`` seconds on (its t = 0 moved to d), its velocity changed by ``dv`` [m/s]
    along z."""
    v = f.v(d) + np.array([0.0, 0.0, dv])
    return FlightPrediction(f.p(d), v, f.R(d), f.omega(d), f.gravity, f.inertia_xy, f.inertia_z)


def _state_at(plan, d: float) -> ToolState:
    s = plan.sample(d)
    return ToolState.from_body_twist(s.T_world_tool, s.V_body, s.dV_body)


def test_a_committed_replan_along_the_plan_is_the_rest_of_the_plan():
    plan = plan_catch(_matched())
    assert plan.ok, plan.reason
    d = 0.1
    flight, tool = _shifted(plan.problem.flight, d), _state_at(plan, d)
    fixed = plan.replan(flight, tool, elapsed=d, t_f_mode="fixed")
    free = plan.replan(flight, tool, elapsed=d, t_f_mode="free")
    assert fixed.ok and free.ok, (fixed.reason, free.reason)
    assert fixed.translation.active_bound == "fixed"
    assert fixed.t_f == pytest.approx(plan.t_f - d, abs=1e-12)
    assert free.t_f == pytest.approx(plan.t_f - d, abs=1e-8)
    for t in np.linspace(0.0, fixed.t_f, 7):
        a, b, c = fixed.sample(t), free.sample(t), plan.sample(t + d)
        for x in (a, b):
            assert np.allclose(x.T_world_tool, c.T_world_tool, atol=1e-7)
            assert np.allclose(x.V_body, c.V_body, atol=1e-6)
            assert np.allclose(x.dV_body, c.dV_body, atol=1e-4)
    assert fixed.t_f_bound == plan.t_f_bound  # the bound of the plan that chose the time


def test_a_committed_replan_keeps_the_time_and_meets_the_new_end_conditions():
    plan = plan_catch(_matched())
    d = 0.1
    flight = _shifted(plan.problem.flight, d, dv=-0.05)  # a changed estimate of the fall
    fixed = plan.replan(flight, _state_at(plan, d), elapsed=d, t_f_mode="fixed")
    assert fixed.ok, fixed.reason
    assert fixed.t_f == plan.t_f - d
    # the end conditions of the new prediction, recomputed from the prediction itself
    end = fixed.sample(fixed.t_f)
    p_catch = fixed.problem.catch_point(fixed.t_f)
    assert np.allclose(end.T_world_tool[:3, 3], p_catch, atol=1e-9)
    v_tool = end.T_world_tool[:3, :3] @ end.V_body[:3]
    assert np.allclose(v_tool, fixed.problem.catch_velocity(fixed.t_f), atol=1e-8)


def test_an_inadmissible_committed_time_falls_back_to_the_free_solve():
    plan = plan_catch(_matched())
    d = plan.t_f + 0.05  # the committed time is in the past
    flight = _shifted(plan.problem.flight, 0.2)
    tool = _state_at(plan, 0.2)
    fixed = plan.replan(flight, tool, elapsed=d, t_f_mode="fixed")
    free = plan.replan(flight, tool, elapsed=d, t_f_mode="free")
    assert fixed.t_f == free.t_f and fixed.translation.active_bound != "fixed"


def test_t_f_mode_is_validated():
    plan = plan_catch(_matched())
    with pytest.raises(PlanningError, match=r"^t_f_mode: must be 'free' or 'fixed'"):
        plan.replan(plan.problem.flight, plan.problem.tool, t_f_mode="committed")


def test_the_matched_cost_ripples_with_the_precession_of_the_normal():
    # why a free re-solve hops: J(T)'s local minima are one precession period 2 pi / |Omega|
    # apart (the normal, and with it the matched end acceleration g'' = -gamma e3 - l_h n'',
    # turns with the precession), on the independent reference cost
    problem = _matched()
    period = 2.0 * math.pi / float(np.linalg.norm(problem.flight.precession))
    times = np.linspace(0.3, 0.9, 1201)
    cost = np.array([reference_cost(problem, T) for T in times])
    step = np.diff(cost)
    minima = times[1:-1][(step[:-1] < 0.0) & (step[1:] >= 0.0)]
    assert len(minima) >= 4
    # (J's trend shifts each minimum a little towards the descending side: 0.060-0.0625 s)
    assert np.mean(np.diff(minima)) == pytest.approx(period, rel=0.05)
    assert np.allclose(np.diff(minima), period, rtol=0.1)
    # and the ripple is shallow: neighbouring minima differ by a few per cent of J
    values = np.array([reference_cost(problem, T) for T in minima])
    assert np.max(np.abs(np.diff(values)) / values[1:]) < 0.1
