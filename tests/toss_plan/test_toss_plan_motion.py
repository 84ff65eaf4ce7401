"""The joint motion behind a plan: derivatives, the DAE, the release twist, the profile."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.grasp import GraspedSystem, GraspState
from tosscatch.lie import adjoint_inv
from tosscatch.planning.toss.profile import smooth_step


def test_smooth_step_derivatives_match_finite_differences() -> None:
    h = 1e-6
    for x in np.linspace(0.01, 0.99, 23):
        _, ds, dds = smooth_step(x)
        assert ds == pytest.approx(
            (smooth_step(x + h)[0] - smooth_step(x - h)[0]) / (2 * h), abs=1e-6
        )
        assert dds == pytest.approx(
            (smooth_step(x + h)[1] - smooth_step(x - h)[1]) / (2 * h), abs=1e-5
        )


def test_analytic_qddot_matches_central_differences_of_qdot(plan) -> None:
    T = plan.toss
    dt = T.t[1] - T.t[0]
    fd = (T.qdot[2:] - T.qdot[:-2]) / (2 * dt)
    # away from the phase junction (the launch starts with a smooth but fast rise)
    err = np.abs(fd - T.qddot[1:-1])
    scale = np.max(np.abs(T.qddot)) + 1.0
    assert np.max(err) / scale < 5e-3


def test_planned_torques_reproduce_the_planned_accelerations_on_the_dae(problem, plan) -> None:
    """RNEA + the dough's reaction (the plan) against the arm + grasp KKT system (grasp)."""
    system = GraspedSystem(problem.robot, problem.dough, problem.grasp, problem.gravity)
    T = plan.toss
    for i in np.linspace(0, len(T.t) - 1, 9).astype(int):
        state = GraspState(g_so=T.g_so[i], V_so=T.V_so[i], q=T.q[i], qdot=T.qdot[i], t=0.0)
        sol = system.solve(system.terms(state), T.tau[i])
        np.testing.assert_allclose(
            sol.Vdot[6:], T.qddot[i], atol=1e-6 * (1 + np.abs(T.qddot[i]).max())
        )
        np.testing.assert_allclose(
            sol.Vdot[:6], T.Vdot_so[i], atol=1e-6 * (1 + np.abs(T.Vdot_so[i]).max())
        )
        np.testing.assert_allclose(sol.F_o, T.F_o[i], atol=1e-6 * (1 + np.abs(T.F_o[i]).max()))


def test_release_twist_from_the_joint_state_reaches_the_target(problem, plan) -> None:
    q, qd = plan.toss.q[-1], plan.toss.qdot[-1]
    V_so = adjoint_inv(problem.grasp.g_to) @ (problem.robot.body_jacobian(q) @ qd)
    # the existing release tolerance of the toss (2-norm, 0.025 m/s, rad/s)
    assert np.linalg.norm(V_so - problem.V_release) < 0.025 * 1e-2
    assert plan.toss.V_so[0] == pytest.approx(np.zeros(6), abs=1e-12)  # from rest
