"""The catch window from the arm's joints (:mod:`tosscatch.planning.catch.joint_window`).

Its edges against a brute-force scan: every catch time on a grid ten times finer than the
window's sampling, each judged by an independent check (inverse kinematics from many seeds,
the singular values and the weighted joint velocity recomputed here); and the planner keeps
t_f inside the window, naming the constraint of the edge it sits on.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from catch_cases import rodyman_descent_problem

from tosscatch.planning import CatchProblem, plan_catch
from tosscatch.planning.catch.joint_window import JointReach, _check, joint_window
from tosscatch.robots import inverse_kinematics, rodyman_home_configuration, rodyman_right_arm
from tosscatch.robots.joint_reach import velocity_limit_weights, weighted_velocity

REACH = JointReach(sigma_min=0.1, usage_max=0.9, step=0.02, span=0.5)


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    return rodyman_right_arm()


@pytest.fixture(scope="module")
def problem(robot) -> CatchProblem:  # type: ignore[no-untyped-def]
    return rodyman_descent_problem(robot)


def _admissible(robot, problem: CatchProblem, T: float) -> bool:  # type: ignore[no-untyped-def]
    """Brute force: IK of position and z-axis from eight seeds (any yaw: the wrist roll is
    continuous), then the thresholds recomputed."""
    f = problem.flight
    p, z = problem.catch_point(T), f.normal(T)
    rng = np.random.default_rng(0)
    lower, upper = robot.joint_limits
    seeds = [rodyman_home_configuration()] + [
        rng.uniform(np.maximum(lower, -np.pi), np.minimum(upper, np.pi)) for _ in range(7)
    ]
    for seed in seeds:
        R_seed = robot.fk(seed)[:3, :3]
        axis = np.cross(R_seed[:, 2], z)
        angle = np.arctan2(np.linalg.norm(axis), R_seed[:, 2] @ z)
        R = pin.exp3(axis / max(np.linalg.norm(axis), 1e-300) * angle) @ R_seed
        T_target = np.eye(4)
        T_target[:3, :3], T_target[:3, 3] = R, p
        ik = inverse_kinematics(robot, T_target, seed, tol_position=1e-6, tol_rotation=1e-5,
                                restarts=0)  # fmt: skip
        if not ik.converged:
            continue
        J = robot.body_jacobian(ik.q)
        if np.linalg.svd(J, compute_uv=False)[-1] < REACH.sigma_min:
            continue
        V = np.concatenate([R.T @ problem.catch_velocity(T), [0.0, 0.0, problem.end_spin(T)]])
        lim = robot.velocity_limits
        qd = weighted_velocity(J, V, velocity_limit_weights(lim))
        if np.max(np.abs(qd) / lim) <= REACH.usage_max:
            return True
    return False


def test_window_edges_match_a_brute_force_scan(robot, problem) -> None:  # type: ignore[no-untyped-def]
    window = joint_window(robot, problem, rodyman_home_configuration(), REACH)
    assert window.intervals, "the test flight must be reachable somewhere"
    inside = lambda T: any(lo <= T <= hi for lo, hi in window.intervals)  # noqa: E731
    descent = problem.flight.v0[2] / problem.flight.gravity  # the window starts there
    grid = np.arange(descent, window.intervals[-1][1] + 0.05, REACH.step / 10)
    wrong = [T for T in grid if _admissible(robot, problem, float(T)) != inside(float(T))]
    # disagreements only within the bisection tolerance (plus one fine step) of an edge
    edges = [e for iv in window.intervals for e in iv]
    assert all(min(abs(T - e) for e in edges) <= REACH.step / 10 + REACH.tol for T in wrong)
    for (_lo, hi), a, b in zip(window.intervals, window.lower, window.upper, strict=True):
        assert a in ("descends", "joint_limits", "manipulability", "joint_velocity")
        assert b in ("span", "joint_limits", "manipulability", "joint_velocity")
        if b != "span":  # just beyond an upper edge the named check fails
            r = _check(robot, problem, hi + 2 * REACH.tol, rodyman_home_configuration(), REACH)
            assert not r.ok


def test_the_plan_stays_in_the_window_and_names_its_edge(robot, problem) -> None:  # type: ignore[no-untyped-def]
    window = joint_window(robot, problem, rodyman_home_configuration(), REACH)
    plan = plan_catch(replace(problem, reach=window))
    assert plan.ok, plan.reason
    assert any(lo <= plan.t_f <= hi for lo, hi in window.intervals)
    bound = plan.t_f_bound
    if bound.side != "none":
        assert bound.constraint == window.edge(plan.t_f, bound.side)
    free = plan_catch(problem)  # without the window: J's own choice
    if not any(lo <= free.t_f <= hi for lo, hi in window.intervals):
        assert bound.side != "none" and bound.constraint != ""


def test_stopping_stalled_descents_leaves_the_window_unchanged(robot, problem, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    # the window's IK stops a descent pressed against a limit early (on this flight 1672
    # iterations instead of 3989); with every descent run to its full budget the window
    # (edges and the constraints that hold them) is the same
    from tosscatch.robots import joint_reach

    q0 = rodyman_home_configuration()
    early = joint_window(robot, problem, q0, REACH)
    monkeypatch.setattr(joint_reach, "_STALL_WINDOW", 0)
    full = joint_window(robot, problem, q0, REACH)
    assert early == full
    assert early.intervals  # a window to compare
