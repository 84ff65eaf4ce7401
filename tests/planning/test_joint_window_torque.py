"""The catch window's torque edge (:mod:`tosscatch.planning.catch.joint_window`,
:mod:`tosscatch.planning.catch.plan_torques`) against brute force.

Brute force: the fixed-time plan at every catch time of a grid finer than the window's
sampling, its joint motion integrated here by SciPy's DOP853 (tight tolerances) on the
weighted minimum-norm rates written out again, the accelerations by central finite
differences of those rates along the solution, and the torques by Pinocchio's RNEA on the
robot's model, sampled four times finer than the window's joint samples.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from catch_cases import rodyman_descent_problem
from scipy.integrate import solve_ivp

from tosscatch.planning import CatchProblem
from tosscatch.planning.catch.joint_window import (
    JointReach,
    _check,
    _torque_usage,
    arm_now,
    joint_window,
    joint_windows,
)
from tosscatch.planning.catch.plan import _solve
from tosscatch.planning.catch.plan_torques import plan_torques
from tosscatch.planning.toss import resolve_motion
from tosscatch.robots import rodyman_home_configuration, rodyman_right_arm

REACH = JointReach(sigma_min=0.1, usage_max=0.9, step=0.02, span=0.5)  # test_joint_window's


@pytest.fixture(scope="module")
def case():  # type: ignore[no-untyped-def]
    """RoDyMan and the flight of test_joint_window."""
    robot = rodyman_right_arm()
    return robot, rodyman_descent_problem(robot)


def _fixed_plan(problem: CatchProblem, T: float):  # type: ignore[no-untyped-def]
    plan = _solve(problem, problem.flight.catch_target(problem.l_h), None, 0.0, (T, "fixed"))
    assert plan.ok, plan.reason
    return plan


def _brute_usage(robot, plan, q0, dt: float) -> float:  # type: ignore[no-untyped-def]
    """max |tau| / tau_max along ``plan`` from ``q0``, computed independently (module doc)."""
    model, data, fid = robot.model, robot.model.createData(), robot.tool_frame_id
    W_inv = np.asarray(robot.velocity_limits) ** 2

    def rates(t: float, q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(model, data, q)
        R = data.oMf[fid].rotation
        s = plan.sample(min(max(t, 0.0), plan.t_f))
        v_world = s.T_world_tool[:3, :3] @ s.V_body[:3]
        V = np.concatenate([R.T @ v_world, s.V_body[3:]])
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL)
        return W_inv * (J.T @ np.linalg.solve((J * W_inv) @ J.T, V))

    sol = solve_ivp(
        rates, (0.0, plan.t_f), q0, method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True
    )
    h, usage = 1e-5, 0.0
    for t in np.linspace(0.0, plan.t_f, max(2, int(np.ceil(plan.t_f / dt)) + 1)):
        q = sol.sol(t)
        qd = rates(t, q)
        lo, hi = max(t - h, 0.0), min(t + h, plan.t_f)
        qdd = (rates(hi, sol.sol(hi)) - rates(lo, sol.sol(lo))) / (hi - lo)
        tau = pin.rnea(model, data, q, qd, qdd)
        usage = max(usage, float(np.max(np.abs(tau) / robot.torque_limits)))
    return usage


def test_plan_torques_match_an_independent_integration(case) -> None:  # type: ignore[no-untyped-def]
    robot, problem = case
    q0 = arm_now(robot, problem, rodyman_home_configuration())
    np.testing.assert_allclose(robot.fk(q0)[:3, 3], problem.tool.p, atol=1e-9)
    for T in (0.13, 0.17, 0.2):
        plan = _fixed_plan(problem, T)
        ours = plan_torques(robot, plan, q0, step=0.001)
        assert ours.usage == pytest.approx(_brute_usage(robot, plan, q0, 0.00025), rel=2e-3)
        # the torques are those of the samples' own (q, qdot, qddot)
        m = ours.motion
        k = len(m.t) // 2
        tau = pin.rnea(robot.model, robot.model.createData(), m.q[k], m.qdot[k], m.qddot[k])
        np.testing.assert_allclose(m.tau[k], tau, rtol=1e-12, atol=1e-9)


def test_plan_table_resolves_to_the_reference_of_the_plans_twist_function(case) -> None:  # type: ignore[no-untyped-def]
    """The plan's table (nearest sample, compiled on the chain) against the twist as a
    function of ``(t, R)`` read at the nearest sample by Python's ``round``, on Pinocchio."""
    robot, problem = case
    q0 = arm_now(robot, problem, rodyman_home_configuration())
    plan = _fixed_plan(problem, 0.17)
    ours = plan_torques(robot, plan, q0, step=0.004).motion
    t_half = np.linspace(0.0, plan.t_f, 2 * len(ours.t) - 1)
    s = plan.sample_many(t_half)
    read: list[int] = []

    def twist(time: float, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        j = min(max(round(time / plan.t_f * (len(t_half) - 1)), 0), len(t_half) - 1)
        read.append(j)
        v_b, w = R.T @ s.v_world[j], s.omega_body[j]
        dv = R.T @ s.a_world[j] - np.cross(w, v_b)
        return np.concatenate((v_b, w)), np.concatenate((dv, s.omega_dot_body[j]))

    ref = resolve_motion(robot, q0, np.eye(4), twist, ours.t, dough=None, gravity=0.0)
    assert sorted(set(read)) == list(range(len(t_half)))  # every sample, midpoints too
    for name in ("q", "qdot", "qddot", "tau"):
        x, y = getattr(ours, name), getattr(ref, name)
        assert np.abs(x - y).max() <= 1e-10 * max(1.0, float(np.abs(y).max())), name


def test_torque_edge_matches_a_brute_force_scan(case) -> None:  # type: ignore[no-untyped-def]
    robot, problem = case
    q0 = rodyman_home_configuration()
    free = joint_window(robot, problem, q0, replace(REACH, torque_usage_max=np.inf))
    (lo, hi), = free.intervals  # fmt: skip
    q_now = arm_now(robot, problem, q0)
    grid = np.linspace(lo, hi, 25)
    usage = {float(T): _brute_usage(robot, _fixed_plan(problem, float(T)), q_now, 0.00125)
             for T in grid}  # fmt: skip
    # a limit that binds inside the window: the median usage over it
    u_max = float(np.median(list(usage.values())))
    reach = replace(REACH, torque_usage_max=u_max)
    window = joint_window(robot, problem, q0, reach)
    assert "torque" in window.lower + window.upper
    inside = lambda T: any(a <= T <= b for a, b in window.intervals)  # noqa: E731
    edges = [e for iv in window.intervals for e in iv]
    for T, u in usage.items():
        if (u <= u_max) != inside(T):  # only at an edge, or where the two samplings differ
            near = min(abs(T - e) for e in edges) <= (hi - lo) / 24 + reach.tol
            assert near or abs(u - u_max) <= 2e-3 * u_max, (T, u, u_max)
    for (a, b), why_a, why_b in zip(window.intervals, window.lower, window.upper, strict=True):
        for t_edge, why, step in ((a, why_a, -1.0), (b, why_b, 1.0)):
            if why == "torque":  # the pose is reached on both sides; the torque decides
                for t, fails in ((t_edge, False), (t_edge + step * 2 * reach.tol, True)):
                    assert _check(robot, problem, t, q0, reach).ok
                    assert (_torque_usage(robot, problem, t, q_now, reach) > u_max) == fails


def test_a_limit_that_never_binds_leaves_the_window_unchanged(case) -> None:  # type: ignore[no-untyped-def]
    robot, problem = case
    q0 = rodyman_home_configuration()
    without = joint_window(robot, problem, q0, replace(REACH, torque_usage_max=np.inf))
    with_torque = joint_window(robot, problem, q0, REACH)  # default: the limits themselves
    assert with_torque == without


def test_joint_windows_keep_the_pose_window_beside_the_torque_cut(case) -> None:  # type: ignore[no-untyped-def]
    robot, problem = case
    q0 = rodyman_home_configuration()
    pose = joint_window(robot, problem, q0, replace(REACH, torque_usage_max=np.inf))
    # a bound below every plan's usage: the torques empty the window, the pose window stays
    w = joint_windows(robot, problem, q0, replace(REACH, torque_usage_max=1e-3))
    assert w.window.intervals == () and w.pose == pose and w.torque_binds
    w = joint_windows(robot, problem, q0, REACH)
    assert w.pose == pose and w.window == joint_window(robot, problem, q0, REACH)
    assert not w.torque_binds


def test_every_time_the_torque_edge_admits_has_a_plan(case) -> None:  # type: ignore[no-untyped-def]
    robot, problem = case
    q0 = rodyman_home_configuration()
    q_now = arm_now(robot, problem, q0)
    window = joint_window(robot, problem, q0, REACH)
    for lo, hi in window.intervals:
        for T in np.linspace(lo, hi, 9):
            u = _torque_usage(robot, problem, float(T), q_now, REACH)
            assert u <= REACH.torque_usage_max, (T, u)  # nan (no plan) fails this too
