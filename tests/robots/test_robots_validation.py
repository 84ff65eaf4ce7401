"""Misuse raises a tosscatch exception that names the offending field."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from tosscatch import TossCatchError
from tosscatch.errors import RobotError
from tosscatch.robots import Robot, inverse_kinematics, planar_2r, rodyman_right_arm

ARM = rodyman_right_arm()
Q = np.zeros(7)
GOOD_LINK = (1.0, np.zeros(3), np.eye(3) * 0.01)


def _screws(**change: Any) -> Robot:
    args: dict[str, Any] = {
        "omegas": np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]),
        "points": np.zeros((2, 3)),
        "home_pose": np.eye(4),
        "inertias": [GOOD_LINK, GOOD_LINK],
    }
    args.update(change)
    return Robot.from_screws(**args)


NOT_ORTHONORMAL = np.eye(4)
NOT_ORTHONORMAL[0, 0] = 1.1
REFLECTION = np.diag([1.0, 1.0, -1.0, 1.0])

CASES: list[tuple[str, Callable[[], object], str]] = [
    ("fk short q", lambda: ARM.fk(np.zeros(6)), "q"),
    ("fk matrix q", lambda: ARM.fk(np.zeros((7, 1))), "q"),
    ("fk nan", lambda: ARM.fk(np.full(7, np.nan)), "q"),
    ("fk text", lambda: ARM.fk("abc"), "q"),
    ("fk unknown frame", lambda: ARM.fk(Q, frame="hand"), "frame"),
    ("jacobian unknown frame", lambda: ARM.body_jacobian(Q, frame="elbow2"), "frame"),
    ("jacobian inf", lambda: ARM.body_jacobian(np.full(7, np.inf)), "q"),
    ("jdot qdot shape", lambda: ARM.body_jacobian_dot(Q, np.zeros(3)), "qdot"),
    ("mass nan", lambda: ARM.mass_matrix([np.nan] * 7), "q"),
    ("coriolis qdot nan", lambda: ARM.coriolis_matrix(Q, [np.nan] * 7), "qdot"),
    ("gravity shape", lambda: ARM.gravity(np.zeros(8)), "q"),
    ("rnea qddot", lambda: ARM.inverse_dynamics(Q, Q, np.zeros(2)), "qddot"),
    ("aba tau", lambda: ARM.forward_dynamics(Q, Q, [np.inf] * 7), "tau"),
    ("terms qdot", lambda: ARM.dynamics_terms(Q, np.full(7, np.nan)), "qdot"),
    ("terms q list", lambda: ARM.dynamics_terms([0.0] * 6, Q), "q"),
    ("gravity vector", lambda: ARM.with_gravity([0.0, -9.81]), "gravity"),
    ("origins", lambda: ARM.joint_origins_world(np.zeros(2)), "q"),
    ("home not orthonormal", lambda: _screws(home_pose=NOT_ORTHONORMAL), "home_pose[:3, :3]"),
    ("home reflection", lambda: _screws(home_pose=REFLECTION), "home_pose[:3, :3]"),
    ("home shape", lambda: _screws(home_pose=np.eye(3)), "home_pose"),
    ("axis not unit", lambda: _screws(omegas=np.array([[0, 0, 1.0], [0, 2.0, 0]])), "omegas[1]"),
    ("axes shape", lambda: _screws(omegas=np.zeros((2, 2))), "omegas"),
    ("points shape", lambda: _screws(points=np.zeros((3, 3))), "points"),
    ("points nan", lambda: _screws(points=np.full((2, 3), np.nan)), "points"),
    ("inertias count", lambda: _screws(inertias=[GOOD_LINK]), "inertias"),
    (
        "mass zero",
        lambda: _screws(inertias=[GOOD_LINK, (0.0, np.zeros(3), np.eye(3))]),
        "inertias[1].mass",
    ),
    (
        "inertia not spd",
        lambda: _screws(inertias=[(1.0, np.zeros(3), -np.eye(3)), GOOD_LINK]),
        "inertias[0].inertia",
    ),
    (
        "inertia not symmetric",
        lambda: _screws(inertias=[(1.0, np.zeros(3), np.triu(np.ones((3, 3)))), GOOD_LINK]),
        "inertias[0].inertia",
    ),
    (
        "com shape",
        lambda: _screws(inertias=[(1.0, np.zeros(2), np.eye(3)), GOOD_LINK]),
        "inertias[0].com",
    ),
    ("link garbage", lambda: _screws(inertias=[3.0, GOOD_LINK]), "inertias[0]"),
    ("joint type", lambda: _screws(joint_types=["revolute", "screw"]), "joint_types[1]"),
    ("limits", lambda: _screws(joint_limits=([1.0, 0.0], [0.0, 1.0])), "joint_limits"),
    ("names", lambda: _screws(joint_names=["a", "a"]), "joint_names"),
    (
        "extra frame joint",
        lambda: _screws(extra_frames={"cam": (5, np.eye(4))}),
        "extra_frames['cam'][0]",
    ),
    ("urdf missing", lambda: Robot.from_urdf("/nonexistent/arm.urdf", tool_frame="x"), "path"),
    ("ik target", lambda: inverse_kinematics(ARM, NOT_ORTHONORMAL, Q), "T_target[:3, :3]"),
    ("ik q0", lambda: inverse_kinematics(ARM, np.eye(4), np.zeros(3)), "q0"),
    ("ik frame", lambda: inverse_kinematics(ARM, np.eye(4), Q, frame="foot"), "frame"),
    ("ik damping", lambda: inverse_kinematics(ARM, np.eye(4), Q, damping=-1.0), "damping"),
    (
        "ik iterations",
        lambda: inverse_kinematics(ARM, np.eye(4), Q, max_iterations=0),
        "max_iterations",
    ),
    ("planar q3", lambda: planar_2r(virtual_joint=True, q3_max=float("nan")), "q3_max"),
]


@pytest.mark.parametrize(("label", "call", "field"), CASES, ids=[c[0] for c in CASES])
def test_bad_input_raises_robot_error_naming_the_field(
    label: str, call: Callable[[], object], field: str
) -> None:
    with pytest.raises(RobotError) as info:
        call()
    assert isinstance(info.value, TossCatchError)
    assert isinstance(info.value, ValueError)
    assert info.value.field == field
    assert str(info.value).startswith(f"{field}: ")


def test_unknown_frame_message_lists_the_available_frames() -> None:
    with pytest.raises(RobotError) as info:
        ARM.fk(Q, frame="hand")
    message = str(info.value)
    assert "'hand'" in message
    for name in ("tool", "elbow", "joint7"):
        assert f"'{name}'" in message


def test_valid_inputs_are_accepted_as_lists_and_not_modified() -> None:
    q = [0.1] * 7
    T = ARM.fk(q)
    assert T.shape == (4, 4)
    q_arr = np.full(7, 0.1)
    ARM.dynamics_terms(q_arr, q_arr)
    np.testing.assert_array_equal(q_arr, 0.1)


def test_multi_dof_joints_are_rejected_naming_the_model() -> None:
    import pinocchio as pin

    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "floating")
    model.addFrame(pin.Frame("tool", jid, 0, pin.SE3.Identity(), pin.OP_FRAME))
    with pytest.raises(RobotError, match=r"^model: .*floating"):
        Robot(model)
    model1 = pin.Model()
    model1.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j")
    with pytest.raises(RobotError, match=r"^tool_frame: .*available frames"):
        Robot(model1, tool_frame="tool")
