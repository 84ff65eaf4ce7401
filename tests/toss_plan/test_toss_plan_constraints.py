"""The plan's friction, limits and release, each recomputed independently of the planner."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog
from toss_plan_support import make_problem

from tosscatch.errors import PlanningError
from tosscatch.planning.toss import plan_toss


def _polygon_feasible(grasp, F_o, mu, gamma, sides, inscribed) -> bool:
    """LP feasibility with N-gon friction discs (inscribed: needs at least the exact mu)."""
    k = grasp.k
    c = math.cos(math.pi / sides) if inscribed else 1.0
    rows = []
    for i in range(k):
        for a in 2 * np.pi * np.arange(sides) / sides:
            r = np.zeros(4 * k)
            r[4 * i : 4 * i + 3] = [math.cos(a), math.sin(a), -c * mu]
            rows.append(r)
        for sign in (1.0, -1.0):
            r = np.zeros(4 * k)
            r[4 * i + 2], r[4 * i + 3] = -gamma, sign
            rows.append(r)
    bounds = [(None, None), (None, None), (0.0, None), (None, None)] * k
    res = linprog(np.zeros(4 * k), A_ub=np.array(rows), b_ub=np.zeros(len(rows)), A_eq=grasp.D.T,
                  b_eq=F_o, bounds=bounds, method="highs")  # fmt: skip
    return res.status == 0


def test_mu_required_is_bracketed_by_polyhedral_cones(problem, plan) -> None:
    """Inscribed 64-gons at mu_required (1 + 1e-5) / cos(pi/64) hold every sample (checked on
    every third); circumscribed 256-gons at 0.999 mu_required fail at some sample: the exact
    requirement lies within 0.1 % below mu_required."""
    mu, sides = plan.mu_required, 64
    grasp, gamma, F = problem.grasp, problem.torsional_friction, plan.toss.F_o
    above = mu * (1.0 + 1e-5) / math.cos(math.pi / sides)
    assert all(_polygon_feasible(grasp, f, above, gamma, sides, True) for f in F[::3])
    # a circumscribed 256-gon needs at least cos(pi/256) = 0.99992 of the exact mu
    below = mu * (1.0 - 1e-3)
    assert not all(_polygon_feasible(grasp, f, below, gamma, 256, False) for f in F)


def test_limit_usage_recomputed_from_the_joint_samples(problem, plan) -> None:
    robot = problem.robot
    q = np.vstack((plan.toss.q, plan.brake.q))
    qd = np.vstack((plan.toss.qdot, plan.brake.qdot))
    tau = np.vstack((plan.toss.tau, plan.brake.tau))
    lo, hi = robot.joint_limits
    finite = np.isfinite(lo)
    pos = np.zeros(robot.n)
    l, u = lo[finite], hi[finite]
    pos[finite] = np.max(np.abs(q[:, finite] - 0.5 * (l + u)) / (0.5 * (u - l)), axis=0)
    np.testing.assert_allclose(plan.limit_usage.position, pos, rtol=1e-12)
    np.testing.assert_allclose(
        plan.limit_usage.velocity, np.max(np.abs(qd) / robot.velocity_limits, axis=0), rtol=1e-12
    )
    np.testing.assert_allclose(
        plan.limit_usage.torque, np.max(np.abs(tau) / robot.torque_limits, axis=0), rtol=1e-12
    )
    assert plan.status == "ok" and plan.limit_usage.within


def test_brake_falls_faster_than_gravity_by_the_margin(problem, plan) -> None:
    """Second differences of the dough-frame positions from forward kinematics."""
    B = plan.brake
    p = np.array([problem.robot.fk(q) @ problem.grasp.g_to for q in B.q])[:, :3, 3]
    dt = B.t[1] - B.t[0]
    a = (p[2:] - 2 * p[1:-1] + p[:-2]) / dt**2
    n = plan.release_state.R[:, 2]
    a_n = a[: int(0.9 * len(a))] @ n  # the brake's last samples meet its end at rest
    bound = -(1.0 + problem.brake_margin) * problem.gravity
    assert np.max(a_n) < bound * (1.0 - 1e-3)
    assert plan.release.hand_normal_acceleration == pytest.approx(bound, rel=1e-6)
    assert plan.release.min_clearance_after_release > 0.0
    # the gap opens at least as margin g s^2 / 2 along the normal, minus the dough's wobble
    s = problem.finger_opening_time
    assert plan.release.clearance_at_fingers_open > 0.0
    assert plan.release.clearance_at_fingers_open < problem.brake_margin * problem.gravity * s**2


def test_peak_dough_acceleration_from_finite_differences(plan) -> None:
    T = plan.toss
    v = np.einsum("nij,nj->ni", T.g_so[:, :3, :3], T.V_so[:, :3])
    a = np.gradient(v, T.t, axis=0)
    assert plan.peak_dough_acceleration == pytest.approx(
        np.max(np.linalg.norm(a, axis=1)), rel=2e-2
    )


def test_the_paper_target_is_beyond_rodyman_joint_speeds() -> None:
    plan = plan_toss(make_problem(0.5, 5.0, rate=200.0, search_samples=30))
    assert plan.status == "limits_exceeded" and plan.limiting == "velocity"
    assert plan.usage["velocity"] > 1.0


@pytest.mark.parametrize(
    ("field", "options"),
    [("mu", {"mu": -1.0}), ("rate", {"rate": 5.0}), ("spin_bounds", {"spin_bounds": (2.0, 1.0)})],
)
def test_bad_input_names_the_field(field, options) -> None:
    with pytest.raises(PlanningError, match=field):
        make_problem(0.02, 0.5, **options)


def test_usage_series_peaks_are_the_limit_usage_and_bound_friction(problem, plan) -> None:
    from tosscatch.planning.toss import friction_use_over_time, limit_usage_over_time

    T = plan.toss
    series = limit_usage_over_time(problem.robot, T.q, T.qdot, T.tau)
    own = plan.limit_usage  # over the toss and the brake: the toss alone peaks no higher
    for kind in ("position", "velocity", "torque"):
        assert np.max(series[kind]) <= np.max(getattr(own, kind)) * (1 + 1e-12)
    friction = friction_use_over_time(problem.grasp, T.F_o, problem.mu, problem.torsional_friction)
    # one distribution of forces: never below the exact requirement at the worst sample
    assert np.max(friction) >= plan.mu_required / problem.mu * (1 - 1e-6)
