"""Resolved joint trajectories S1, S2, S3 (Schill Sec. IV-B) and their constraint evaluation."""

from __future__ import annotations

import numpy as np
import pytest
from redundancy_support import ClosedForm2R, make_task, nominal_path

from tosscatch.errors import RedundancyError
from tosscatch.redundancy.ballistic_path import BallisticPath
from tosscatch.redundancy.constraints import inverse_dynamics
from tosscatch.redundancy.resolution import RedundancyParameters, resolve, simulate_batch

PARAMS_B = RedundancyParameters(0.041, (81.2, 65.7, 163.5))  # Schill c*_S2b


@pytest.mark.parametrize("q3_max", [0.015, 0.05])
def test_s1_violates_velocity_limits_as_in_the_paper(q3_max: float) -> None:
    traj = resolve(make_task(q3_max), "S1")
    assert not traj.feasible and traj.status == "limits_violated"
    assert {"qdot1", "qdot2"} <= set(traj.violated)
    assert np.all(traj.q[:, 2] == q3_max)  # the whole paddle added to link 2
    # Exact inverse kinematics: no integration error.
    assert traj.workspace_error_max < 1e-12


@pytest.mark.parametrize("method", ["S2", "S3"])
def test_resolved_rates_track_the_task(method: str) -> None:
    task = make_task(0.05)
    params = RedundancyParameters(0.041, (1.0, 0.8, 2.0), k=0.05)
    traj = resolve(task, method, params)
    J = task.arm.jacobian(traj.q)
    xdot = np.einsum("nij,nj->ni", J, traj.qdot)
    alpha = task.path.heading_at(traj.x_planned[:, 0])
    e_n = np.column_stack([-np.sin(alpha), np.cos(alpha)])
    # J qdot is tangent to the path (no normal component) and equals the planner velocity.
    assert np.max(np.abs(np.sum(xdot * e_n, axis=1))) < 1e-9
    exact = task.path.part_position(traj.t)
    assert np.max(np.abs(traj.x_planned - exact)) < 1e-12
    u = task.path.horizontal_speed
    vz = task.path.initial_vertical_speed - 9.81 * traj.t
    xdot_exact = np.column_stack([np.full_like(traj.t, u), vz])
    # Schill eq. (4) inverted: J qdot = xdot to 1e-9 at every sample.
    assert np.max(np.abs(xdot - xdot_exact)) < 1e-9
    assert traj.workspace_error_max < 1e-9


def test_gradient_projection_adds_only_null_space_motion() -> None:
    task = make_task(0.05)
    p2 = RedundancyParameters(0.041, (1.0, 0.8, 2.0))
    p3 = RedundancyParameters(0.041, (1.0, 0.8, 2.0), k=0.2)
    s3 = resolve(task, "S3", p3)
    J = task.arm.jacobian(s3.q)
    from tosscatch.redundancy.pseudo_inverse import weighted_pseudo_inverse

    JW = weighted_pseudo_inverse(J, np.tile(p3.weights, (len(s3.t), 1)))
    xdot = np.einsum("nij,nj->ni", J, s3.qdot)
    extra = s3.qdot - np.einsum("nij,nj->ni", JW, xdot)
    assert np.max(np.abs(np.einsum("nij,nj->ni", J, extra))) < 1e-9
    # k > 0 ascends w(q): q3 ends nearer the range centre than with S2.
    s2 = resolve(task, "S2", p2)
    assert abs(s3.q[-1, 2] - 0.025) < abs(s2.q[-1, 2] - 0.025)


def test_torques_agree_with_an_independent_closed_form() -> None:
    traj_pin = resolve(make_task(0.05), "S2", PARAMS_B)
    traj_cf = resolve(make_task(0.05, dynamics=ClosedForm2R()), "S2", PARAMS_B)
    assert np.max(np.abs(traj_pin.tau - traj_cf.tau)) < 1e-9
    # And the torques are Schill eq. (2) at the numerically differentiated accelerations.
    tau = inverse_dynamics(ClosedForm2R(), traj_pin.q[:, :2], traj_pin.qdot[:, :2], traj_pin.qddot)
    assert np.allclose(tau, traj_pin.tau, atol=1e-9)


def test_numerical_accelerations_converge() -> None:
    coarse = resolve(make_task(0.05), "S2", PARAMS_B)
    fine = resolve(make_task(0.05, dt=1e-4), "S2", PARAMS_B)
    err = np.max(np.abs(coarse.qddot - fine.qddot[::10]))
    assert err < 1e-2 * np.max(np.abs(fine.qddot))


def test_batch_equals_single_runs() -> None:
    task = make_task(0.05)
    q3 = np.array([0.041, 0.03, 0.045])
    W = np.array([[81.2, 65.7, 163.5], [1.0, 1.0, 1.0], [1.0, 0.5, 8.0]])
    gammas = [0.0, 9.81, -9.81]
    sim = simulate_batch(task, "S2", q3, W, gammas=gammas)
    for b in range(3):
        one = resolve(task, "S2", RedundancyParameters(q3[b], tuple(W[b])), gamma_rel=gammas[b])
        assert np.allclose(sim.q[b], one.q, atol=1e-14)
        assert np.allclose(sim.tau[b], one.tau, atol=1e-10)


def test_unreachable_start() -> None:
    task = make_task(0.015)
    far = BallisticPath((0.7, 0.3), 4.2, np.radians(-39.0))
    with pytest.raises(RedundancyError) as info:
        resolve(task, "S2", PARAMS_B, path=far)
    assert info.value.field == "x0"
    sim = simulate_batch(task, "S2", np.array([0.01]), np.ones((1, 3)), paths=[far])
    assert not sim.finite[0] and not sim.feasible(task.limits)[0]


def test_bad_method_and_parameters() -> None:
    task = make_task(0.015)
    with pytest.raises(RedundancyError, match="method"):
        resolve(task, "S4", PARAMS_B)
    with pytest.raises(RedundancyError, match="params"):
        resolve(task, "S2")
    with pytest.raises(RedundancyError, match="weights"):
        RedundancyParameters(0.01, (1.0, 0.0, 1.0))
    assert nominal_path().v0 == 4.2


def test_s2_joint_path_is_rate_independent() -> None:
    """Eq. (5) is linear in xdot: q(x1) is the same for every speed profile on one path."""
    from scipy.interpolate import CubicSpline

    task = make_task(0.015)
    params = RedundancyParameters(0.0149, (31.0, 21.6, 177.7), k=0.1)  # Schill c*_S2a (+k)
    ramp = lambda t: 4 * 9.81 * max(t - 0.03, 0.0) / 0.03  # noqa: E731 (Schill Sec. V)

    def deviation(method: str) -> float:
        ref = resolve(task, method, params)
        worst = 0.0
        for gamma in (3 * 9.81, -9.81, ramp):
            other = resolve(task, method, params, gamma_rel=gamma)
            x1 = other.x_planned[:, 0]
            inside = x1 <= ref.x_planned[-1, 0]
            spline = CubicSpline(ref.x_planned[:, 0], ref.q)
            worst = max(worst, float(np.max(np.abs(spline(x1[inside]) - other.q[inside]))))
        return worst

    # The S3 null-space term acts per unit time, so it must fail the same comparison.
    assert deviation("S2") < 1e-7
    assert deviation("S3") > 1e-5
