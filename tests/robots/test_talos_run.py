"""A short pizza run on Talos' left arm, checked against its own logged samples and against
Pinocchio's model of the whole ``talos_reduced.urdf`` (no reduction, the other joints set by
hand to the entry's locked values, the mounting and tool offsets composed here).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robot_support import needs_erd, usage_from_samples
from tosscatch.config import apply_overrides
from tosscatch.robots import CATALOGUE, example_robot_data_dir
from tosscatch.scenarios.pizza import PizzaConfig, run_pizza

pytestmark = needs_erd

# The feasible cell of Talos' toss feasibility map the README's per-arm table runs, at the
# default noise (examples/arm_table.py): the run.
_TARGET = (0.02, 0.02)


@pytest.fixture(scope="module")
def talos_run():
    h_d, n_d = _TARGET
    table = {"robot": "talos_left_arm", "toss": {"h_d": h_d, "n_d": n_d}}
    return run_pizza(apply_overrides(PizzaConfig(), table))


def test_talos_is_caught_within_its_limits_along_the_executed_motion(talos_run) -> None:
    """Caught, and every executed tick within the limits: the toss (with its brake) and the
    absorb by their logged torques; from the release to contact by the torques the logged
    motion needs, recomputed by Pinocchio's RNEA at each control period's midpoint state with
    the period's mean acceleration (second order in the period; the held torque and RK4 make
    them the logged torques to about 1e-6 of a limit)."""
    result = talos_run
    robot, toss, flight, absorb = result.robot, result.toss, result.flight, result.absorb
    assert result.status == "caught", result.reason
    assert flight is not None and absorb is not None and toss.brake is not None
    b = toss.brake
    executed = [
        (np.vstack([toss.q, b.q]), np.vstack([toss.qdot, b.qdot]), np.vstack([toss.tau, b.tau])),
        (absorb.q, absorb.qdot, absorb.tau),
    ]
    t, q, qd, tau = flight.arm.t, flight.arm.q, flight.arm.qdot, flight.arm.tau
    dt = np.diff(t)
    keep = dt > 1e-9  # the last period may be shortened to end at the contact
    qdd = np.diff(qd, axis=0)[keep] / dt[keep, None]
    q_mid, qd_mid = 0.5 * (q[:-1] + q[1:])[keep], 0.5 * (qd[:-1] + qd[1:])[keep]
    model, data = robot.model, robot.model.createData()
    tau_rnea = np.array([pin.rnea(model, data, *x) for x in zip(q_mid, qd_mid, qdd, strict=True)])
    limits = np.asarray(robot.torque_limits)
    assert np.max(np.abs(tau_rnea - tau[:-1][keep]) / limits) < 1e-4
    executed.append((q, qd, np.vstack([tau_rnea, tau[-1:]])))
    for q_, qd_, tau_ in executed:
        usage = usage_from_samples(robot, q_, qd_, tau_)
        for kind in ("position", "velocity", "torque"):
            assert float(np.max(usage[kind])) <= 1.0, kind


def test_talos_limit_usage_is_its_logged_samples(talos_run) -> None:
    result = talos_run
    robot, toss, flight = result.robot, result.toss, result.flight
    assert robot.n == 7 and robot.joint_names == [f"arm_left_{i}_joint" for i in range(1, 8)]
    assert toss.release is not None and flight is not None
    np.testing.assert_array_equal(toss.q[0], robot.home_configuration)
    q, qd, tau = toss.q, toss.qdot, toss.tau
    if toss.brake is not None:  # the planned toss's usage covers its executed brake
        b = toss.brake
        q, qd, tau = np.vstack([q, b.q]), np.vstack([qd, b.qdot]), np.vstack([tau, b.tau])
    phases = [(toss.report.limit_usage, q, qd, tau)]
    if result.catch is not None:
        phases.append((result.catch.limit_usage, flight.arm.q, flight.arm.qdot, flight.arm.tau))
    for reported, q_, qd_, tau_ in phases:
        ours = usage_from_samples(robot, q_, qd_, tau_)
        for kind in ("position", "velocity", "torque"):
            np.testing.assert_allclose(getattr(reported, kind), ours[kind], rtol=1e-12)
        assert reported.within == (max(float(np.max(u)) for u in ours.values()) <= 1.0)


def test_talos_logged_tool_poses_are_pinocchios_whole_model(talos_run) -> None:
    result = talos_run
    robot, traj = result.robot, result.trajectories
    entry = CATALOGUE["talos_left_arm"]
    full = pin.buildModelFromUrdf(str(example_robot_data_dir() / entry.urdf))
    data = full.createData()
    fid = full.getFrameId(entry.ee_frame)
    q_full = pin.neutral(full)
    for jid in range(1, full.njoints):
        q_full[full.joints[jid].idx_q] = entry.locked.get(full.names[jid], 0.0)
    arm_idx = [full.joints[full.getJointId(n)].idx_q for n in robot.joint_names]
    q_log, T_log = traj["q"], traj["T_world_tool"]
    tips_tool = traj["finger_points_tool"]
    rows = np.linspace(0, len(q_log) - 1, 25).astype(int)  # across toss, flight and catch
    for i in rows:
        q_full[arm_idx] = q_log[i]
        pin.framesForwardKinematics(full, data, q_full)
        T = entry.T_world_base @ data.oMf[fid].homogeneous @ entry.T_ee_tool
        np.testing.assert_allclose(T_log[i], T, atol=1e-10)
        tips_world = tips_tool @ T[:3, :3].T + T[:3, 3]
        np.testing.assert_allclose(traj["finger_points_world"][i], tips_world, atol=1e-10)
