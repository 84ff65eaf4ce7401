"""The catalogue arms against an independent reading of the same URDF files.

The reference is Pinocchio's own model of the *whole* file (``pin.buildModelFromUrdf``, no
reduction, no mounting), with the locked joints set by hand and the mounting and tool offsets
applied here; the limits are read from the XML with ElementTree.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from robot_support import HAVE_ERD, needs_erd
from tosscatch.errors import RobotError
from tosscatch.robots import (
    CATALOGUE,
    HOME_PALM_WORLD,
    TOSSING_HAND_FINGERTIPS_TOOL,
    dynamic_manipulability,
    dynamic_manipulability_gradient,
    dynamic_manipulability_unchecked,
    example_robot_data_dir,
    inverse_kinematics,
    limit_usage,
    load_robot,
    rodyman_right_arm,
)

URDF_ARMS = sorted(CATALOGUE)


def _random_q(robot, rng: np.random.Generator) -> np.ndarray:
    lo, hi = robot.position_limits
    return rng.uniform(np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi))


def _reference(name: str):
    """Pinocchio's model of the whole file, the entry and the file's path."""
    entry = CATALOGUE[name]
    path = example_robot_data_dir() / entry.urdf
    return pin.buildModelFromUrdf(str(path)), entry, path


def _full_q(full: pin.Model, robot, entry, q: np.ndarray) -> np.ndarray:
    qf = pin.neutral(full)
    for jid in range(1, full.njoints):
        name = full.names[jid]
        if name in robot.joint_names:
            qf[full.joints[jid].idx_q] = q[robot.joint_names.index(name)]
        else:
            qf[full.joints[jid].idx_q] = entry.locked.get(name, 0.0)
    return qf


def _adjoint(T: np.ndarray) -> np.ndarray:
    return np.array(pin.SE3(T[:3, :3].copy(), T[:3, 3].copy()).action)


@needs_erd
@pytest.mark.parametrize("name", URDF_ARMS)
def test_fk_and_jacobians_equal_pinocchios_model_of_the_whole_urdf(name: str) -> None:
    robot = load_robot(name)
    full, entry, _ = _reference(name)
    data = full.createData()
    fid = full.getFrameId(entry.ee_frame)
    cols = [full.joints[full.getJointId(j)].idx_v for j in robot.joint_names]
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = _random_q(robot, rng)
        qf = _full_q(full, robot, entry, q)
        pin.framesForwardKinematics(full, data, qf)
        T_expected = entry.T_world_base @ data.oMf[fid].homogeneous @ entry.T_ee_tool
        np.testing.assert_allclose(robot.fk(q), T_expected, atol=1e-10)
        J_ee = pin.computeFrameJacobian(full, data, qf, fid, pin.ReferenceFrame.LOCAL)[:, cols]
        # Body twist of the tool = Ad(g_ee,tool)^-1 (body twist of the ee frame).
        J_tool = _adjoint(np.linalg.inv(entry.T_ee_tool)) @ J_ee
        np.testing.assert_allclose(robot.body_jacobian(q), J_tool, atol=1e-10)
        R = T_expected[:3, :3]
        J_aligned = np.vstack((R @ J_tool[:3], R @ J_tool[3:]))
        np.testing.assert_allclose(robot.world_aligned_jacobian(q), J_aligned, atol=1e-10)


@needs_erd
@pytest.mark.parametrize("name", URDF_ARMS)
def test_dynamics_equal_the_whole_models_with_the_locked_joints_at_rest(name: str) -> None:
    # Locked joints never move, so the reduced M and N are the whole model's arm block
    # (the mounting is a pure translation, so gravity keeps its direction).
    robot = load_robot(name)
    full, entry, _ = _reference(name)
    data = full.createData()
    cols = [full.joints[full.getJointId(j)].idx_v for j in robot.joint_names]
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = _random_q(robot, rng)
        qf = _full_q(full, robot, entry, q)
        M = pin.crba(full, data, qf)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(robot.mass_matrix(q), M[np.ix_(cols, cols)], atol=1e-10)
        N = pin.computeGeneralizedGravity(full, data, qf)
        np.testing.assert_allclose(robot.gravity(q), N[cols], atol=1e-9)


def _file_limits(path: Path) -> dict[str, dict[str, float]]:
    out = {}
    for joint in ET.parse(path).getroot().iter("joint"):
        limit = joint.find("limit")
        if joint.get("type") in ("revolute", "prismatic") and limit is not None:
            out[joint.get("name")] = {k: float(val) for k, val in limit.attrib.items()}
    return out


@needs_erd
@pytest.mark.parametrize("name", URDF_ARMS)
def test_limits_equal_the_files(name: str) -> None:
    robot = load_robot(name)
    _, _, path = _reference(name)
    stated = _file_limits(path)
    lower, upper = robot.position_limits
    for i, joint in enumerate(robot.joint_names):
        assert lower[i] == stated[joint]["lower"]
        assert upper[i] == stated[joint]["upper"]
        assert robot.velocity_limits[i] == stated[joint]["velocity"]
        assert robot.torque_limits[i] == stated[joint]["effort"]


@needs_erd
def test_the_panda_wrist_limit_is_the_data_sheets() -> None:
    # Franka's data sheet: joints 5-7 at 2.61 rad/s; the URDF says the same.
    assert load_robot("panda").velocity_limits[-1] == pytest.approx(2.61)


@needs_erd
@pytest.mark.parametrize("name", URDF_ARMS)
def test_home_is_palm_up_inside_the_limits_and_away_from_singularities(name: str) -> None:
    robot = load_robot(name)
    q = robot.home_configuration
    lo, hi = robot.position_limits
    assert np.all((q > lo) & (q < hi))
    g = robot.fk(q)
    assert g[:3, 2] @ np.array([0.0, 0.0, 1.0]) > math.cos(1e-5)  # tool z up within 10 urad
    np.testing.assert_allclose(g[:3, 3], HOME_PALM_WORLD, atol=1e-5)
    assert np.linalg.svd(robot.body_jacobian(q), compute_uv=False)[-1] > 0.05
    assert dynamic_manipulability(robot, q) > 0.0


def test_hand_layout_is_todays_pizza_grasp() -> None:
    from tosscatch.scenarios.pizza.config import PizzaParams, make_dough
    from tosscatch.scenarios.pizza.toss import make_toss_grasp

    config = PizzaParams()
    grasp = make_toss_grasp(config, make_dough(config.dough))
    tips = np.einsum("ab,kb->ka", grasp.g_to, grasp.g_oc[:, :, 3])[:, :3]
    np.testing.assert_allclose(TOSSING_HAND_FINGERTIPS_TOOL, tips, atol=1e-12)
    np.testing.assert_allclose(rodyman_right_arm().fingertips_tool, tips, atol=1e-12)


@needs_erd
@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_ik_reaches_random_reachable_poses_within_limits(name: str) -> None:
    robot = load_robot(name)
    lo, hi = robot.position_limits
    rng = np.random.default_rng(3)
    for _ in range(15):
        T = robot.fk(_random_q(robot, rng))
        result = inverse_kinematics(robot, T, robot.home_configuration)
        assert result.converged
        assert np.all((result.q >= lo) & (result.q <= hi))
        T_got = robot.fk(result.q)
        assert np.linalg.norm(T_got[:3, 3] - T[:3, 3]) < 1e-8
        assert np.linalg.norm(pin.log3(T_got[:3, :3].T @ T[:3, :3])) < 1e-8


@needs_erd
@pytest.mark.parametrize("name", ["ur5", "talos_left_arm"])
def test_manipulability_and_its_gradient_hold_on_six_and_seven_joints(name: str) -> None:
    robot = load_robot(name)
    q = robot.home_configuration + 0.05
    w = dynamic_manipulability(robot, q)
    assert dynamic_manipulability_unchecked(robot, q, robot.tool_frame_id) == w
    grad = dynamic_manipulability_gradient(robot, q)
    h = 1e-6
    fd = [
        (dynamic_manipulability(robot, q + h * e) - dynamic_manipulability(robot, q - h * e))
        / (2 * h)
        for e in np.eye(robot.n)
    ]
    np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-6 * abs(w))


@needs_erd
def test_limit_usage_on_a_six_joint_arm() -> None:
    robot = load_robot("ur5")
    q = np.tile(robot.home_configuration, (3, 1))
    qdot = np.zeros((3, 6))
    qdot[1, 5] = 1.6  # half of wrist 3's 3.2 rad/s
    usage = limit_usage(robot, [0.0, 0.1, 0.2], q, qdot, np.zeros((3, 6)))
    assert usage.velocity[5] == pytest.approx(0.5)
    assert usage.peak_time["velocity"] == 0.1


@pytest.mark.parametrize("name", ["rodyman", *(URDF_ARMS if HAVE_ERD else [])])
def test_world_aligned_jacobian_is_the_derivative_of_fk(name: str) -> None:
    robot = load_robot(name)
    rng = np.random.default_rng(11)
    q = _random_q(robot, rng) * 0.5
    J = robot.world_aligned_jacobian(q)
    h = 1e-6
    for k in range(robot.n):
        dq = np.zeros(robot.n)
        dq[k] = h
        Tp, Tm = robot.fk(q + dq), robot.fk(q - dq)
        v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        w = pin.log3(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)  # world-frame rotation increment
        np.testing.assert_allclose(J[:3, k], v, atol=1e-7)
        np.testing.assert_allclose(J[3:, k], w, atol=1e-7)


def test_rodyman_by_name_is_the_screw_arm() -> None:
    robot = load_robot("rodyman")
    q = np.linspace(-0.5, 0.7, 7)
    np.testing.assert_allclose(robot.fk(q), rodyman_right_arm().fk(q), atol=1e-14)
    with pytest.raises(RobotError, match=r"^ee_frame: rodyman is built from screws"):
        load_robot("rodyman", ee_frame="tool")


def test_with_gravity_keeps_the_hand_and_home() -> None:
    robot = load_robot("rodyman").with_gravity([0.0, 0.0, 0.0])
    np.testing.assert_array_equal(robot.fingertips_tool, TOSSING_HAND_FINGERTIPS_TOOL)
    assert robot.home_configuration[3] == pytest.approx(math.pi / 2)


# ---------------------------------------------------------------- a URDF of our own

_LINK = '<link name="{n}"><inertial><mass value="1"/><origin xyz="0 0 0.1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'  # noqa: E501


def _urdf(tmp_path: Path, j2_limit: str, j2_type: str = "revolute") -> Path:
    text = f"""<robot name="two">
  {_LINK.format(n="base")}{_LINK.format(n="l1")}{_LINK.format(n="l2")}
  <link name="hand"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="2" effort="30"/></joint>
  <joint name="j2" type="{j2_type}"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>{j2_limit}</joint>
  <joint name="fix" type="fixed"><parent link="l2"/><child link="hand"/>
    <origin xyz="0 0 0.25"/></joint>
</robot>"""
    path = tmp_path / "two.urdf"
    path.write_text(text)
    return path


def test_a_urdf_path_with_its_limits(tmp_path: Path) -> None:
    path = _urdf(tmp_path, '<limit lower="-2" upper="0.5" velocity="3" effort="10"/>')
    robot = load_robot(path, ee_frame="hand")
    assert robot.n == 2
    assert robot.velocity_limits.tolist() == [2.0, 3.0]
    assert robot.torque_limits.tolist() == [30.0, 10.0]
    assert robot.position_limits[0].tolist() == [-1.0, -2.0]
    np.testing.assert_allclose(robot.fk(np.zeros(2))[:3, 3], [0.0, 0.0, 0.75])


@pytest.mark.parametrize(
    ("limit", "field", "what"),
    [
        ('<limit lower="-2" upper="2" effort="10"/>', "velocity_limits", "velocity"),
        ('<limit lower="-2" upper="2" velocity="0" effort="10"/>', "velocity_limits", "velocity"),
        ('<limit lower="-2" upper="2" velocity="3"/>', "torque_limits", "effort"),
        ('<limit velocity="3" effort="10"/>', "position_limits", "position"),
        ("", "position_limits", "position"),
    ],
)
def test_a_missing_limit_is_refused_naming_the_joint(
    tmp_path: Path, limit: str, field: str, what: str
) -> None:
    path = _urdf(tmp_path, limit)
    with pytest.raises(RobotError) as info:
        load_robot(path, ee_frame="hand")
    assert info.value.field == field
    assert f"joint 'j2' has no {what}" in str(info.value)
    supplied = {
        "velocity_limits": {"j2": 4.0},
        "torque_limits": {"j2": 5.0},
        "position_limits": {"j2": (-0.5, 0.25)},
    }
    robot = load_robot(path, ee_frame="hand", **supplied)  # the caller's values replace
    assert robot.velocity_limits[1] == 4.0
    assert robot.torque_limits[1] == 5.0
    assert robot.position_limits[1][1] == 0.25


def test_a_continuous_joint_has_no_position_limit(tmp_path: Path) -> None:
    path = _urdf(tmp_path, '<limit velocity="3" effort="10"/>', j2_type="continuous")
    robot = load_robot(path, ee_frame="hand")
    assert robot.n == 2 and robot.model.nq == 2  # one angle per joint, not (cos, sin)
    assert robot.position_limits[0][1] == -math.inf
    assert robot.position_limits[1][1] == math.inf
    assert robot.params["continuous_joints"] == ["j2"]
    # The continuous joint turns about its axis: fk at q2 = 3 rad equals the rotation.
    g = robot.fk([0.0, 3.0])
    np.testing.assert_allclose(g[:3, 3], [0.25 * math.sin(3.0), 0.0, 0.5 + 0.25 * math.cos(3.0)])


def test_bad_robot_arguments_name_the_field(tmp_path: Path) -> None:
    path = _urdf(tmp_path, '<limit lower="-2" upper="2" velocity="3" effort="10"/>')
    cases = [
        (lambda: load_robot(tmp_path / "none.urdf", ee_frame="hand"), "robot", "does not exist"),
        (lambda: load_robot("kuka"), "robot", "unknown robot 'kuka'"),
        (lambda: load_robot(path), "ee_frame", "required"),
        (lambda: load_robot(path, ee_frame="palm"), "ee_frame", "available"),
        (lambda: load_robot(path, ee_frame="hand", locked={"j1": 0.1}), "locked['j1']", "lock"),
        (
            lambda: load_robot(path, ee_frame="hand", velocity_limits={"j9": 1.0}),
            "velocity_limits['j9']",
            "kept joints",
        ),
        (
            lambda: load_robot(path, ee_frame="hand", torque_limits={"j1": -1.0}),
            "torque_limits['j1']",
            "> 0",
        ),
        (lambda: load_robot(path, ee_frame="hand", home=[0.0]), "home_configuration", "shape"),
        (
            lambda: load_robot(path, ee_frame="l1", locked={"j2": 2.5}),
            "locked['j2']",
            "must be in [-2, 2]",
        ),
    ]
    for call, field, text in cases:
        with pytest.raises(RobotError) as info:
            call()
        assert info.value.field == field, str(info.value)
        assert text in str(info.value)
    (tmp_path / "bad.urdf").write_text("<robot name='x'><link")
    with pytest.raises(RobotError, match=r"^robot: cannot parse URDF"):
        load_robot(tmp_path / "bad.urdf", ee_frame="hand")
