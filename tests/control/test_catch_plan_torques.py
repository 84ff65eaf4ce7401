"""The catch controller on its plan against the catch window's torque edge.

On the plan (the arm at the resolved-rate motion's ``q``, ``qd = qd*`` the limit-weighted
velocity of the plan's twist, the tool at the plan's pose), the potential's gradient and the
velocity error vanish, so ``a_des = V*'``; with the limit-weighted self-motion the law's joint
acceleration is ``(I - N_M) qdd_t + N_M qd*' = qd*'`` (``(I - N_M) x`` depends on ``J x``
only, and ``J qdd_t = J qd*'``), the exact derivative of the weighted rates. Its torque is
then the inverse dynamics of the resolved-rate motion that
:func:`~tosscatch.planning.catch.plan_torques.plan_torques` integrates independently (RK4 on
the rates, their derivative written out again, RNEA): the torque edge predicts the
controller's torque exactly while the arm is on the plan, and any executed excess comes from
the arm being off the plan (feedback) or from a plan that changes (replans).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from tosscatch.control.catch import (
    CatchGains,
    CatchReference,
    catch_torque,
    velocity_limit_weights,
)
from tosscatch.planning import CatchProblem, FlightPrediction, ToolState, plan_catch
from tosscatch.planning.catch.plan_torques import plan_torques
from tosscatch.robots import rodyman_home_configuration, rodyman_right_arm


@pytest.fixture(scope="module")
def on_plan():  # type: ignore[no-untyped-def]
    """RoDyMan at rest at home, a matched catch within 0.2 s of a dough rising from 0.15 m
    above its palm, and the plan's resolved-rate motion from home (a longer plan's runs into
    the arm's limits and leaves the plan)."""
    robot = rodyman_right_arm()
    q0 = rodyman_home_configuration()
    T0 = robot.fk(q0)
    flight = FlightPrediction(
        p0=T0[:3, 3] + np.array([0.0, 0.0, 0.15]),
        v0=[0.1, 0.05, 1.2],
        R0=pin.exp3(np.array([0.0201, -0.0300, 0.2760])),
        omega0=[0.7498, -0.4988, 49.1739],
        gravity=9.81,
        inertia_xy=0.0022533,
        inertia_z=0.0045,
    )
    tool = ToolState.from_body_twist(T0, np.zeros(6), np.zeros(6))
    plan = plan_catch(CatchProblem(tool, flight, 0.01, l_h=0.025, t_max=0.2, mode="matched"))
    assert plan.ok, plan.reason
    return robot, plan, plan_torques(robot, plan, q0, step=0.001)


def test_the_controller_on_its_plan_needs_the_torque_edges_torques(on_plan) -> None:  # type: ignore[no-untyped-def]
    robot, plan, planned = on_plan
    m = planned.motion
    gains = CatchGains(k_n=0.0, k_v=30.0)  # the pizza defaults' self-motion rate
    weights = velocity_limit_weights(robot.velocity_limits)
    scale = float(np.max(np.abs(m.tau)))
    for k in np.linspace(0, len(m.t) - 1, 9).astype(int):
        q, qd = m.q[k], m.qdot[k]
        s = plan.sample(float(m.t[k]))
        ref = CatchReference(s.T_world_tool, s.V_body, s.dV_body)
        cmd = catch_torque(robot.dynamics_terms(q, qd), qd, ref, gains, np.zeros(robot.n), weights)
        # on the plan: the arm's pose and twist are the plan's (RK4's error only)
        np.testing.assert_allclose(robot.fk(q), s.T_world_tool, atol=1e-8)
        np.testing.assert_allclose(cmd.V_body, s.V_body, atol=1e-7)
        np.testing.assert_allclose(cmd.tau, m.tau[k], atol=1e-6 * scale)


def test_the_paper_self_motion_on_the_plan_needs_other_torques(on_plan) -> None:  # type: ignore[no-untyped-def]
    """Without the weights the self-motion is damped to rest, not to ``qd*``: the same state
    then gets another torque (the identity above is the weighted law's, not a tautology)."""
    robot, plan, planned = on_plan
    m = planned.motion
    k = len(m.t) // 2
    q, qd = m.q[k], m.qdot[k]
    s = plan.sample(float(m.t[k]))
    ref = CatchReference(s.T_world_tool, s.V_body, s.dV_body)
    cmd = catch_torque(
        robot.dynamics_terms(q, qd), qd, ref, CatchGains(k_n=0.0, k_v=30.0), np.zeros(robot.n)
    )
    assert np.max(np.abs(cmd.tau - m.tau[k])) > 1e-3 * float(np.max(np.abs(m.tau)))
