"""The catch plan: sampling, replanning, the flight adapter, input errors, random problems."""

from __future__ import annotations

import math
import os
import warnings

import numpy as np
import pinocchio as pin
import pytest
from catch_cases import random_problem

from tosscatch.bodies import Dough, DoughState, predict
from tosscatch.errors import PlanningError
from tosscatch.planning import (
    STATUSES,
    CatchPlan,
    CatchProblem,
    FlightPrediction,
    ToolState,
    Workspace,
    plan_catch,
)
from tosscatch.planning.catch.residuals import BC_TOL, ODE_TOL, STATIONARITY_TOL


def _problem(alpha=0.4, **kw):
    flight = FlightPrediction(
        [0.05, 0.0, 1.0], [0.1, -0.05, 3.0], pin.exp3(np.array([0.1, -0.05, 0.3])),
        [0.4, -0.2, 12.0], 9.81, 0.0023, 0.0045,
    )  # fmt: skip
    tool = ToolState(
        [0.0, 0.05, 0.9], [0.1, 0.2, 0.3], [1.0, -0.5, 0.2],
        pin.exp3(np.array([0.05, 0.1, -0.2])), [0.2, 0.1, -0.3], [0.5, 0.5, 0.1],
    )  # fmt: skip
    return CatchProblem(tool, flight, alpha, 1.0 - alpha, 0.03, **kw)


@pytest.fixture(scope="module")
def plan() -> CatchPlan:
    result = plan_catch(_problem())
    assert result.ok, result.residuals
    return result


def test_plan_meets_the_boundary_conditions(plan):
    problem = plan.problem
    for key in ("bc0_p", "bc0_v", "bc0_a", "bcf_p", "bcf_v", "bcf_a", "bc0_R", "bcf_normal"):
        assert plan.residuals[key] <= 1e-9, key
    for key in ("bc0_omega", "bc0_omega_dot", "bcf_omega", "bcf_omega_dot"):
        assert plan.residuals[key] <= 1e-9, key
    T_tool = plan.tool_pose_f
    T_dough = plan.dough_pose_f
    n = T_dough[:3, 2]
    assert np.allclose(T_tool[:3, 2], n, atol=1e-9)  # z-axes aligned
    assert np.allclose(T_tool[:3, 3], T_dough[:3, 3] - problem.l_h * n, atol=1e-9)
    assert problem.flight.v(plan.t_f)[2] < 0.0  # the dough descends at the catch
    end = plan.sample(plan.t_f)
    assert np.allclose(end.V_body, 0.0, atol=1e-9) and np.allclose(end.dV_body, 0.0, atol=1e-9)


def test_sample_at_zero_is_the_tool_state(plan):
    tool = plan.problem.tool
    s = plan.sample(0.0)
    assert np.allclose(s.T_world_tool[:3, :3], tool.R, atol=1e-12)
    assert np.allclose(s.T_world_tool[:3, 3], tool.p, atol=1e-12)
    v_body = tool.R.T @ tool.v
    assert np.allclose(s.V_body, np.concatenate([v_body, tool.omega]), atol=1e-12)
    dv = tool.R.T @ tool.a - np.cross(tool.omega, v_body)
    assert np.allclose(s.dV_body, np.concatenate([dv, tool.omega_dot]), atol=1e-12)


def test_tool_state_from_the_body_twist_is_the_world_derivative(plan):
    # ToolState.from_body_twist against central differences of the sampled world position
    h = 1e-5
    for t in np.linspace(0.05, plan.t_f - 0.05, 5):
        s0, sp, sm = plan.sample(t), plan.sample(t + h), plan.sample(t - h)
        tool = ToolState.from_body_twist(s0.T_world_tool, s0.V_body, s0.dV_body)
        p0, pp, pm = (s.T_world_tool[:3, 3] for s in (s0, sp, sm))
        assert np.allclose(tool.p, p0)
        assert np.allclose(tool.v, (pp - pm) / (2 * h), rtol=1e-6, atol=1e-6)
        assert np.allclose(tool.a, (pp - 2 * p0 + pm) / (h * h), rtol=1e-4, atol=1e-3)
        assert np.allclose(tool.omega, s0.V_body[3:]) and np.allclose(
            tool.R, s0.T_world_tool[:3, :3]
        )


def test_sampled_twist_is_the_derivative_of_the_sampled_pose(plan):
    # on the manifold: log(T(t)^-1 T(t + h)) / h -> V_body; (V(t + h) - V(t - h)) / 2h -> dV
    h = 1e-6
    for t in np.linspace(0.05, plan.t_f - 0.05, 7):
        s0, sp, sm = plan.sample(t), plan.sample(t + h), plan.sample(t - h)
        xi = pin.log6(pin.SE3(np.linalg.inv(sm.T_world_tool) @ sp.T_world_tool)).vector
        assert np.allclose(xi / (2 * h), s0.V_body, rtol=1e-6, atol=1e-6)
        assert np.allclose((sp.V_body - sm.V_body) / (2 * h), s0.dV_body, rtol=1e-5, atol=1e-5)


def test_residuals_are_small(plan):
    r = plan.residuals
    assert r["ode_translation"] <= 1e-12
    assert r["ode_rotation"] <= ODE_TOL
    assert r["stationarity"] <= STATIONARITY_TOL
    assert r["natural_yaw"] <= 1e-9
    assert plan.iterations["rotation_newton"] >= 1
    assert plan.cost_translation > 0 and plan.cost_rotation > 0


def test_replan_from_the_same_state_is_warm_and_identical(plan):
    again = plan.replan(plan.problem.flight, plan.problem.tool)
    assert again.ok
    assert abs(again.t_f - plan.t_f) <= 1e-12
    assert again.iterations["rotation_newton"] <= 2
    assert again.iterations["translation_evaluations"] < plan.iterations["translation_evaluations"]
    assert again.cost_rotation == pytest.approx(plan.cost_rotation, rel=1e-10)


def test_replan_along_the_plan_is_the_rest_of_the_plan(plan):
    # Bellman: from the planned state at t = d, with the flight shifted by d, the optimal plan
    # (free final time) is the remainder of this one
    d = 0.15
    flight = plan.problem.flight
    shifted = FlightPrediction(
        flight.p(d), flight.v(d), flight.R(d), flight.omega(d), flight.gravity,
        flight.inertia_xy, flight.inertia_z,
    )  # fmt: skip
    D = plan.translation.derivatives(d, order=2)[:, 0]
    X = plan.rotation.states(d)[0]
    tool = ToolState(D[0], D[1], D[2], plan.rotation.rotation(d)[0], X[0:3], X[3:6])
    cold = plan_catch(CatchProblem(tool, shifted, plan.problem.alpha, plan.problem.beta, 0.03))
    warm = plan.replan(shifted, tool, elapsed=d)
    for new in (cold, warm):
        assert new.ok
        assert new.t_f == pytest.approx(plan.t_f - d, abs=1e-8)
        for t in (0.0, 0.1, new.t_f):
            a, b = new.sample(t), plan.sample(t + d)
            assert np.allclose(a.T_world_tool, b.T_world_tool, atol=1e-7)
            assert np.allclose(a.V_body, b.V_body, atol=1e-6)


def test_from_dough_matches_the_bodies_prediction():
    dough = Dough(mass=0.4, radius=0.15, thickness=0.01)
    R0 = pin.exp3(np.array([0.2, -0.1, 0.4]))
    state = DoughState([0.0, 0.1, 1.0], [0.2, 0.0, 3.0], R0, [0.5, -0.3, 11.0], t=0.0)
    flight = FlightPrediction.from_dough(dough, state)
    for t in (0.0, 0.2, 0.55):
        ref = predict(dough, state, t)
        assert np.allclose(flight.p(t), ref.p, atol=1e-12)
        assert np.allclose(flight.v(t), ref.v, atol=1e-12)
        assert np.allclose(flight.R(t), ref.R, atol=1e-12)
        assert np.allclose(flight.omega(t), ref.omega, atol=1e-12)
        assert np.allclose(flight.normal(t), ref.R[:, 2], atol=1e-12)
        h = 1e-6
        fd = (predict(dough, state, t + h).R[:, 2] - predict(dough, state, t - h).R[:, 2]) / (2 * h)
        assert np.allclose(flight.normal_rate(t), fd, atol=1e-7)


def test_statuses_are_explicit():
    far = _problem(workspace=Workspace([5.0, 0.0, 0.0], 0.5))
    result = plan_catch(far)
    assert result.status == "unreachable" and math.isnan(result.t_f)
    with pytest.raises(PlanningError, match="plan"):
        result.sample(0.0)
    short = _problem(t_max=0.1)  # the dough still rises at 0.1 s
    assert plan_catch(short).status == "no_admissible_time"
    assert plan_catch(short).to_dict()["t_f"] is None


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"alpha": 0.0, "beta": 1.0}, "alpha"),
        ({"alpha": -0.1, "beta": 1.1}, "alpha"),
        ({"alpha": 0.3, "beta": 0.6}, "beta"),
        ({"l_h": -0.01}, "l_h"),
        ({"t_max": 0.0}, "t_max"),
        ({"alpha": math.nan}, "alpha"),
        ({"alpha": "0.5"}, "alpha"),
    ],
)
def test_bad_problem_fields(change, field):
    base = {"alpha": 0.4, "beta": 0.6, "l_h": 0.03}
    base.update(change)
    p = _problem()
    with pytest.raises(PlanningError) as info:
        CatchProblem(p.tool, p.flight, base["alpha"], base["beta"], base["l_h"],
                     t_max=base.get("t_max", 3.0))  # fmt: skip
    assert info.value.field == field


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"p": [0.0, 0.0]}, "tool.p"),
        ({"v": [0.0, math.inf, 0.0]}, "tool.v"),
        ({"a": [0.0, math.nan, 0.0]}, "tool.a"),
        ({"R": np.diag([1.0, 1.0, 1.1])}, "tool.R"),
        ({"R": np.diag([1.0, 1.0, -1.0])}, "tool.R"),
        ({"omega": ["x", 0.0, 0.0]}, "tool.omega"),
        ({"omega_dot": [0.0] * 4}, "tool.omega_dot"),
    ],
)
def test_bad_tool_state(kwargs, field):
    good = {"p": [0.0] * 3, "v": [0.0] * 3, "a": [0.0] * 3, "R": np.eye(3),
            "omega": [0.0] * 3, "omega_dot": [0.0] * 3}  # fmt: skip
    good.update(kwargs)
    with pytest.raises(PlanningError) as info:
        ToolState(**good)
    assert info.value.field == field


def test_sample_rejects_negative_time(plan):
    with pytest.raises(PlanningError, match="t: must be >= 0"):
        plan.sample(-0.1)
    rest = plan.sample(plan.t_f + 1.0)
    assert np.allclose(rest.T_world_tool, plan.tool_pose_f)


def _check_random(n: int, seed: int) -> tuple[list, dict]:
    rng = np.random.default_rng(seed)
    bad = []
    counts = dict.fromkeys(STATUSES, 0)
    for i in range(n):
        problem = random_problem(rng, workspace=bool(i % 5 == 0))
        result = plan_catch(problem)
        counts[result.status] += 1
        if result.status not in STATUSES:
            bad.append((i, result.status))
        if result.ok:
            r = result.residuals
            values = [*r.values(), result.t_f, result.cost_translation, result.cost_rotation]
            if not all(math.isfinite(v) for v in values):
                bad.append((i, "nan"))
            elif max(r["bcf_p"], r["bcf_normal"], r["bcf_omega"], r["bcf_v"]) > BC_TOL * 10:
                bad.append((i, "bc", dict(r)))
            elif r["ode_rotation"] > ODE_TOL or r["stationarity"] > STATIONARITY_TOL:
                bad.append((i, "residual", dict(r)))
    return bad, counts


def test_random_se3_problems():
    """1,000 seeded full SE(3) problems: a verified success or an explicit status each."""
    bad, counts = _check_random(1000, seed=31)
    assert bad == []
    assert counts["ok"] >= 900, counts  # the rest are explicit statuses


@pytest.mark.soak
def test_soak_se3_problems():
    """10^6 problems (TOSSCATCH_SOAK_SE3 overrides): ``pytest -m soak tests/planning``."""
    n = int(os.environ.get("TOSSCATCH_SOAK_SE3", "1000000"))
    bad, _ = _check_random(n, seed=32)
    assert bad == []


def test_failed_rotation_is_an_explicit_status_without_nan_warnings():
    # k T ~ 35: the rotational shooting cannot integrate; the plan reports it, its rotation
    # residuals are nan (nothing to recompute them from) and nothing divides by zero
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = plan_catch(_problem(alpha=3e-4))
        summary = result.to_dict()
    assert result.status == "outside_envelope"  # k T ~ 35 > ENVELOPE["kT"]
    assert "kT = " in result.rotation.envelope_violation
    assert summary["envelope_violation"] == result.rotation.envelope_violation
    assert not result.rotation.has_trajectory
    assert math.isnan(result.residuals["ode_rotation"])
    assert math.isnan(result.residuals["bcf_normal"])
    assert result.residuals["bcf_p"] <= 1e-9  # the translation is still verified
    assert summary["tool_pose_f"] is None
    with pytest.raises(PlanningError, match="plan"):
        result.sample(0.1)


def test_replan_along_the_plan_converges_at_once(plan):
    # the Bellman shift of the previous solution is the exact warm start of the remainder
    d = 0.1
    flight = plan.problem.flight
    shifted = FlightPrediction(
        flight.p(d), flight.v(d), flight.R(d), flight.omega(d), flight.gravity,
        flight.inertia_xy, flight.inertia_z,
    )  # fmt: skip
    D = plan.translation.derivatives(d, order=2)[:, 0]
    X = plan.rotation.states(d)[0]
    tool = ToolState(D[0], D[1], D[2], plan.rotation.rotation(d)[0], X[0:3], X[3:6])
    warm = plan.replan(shifted, tool, elapsed=d)
    assert warm.ok
    assert warm.iterations["rotation_newton"] <= 2
    assert warm.iterations["translation_evaluations"] <= 12
    assert warm.cost_rotation == pytest.approx(plan.cost_rotation - X[19], rel=1e-8)


def test_sample_matches_the_batch_evaluations(plan):
    for t in np.linspace(0.0, plan.t_f, 17)[:-1]:  # at t_f the tool rests (zero twist)
        s = plan.sample(float(t))
        D = plan.translation.derivatives(t, order=2)[:, 0]
        X = plan.rotation.states(t)[0]
        R = plan.rotation.rotation(t)[0]
        assert np.allclose(s.T_world_tool[:3, 3], D[0], rtol=1e-13, atol=1e-13)
        assert np.allclose(s.T_world_tool[:3, :3], R, rtol=1e-13, atol=1e-13)
        v_body = R.T @ D[1]
        assert np.allclose(s.V_body, np.concatenate([v_body, X[0:3]]), rtol=1e-12, atol=1e-12)
        dv = R.T @ D[2] - np.cross(X[0:3], v_body)
        assert np.allclose(s.dV_body, np.concatenate([dv, X[3:6]]), rtol=1e-12, atol=1e-12)
