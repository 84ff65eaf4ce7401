"""The hand-over from the separation brake to the first catch plan (default run: RoDyMan,
1.5 revolutions, the dough spinning at about 54 rad/s when the plan starts).

The plan starts from the brake's end state (:meth:`SeparationBrake.end_state`), so the
controller's reference keeps its pose, linear velocity and linear acceleration (world) and
its tilt rates across the hand-over; only the spin about the tool's own z-axis is left out
of the plan's start (``catch.plan_yaw_rate = false``, the catch being invariant to that yaw).
Checked here on the reference itself, then on the executed ticks: the joint torques around
the hand-over, recomputed from the logged samples, stay within their limits.
"""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.scenarios.pizza import PizzaConfig, run_pizza

_AROUND = 0.025  # [s] executed ticks checked on either side of the hand-over


@pytest.fixture(scope="module")
def default_run():
    return run_pizza(PizzaConfig())


def _world(T: np.ndarray, V: np.ndarray, dV: np.ndarray) -> tuple[np.ndarray, ...]:
    """World linear velocity and acceleration of a body twist ``[v; w]`` and its rate."""
    R = T[:3, :3]
    v, w = V[:3], V[3:]
    return R @ v, R @ (dV[:3] + np.cross(w, v))


def test_the_plan_starts_where_the_brake_ends(default_run) -> None:
    flight = default_run.flight
    brake, plan, t0 = flight.separation, flight.first_plan, flight.first_plan_time
    assert brake is not None and plan is not None
    assert t0 == pytest.approx(flight.t_release + brake.duration, abs=1e-12)
    before, after = brake.reference(t0), plan.sample(0.0)
    np.testing.assert_allclose(after.T_world_tool, before.T_world_ref, atol=1e-9)
    v_b, a_b = _world(before.T_world_ref, before.V_ref_body, before.Vdot_ref_body)
    v_a, a_a = _world(after.T_world_tool, after.V_body, after.dV_body)
    np.testing.assert_allclose(v_a, v_b, atol=1e-9)
    np.testing.assert_allclose(a_a, a_b, atol=1e-6 * np.linalg.norm(a_b))
    np.testing.assert_allclose(after.V_body[3:5], before.V_ref_body[3:5], atol=1e-9)
    assert abs(before.V_ref_body[5]) > 10.0  # a fast spin is handed over (not a vacuous case)
    # the spin about the tool's z-axis: handed over only when the plan is given it
    yaw = before.V_ref_body[5] if PizzaConfig().catch.plan_yaw_rate else 0.0
    assert after.V_body[5] == pytest.approx(yaw, abs=1e-9)


def test_the_torques_stay_within_limits_across_the_hand_over(default_run) -> None:
    flight, robot = default_run.flight, default_run.robot
    arm, t0 = flight.arm, flight.first_plan_time
    near = np.abs(arm.t - t0) <= _AROUND
    assert np.any(arm.t[near] < t0) and np.any(arm.t[near] > t0)
    usage = np.abs(arm.tau[near]) / robot.torque_limits
    assert float(np.max(usage)) <= 1.0
