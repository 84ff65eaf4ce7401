"""The pizza pipeline's ``robot``: the arm the config builds, and bad arms refused up front.

The reference for the arm a ``[robot]`` table builds is Pinocchio's model of the whole URDF
(``pin.buildModelFromUrdf``, no reduction, no mounting), with the mounting pose and the tool
offset composed here from SciPy's extrinsic x-y-z Euler angles (the URDF's roll-pitch-yaw).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from robot_support import needs_erd, usage_from_samples
from tosscatch.cli import main
from tosscatch.config import apply_overrides
from tosscatch.errors import ConfigError
from tosscatch.robots import CATALOGUE, example_robot_data_dir, rodyman_right_arm
from tosscatch.scenarios.pizza import PizzaConfig
from tosscatch.scenarios.pizza.arm import RODYMAN_Q0
from tosscatch.scenarios.pizza.config import PizzaParams, RobotParams
from tosscatch.scenarios.pizza.flight import reach_ball


def _pose(xyz: tuple[float, ...], rpy: tuple[float, ...]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()  # extrinsic: R_z(y) R_y(p) R_x(r)
    T[:3, 3] = xyz
    return T


_BASE = ((0.1, -0.2, 0.9), (0.2, -0.1, 0.7))
_TOOL = ((0.01, -0.02, 0.07), (0.0, 0.3, -0.5))


@needs_erd
def test_a_robot_table_mounts_the_panda_as_pinocchios_model_of_the_file_says() -> None:
    table = {
        "robot": {
            "name": "panda",
            "base_xyz": list(_BASE[0]),
            "base_rpy": list(_BASE[1]),
            "tool_xyz": list(_TOOL[0]),
            "tool_rpy": list(_TOOL[1]),
            "velocity_limits": {"panda_joint7": 2.0},
        }
    }
    cfg = apply_overrides(PizzaConfig(), table).validate()
    robot = cfg.arm()
    full = pin.buildModelFromUrdf(str(example_robot_data_dir() / CATALOGUE["panda"].urdf))
    data = full.createData()
    names = [f"panda_joint{i}" for i in range(1, 8)]
    assert robot.joint_names == names
    T_wb, T_et = _pose(*_BASE), _pose(*_TOOL)
    fid = full.getFrameId("panda_hand")
    rng = np.random.default_rng(3)
    lo, hi = robot.position_limits
    for _ in range(8):
        q = rng.uniform(lo, hi)
        qf = pin.neutral(full)
        qf[:7] = q  # the fingers (last two) closed
        pin.framesForwardKinematics(full, data, qf)
        np.testing.assert_allclose(robot.fk(q), T_wb @ data.oMf[fid].homogeneous @ T_et, atol=1e-10)
        # Gravity along the world's -z is R_wb^T (0, 0, -g) in the tilted base's frame.
        full.gravity.linear = T_wb[:3, :3].T @ np.array([0.0, 0.0, -cfg.gravity])
        g_full = pin.computeGeneralizedGravity(full, data, qf)[:7]
        np.testing.assert_allclose(robot.gravity(q), g_full, atol=1e-9)
    ids = [full.getJointId(n) for n in names]
    idx = [full.joints[j].idx_q for j in ids]
    np.testing.assert_array_equal(robot.position_limits[0], full.lowerPositionLimit[idx])
    np.testing.assert_array_equal(robot.position_limits[1], full.upperPositionLimit[idx])
    np.testing.assert_array_equal(robot.torque_limits, full.effortLimit[idx])
    expected_v = full.velocityLimit[idx].copy()
    expected_v[6] = 2.0  # the config's override replaces the file's 2.61 rad/s
    np.testing.assert_array_equal(robot.velocity_limits, expected_v)


def test_a_plain_robot_value_is_the_name_and_the_toss_start_follows_the_arm() -> None:
    cfg = apply_overrides(PizzaConfig(), {"robot": "rodyman"}).validate()
    assert cfg.robot == RobotParams()
    assert cfg.q0 == RODYMAN_Q0  # RoDyMan's start since the first release
    params = apply_overrides(PizzaParams(), {"robot": "rodyman"}).validate()
    assert params.q0 == RODYMAN_Q0


@needs_erd
@pytest.mark.parametrize("name", ["panda", "ur5", "talos_left_arm"])
def test_a_catalogue_arm_starts_palm_up_at_its_home(name: str) -> None:
    cfg = apply_overrides(PizzaConfig(), {"robot": name}).validate()
    robot = cfg.arm()
    assert len(cfg.q0) == robot.n == (6 if name == "ur5" else 7)
    np.testing.assert_array_equal(cfg.q0, robot.home_configuration)
    T = robot.fk(cfg.q0)
    assert T[2, 2] == pytest.approx(1.0, abs=1e-6)  # palm up: tool z along world z
    setup = cfg.toss_setup()
    assert setup.q0 == cfg.q0


def test_the_chain_reach_ball_equals_rodymans_screw_formula() -> None:
    # Two computations of the catch's reach ball on the one arm that has both: the screw
    # parameters (l0, l1, l2, l3) and the joint origins at its home configuration.
    robot = rodyman_right_arm()
    centre, radius = reach_ball(robot, 0.9)
    p = robot.params
    origins = robot.joint_origins_world(robot.home_configuration)
    np.testing.assert_allclose(origins[2], [0.0, -p["l0y"], p["l0z"]], atol=1e-12)
    from tosscatch.scenarios.pizza import flight

    c2, r2 = flight._reach_ball_of_chain(robot, 0.9)
    np.testing.assert_allclose(c2, centre, atol=1e-12)
    assert r2 == pytest.approx(radius, abs=1e-12)


# ------------------------------------------------------------------ refused up front

_LINK = (
    '<link name="{n}"><inertial><mass value="1"/><origin xyz="0 0 0.1"/>'
    '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
)


def _urdf(tmp_path: Path, j2_limit: str) -> Path:
    text = f"""<robot name="two">
  {_LINK.format(n="base")}{_LINK.format(n="l1")}{_LINK.format(n="l2")}
  <link name="hand"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="2" effort="30"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>{j2_limit}</joint>
  <joint name="fix" type="fixed"><parent link="l2"/><child link="hand"/>
    <origin xyz="0 0 0.25"/></joint>
</robot>"""
    path = tmp_path / "two.urdf"
    path.write_text(text)
    return path


def _refused(tmp_path: Path, args: list[str], toml: str | None, capsys) -> str:
    """Run ``tosscatch ARGS``; assert exit 2, one ``error: robot...`` line, nothing written."""
    out = tmp_path / "run"
    extra = []
    if toml is not None:
        (tmp_path / "c.toml").write_text(toml)
        extra = ["--config", str(tmp_path / "c.toml")]
    assert main([*args, *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert not out.exists()
    return err


@pytest.mark.parametrize("command", ["pizza", "toss"])
def test_bad_robot_values_are_refused_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    good = '<limit lower="-2" upper="2" velocity="3" effort="10"/>'
    path = _urdf(tmp_path, good)
    missing = tmp_path / "none.urdf"
    err = _refused(tmp_path, [command, "--robot", str(missing)], None, capsys)
    assert err == f"error: robot: URDF file '{missing}' does not exist"
    toml = f'[robot]\nname = "{missing}"\nee_frame = "hand"\n'
    err = _refused(tmp_path, [command], toml, capsys)
    assert err == f"error: robot: URDF file '{missing}' does not exist"
    err = _refused(tmp_path, [command, "--robot", "kuka"], None, capsys)
    assert err.startswith("error: robot: unknown robot 'kuka'")
    err = _refused(tmp_path, [command, "--robot", str(path)], None, capsys)
    assert err.startswith("error: robot: ee_frame: required")
    toml = f'[robot]\nname = "{path}"\nee_frame = "palm"\n'
    err = _refused(tmp_path, [command], toml, capsys)
    assert err.startswith("error: robot: ee_frame: ") and "hand" in err  # lists the frames
    no_velocity = _urdf(tmp_path, '<limit lower="-2" upper="2" effort="10"/>')
    toml = f'[robot]\nname = "{no_velocity}"\nee_frame = "hand"\n'
    err = _refused(tmp_path, [command], toml, capsys)
    assert err.startswith("error: robot: velocity_limits: joint 'j2' has no velocity")
    assert "[robot.velocity_limits]" in err
    err = _refused(tmp_path, [command, "--robot", "rodyman"], '[robot]\nee_frame = "x"\n', capsys)
    assert err.startswith("error: robot: ee_frame: rodyman is built from screws")


def test_a_urdf_limit_supplied_by_the_config_is_accepted(tmp_path: Path) -> None:
    path = _urdf(tmp_path, '<limit lower="-2" upper="2" effort="10"/>')
    table = {
        "robot": {"name": str(path), "ee_frame": "hand", "velocity_limits": {"j2": 4.0}},
        "q0": [0.0, 0.1],
    }
    robot = apply_overrides(PizzaConfig(), table).validate().arm()
    assert robot.n == 2 and robot.velocity_limits.tolist() == [2.0, 4.0]


@needs_erd
def test_a_toss_start_of_the_wrong_arm_is_refused() -> None:
    cfg = apply_overrides(PizzaConfig(), {"robot": "ur5", "q0": list(RODYMAN_Q0)})
    with pytest.raises(ConfigError) as info:
        cfg.validate()
    assert info.value.field == "q0" and "6 entries" in str(info.value)
    cfg = apply_overrides(PizzaConfig(), {"robot": "ur5", "q0": [0.0, 0.0, 0.0, 0.0, 0.0, 7.0]})
    with pytest.raises(ConfigError) as info:
        cfg.validate()
    assert info.value.field == "q0[5]"


# ------------------------------------------------------------------ a run per arm

# A feasible cell of each arm's toss_feasibility_map (README, "Your own arm"), perturbation 0.
_TARGETS = {"panda": (0.05, 0.05), "ur5": (0.1, 0.1)}


def _short_run(name: str):
    from tosscatch.scenarios.pizza import run_pizza

    h_d, n_d = _TARGETS[name]
    # Default rates (the catch at 250 Hz diverges on the Panda's light wrist: non_finite);
    # the run is short anyway, about 0.2 s simulated.
    table = {"robot": name, "toss": {"h_d": h_d, "n_d": n_d, "twist_perturbation": [0.0] * 6}}
    return run_pizza(apply_overrides(PizzaConfig(), table))


def _brake(toss):
    return toss.brake.q, toss.brake.qdot, toss.brake.tau


@needs_erd
@pytest.mark.parametrize("name", sorted(_TARGETS))
def test_a_short_run_on_the_arm_reports_the_limits_its_samples_use(name: str) -> None:
    result = _short_run(name)
    robot, toss, flight = result.robot, result.toss, result.flight
    assert robot.n == (6 if name == "ur5" else 7) and toss.q.shape[1] == robot.n
    assert toss.release is not None and flight is not None
    np.testing.assert_array_equal(toss.q[0], robot.home_configuration)
    q, qd, tau = toss.q, toss.qdot, toss.tau
    if toss.brake is not None:  # the planned toss's usage covers its executed brake too
        q, qd, tau = (np.vstack([a, b]) for a, b in zip((q, qd, tau), _brake(toss), strict=True))
    phases = [(toss.report.limit_usage, q, qd, tau)]
    if result.catch is not None:  # a run that blew up in flight has no catch to account
        phases.append((result.catch.limit_usage, flight.arm.q, flight.arm.qdot, flight.arm.tau))
    else:
        assert result.status in ("non_finite", "timeout", "no_catch", "unreachable")
    for reported, q, qd, tau in phases:
        ours = usage_from_samples(robot, q, qd, tau)
        for kind in ("position", "velocity", "torque"):
            np.testing.assert_allclose(getattr(reported, kind), ours[kind], rtol=1e-12)
        within = max(float(np.max(u)) for u in ours.values()) <= 1.0
        assert reported.within == within
    if result.status == "caught":  # the run says ok only within every limit
        assert all(p[0].within for p in phases)
    if toss.report.friction_ok and not toss.report.limit_usage.within:
        assert toss.status == "limits_exceeded"
    trajectories = result.trajectories
    assert trajectories["arm_points_world"].shape[1] == robot.n + 2
