"""The RoDyMan arm: parameters, the paper's catch pose is reachable, the palm-up home pose."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.errors import RobotError
from tosscatch.robots import (
    dynamic_manipulability,
    inverse_kinematics,
    rodyman_home_configuration,
    rodyman_right_arm,
)

# Satici Sec. VII: interception pose of the tool and dough position at t_f = 0.729 s.
P_CATCH = np.array([0.48, -0.38, 1.46])
R_CATCH = np.array(
    [
        [0.77963, -0.50743, -0.36686],
        [0.61235, 0.74053, 0.27684],
        [0.13116, -0.44048, 0.88813],
    ]
)
P_DOUGH = np.array([0.31331, -0.26305, 1.6793])


def _orthonormalise(R: np.ndarray) -> np.ndarray:
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt


def _pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def test_params_are_exposed_read_only() -> None:
    robot = rodyman_right_arm()
    for key in ("l0y", "l0z", "l1", "l2", "l3"):
        assert robot.params[key] > 0.0
    with pytest.raises(TypeError):
        robot.params["l1"] = 1.0  # type: ignore[index]
    assert robot.n == 7
    assert robot.joint_names == [f"joint{i}" for i in range(1, 8)]
    assert {"tool", "shoulder", "elbow", "wrist"} <= set(robot.frame_names)


def test_overrides_change_the_lengths_and_unknown_keys_raise() -> None:
    robot = rodyman_right_arm(l1=0.35)
    assert robot.params["l1"] == 0.35
    assert robot.home_pose[2, 3] == pytest.approx(
        robot.params["l0z"] - 0.35 - robot.params["l2"] - robot.params["l3"]
    )
    with pytest.raises(RobotError, match="valid keys"):
        rodyman_right_arm(l9=0.1)


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"l1": -0.3}, "l1"),
        ({"l1": 0.0}, "l1"),
        ({"l1": "0.3"}, "l1"),
        ({"l2": float("nan")}, "l2"),
        ({"m_hand": -1.0}, "m_hand"),
        ({"m_upper_arm": True}, "m_upper_arm"),
        ({"com_hand": 1.5}, "com_hand"),
        ({"gravity": -9.81}, "gravity"),
        ({"wrist_roll_speed_limit": 0.0}, "wrist_roll_speed_limit"),
    ],
)
def test_builder_parameters_are_validated_under_the_names_passed(
    overrides: dict[str, object], field: str
) -> None:
    with pytest.raises(RobotError) as info:
        rodyman_right_arm(**overrides)  # type: ignore[arg-type]
    assert info.value.field == field
    assert str(info.value).startswith(f"{field}: ")


def test_boundary_values_of_the_builder_ranges_are_accepted() -> None:
    robot = rodyman_right_arm(gravity=0.0, com_hand=1.0, l0y=-0.3)
    assert np.allclose(robot.gravity_vector, 0.0)
    assert robot.params["l0y"] == -0.3


def test_paper_catch_pose_is_reachable_away_from_singularities() -> None:
    """The paper's R(t_f) is orthonormal only to ~2e-4 (5 printed digits): project it first."""
    R = _orthonormalise(R_CATCH)
    assert np.abs(R - R_CATCH).max() < 1e-4
    robot = rodyman_right_arm()
    result = inverse_kinematics(robot, _pose(R, P_CATCH), rodyman_home_configuration())
    assert result.converged, result
    T = robot.fk(result.q)
    assert np.linalg.norm(T[:3, 3] - P_CATCH) < 1e-9
    J = robot.body_jacobian(result.q)
    sigma = np.linalg.svd(J, compute_uv=False)
    assert sigma.min() > 0.05  # [m/rad or rad/rad] well away from a singularity
    assert dynamic_manipulability(robot, result.q) > 0.0
    # The wrist is not at full stretch from the shoulder.
    p = robot.params
    reach = np.linalg.norm(
        robot.fk(result.q, "wrist")[:3, 3] - robot.fk(result.q, "shoulder")[:3, 3]
    )
    assert reach < 0.95 * (p["l1"] + p["l2"])


def test_dough_position_is_reachable_with_the_catch_orientation() -> None:
    robot = rodyman_right_arm()
    target = _pose(_orthonormalise(R_CATCH), P_DOUGH)
    result = inverse_kinematics(robot, target, rodyman_home_configuration())
    assert result.converged, result


def test_home_configuration_holds_the_dough_palm_up() -> None:
    robot = rodyman_right_arm()
    q = rodyman_home_configuration()
    T = robot.fk(q)
    np.testing.assert_allclose(T[:3, 2], [0.0, 0.0, 1.0], atol=1e-15)  # tool z up
    np.testing.assert_allclose(T[:3, :3], np.diag([-1.0, -1.0, 1.0]), atol=1e-15)
    p = robot.params
    np.testing.assert_allclose(
        T[:3, 3], [p["l2"], -p["l0y"], p["l0z"] - p["l1"] + p["l3"]], atol=1e-15
    )
    sigma = np.linalg.svd(robot.body_jacobian(q), compute_uv=False)
    assert sigma.min() > 0.05
