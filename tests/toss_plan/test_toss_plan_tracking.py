"""The plan executed on the arm + grasp DAE at 1 kHz with the toss law's feed-forward."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.control.toss import TossController
from tosscatch.grasp import GraspedSystem, min_friction_along
from tosscatch.planning.toss import track_plan

K_D = 95.0 * np.eye(6)  # [1/s] the paper's gain
RELEASE_TOLERANCE = 0.025  # [m/s, rad/s] the toss's existing release tolerance


@pytest.fixture(scope="module")
def executed(problem, plan):
    return track_plan(problem, plan, TossController(K_D, problem.V_release))


def test_tracked_dough_reaches_the_release_twist(executed) -> None:
    assert executed.status == "ok"
    assert executed.release_twist_error < RELEASE_TOLERANCE


def test_friction_on_the_executed_ticks(problem, plan, executed) -> None:
    """Unsorted, straight from the logged wrenches: the order must not change the answer."""
    req = min_friction_along(problem.grasp, executed.F_o, problem.torsional_friction)
    assert req.mu == pytest.approx(executed.mu_required, rel=1e-5)
    assert executed.mu_required <= problem.mu
    assert executed.mu_required == pytest.approx(plan.mu_required, rel=0.02)


def test_executed_limit_usage_from_the_logged_joint_states(problem, executed) -> None:
    r = problem.robot
    np.testing.assert_allclose(
        executed.limit_usage.velocity, np.max(np.abs(executed.qdot) / r.velocity_limits, axis=0)
    )
    np.testing.assert_allclose(
        executed.limit_usage.torque, np.max(np.abs(executed.tau) / r.torque_limits, axis=0)
    )
    assert executed.limit_usage.within


def test_feed_forward_law_gives_the_planned_error_dynamics(problem, plan) -> None:
    """Eq. (15) with feed-forward through the KKT system: Vdot = Vdot_d - K_d (V - V_d), and
    the command is the torque nearest the reference among those that realise it."""
    system = GraspedSystem(problem.robot, problem.dough, problem.grasp, problem.gravity)
    rng = np.random.default_rng(3)
    T = plan.toss
    i = len(T.t) // 2
    state = system.initial_state(T.q[i], T.qdot[i] + 0.05 * rng.normal(size=7))
    terms = system.terms(state)
    V_d, Vdot_d = T.V_so[i], T.Vdot_so[i]
    tau_ref = rng.normal(size=7)
    cmd = TossController(K_D, problem.V_release).command(
        terms, state.V_so, V_d=V_d, Vdot_d=Vdot_d, tau_ref=tau_ref
    )
    Vdot = system.solve(terms, cmd.tau).Vdot[:6]
    np.testing.assert_allclose(
        Vdot, Vdot_d - K_D @ (state.V_so - V_d), atol=1e-7 * (1 + np.abs(Vdot_d).max())
    )
    other = TossController(K_D, problem.V_release).command(
        terms, state.V_so, V_d=V_d, Vdot_d=Vdot_d
    )
    np.testing.assert_allclose(
        system.solve(terms, other.tau).Vdot[:6], Vdot, atol=1e-7 * (1 + np.abs(Vdot).max())
    )
    assert np.linalg.norm(cmd.tau - tau_ref) <= np.linalg.norm(other.tau - tau_ref) + 1e-9
