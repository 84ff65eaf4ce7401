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

# A feasible cell of Talos' toss feasibility map with no perturbation (README, per-arm table).
_TARGET = (0.02, 0.02)


@pytest.fixture(scope="module")
def talos_run():
    h_d, n_d = _TARGET
    table = {
        "robot": "talos_left_arm",
        "toss": {"h_d": h_d, "n_d": n_d, "twist_perturbation": [0.0] * 6},
    }
    return run_pizza(apply_overrides(PizzaConfig(), table))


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
