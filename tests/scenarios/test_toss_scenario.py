"""The toss phase of Satici Sec. VII: paper numbers, the release, physics checks, bad input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tosscatch.bodies.projectile import desired_release_twist
from tosscatch.config import apply_overrides
from tosscatch.errors import ConfigError, GraspError
from tosscatch.robots import rodyman_right_arm
from tosscatch.scenarios.pizza.config import DEFAULT_Q0, PizzaParams
from tosscatch.scenarios.pizza.toss import fly_after_release, run_toss, toss_trajectories

TOSS_KEYS = (
    "desired_twist_unperturbed",
    "commanded_twist",
    "release_time",
    "release_twist",
    "release_position",
    "release_velocity_world",
    "max_constraint_residual",
    "min_normal_force",
    "friction_ok",
    "peak_joint_torque",
)


@pytest.fixture(scope="module")
def default_run():
    config = PizzaParams()
    return config, run_toss(config)


def test_paper_desired_twist_for_h_half_metre_and_five_turns() -> None:
    """Satici Sec. VII: V_d = [0, 0, 3.1321 m/s, 0, 0, 49.199 rad/s]."""
    V = desired_release_twist(0.5, 5.0, 9.81)
    np.testing.assert_allclose(V, [0.0, 0.0, 3.1321, 0.0, 0.0, 49.199], atol=5e-4)


def test_default_start_is_palm_up_at_the_stated_pose() -> None:
    T = rodyman_right_arm().fk(np.array(DEFAULT_Q0))
    np.testing.assert_allclose(T[:3, 3], [0.33, -0.25, 1.40], atol=1e-9)
    np.testing.assert_allclose(T[:3, 2], [0.0, 0.0, 1.0], atol=1e-9)


def test_release_twist_matches_the_commanded_twist_within_a_tenth_of_a_percent(default_run):
    _, result = default_run
    s = result.summary()
    assert result.released
    V_cmd = np.array(s["commanded_twist"])
    np.testing.assert_allclose(V_cmd, [0.1, -0.1, 3.1321, 0.75, -0.5, 49.199], atol=5e-4)
    err = np.abs(np.array(s["release_twist"]) - V_cmd).max()
    assert err <= 1e-3 * np.abs(V_cmd).max()
    # the release state is the dough's state, consistent with the body twist
    rel = result.release
    np.testing.assert_allclose(rel.twist_body, s["release_twist"], atol=1e-12)
    np.testing.assert_allclose(rel.p, s["release_position"])


def test_toss_lasts_about_as_long_as_in_the_paper(default_run) -> None:
    _, result = default_run
    assert 0.07 <= result.summary()["release_time"] <= 0.09


def test_toss_summary_has_the_contract_keys_and_small_constraint_residual(default_run):
    _, result = default_run
    s = result.summary()
    for key in TOSS_KEYS:
        assert key in s
    assert s["max_constraint_residual"] < 1e-8
    assert s["max_constraint_drift_per_step"] < 1e-8
    assert s["max_torque_residual"] < 1e-6
    assert s["peak_joint_torque"] == pytest.approx(np.abs(result.tau).max())


def test_twist_error_decays_monotonically_during_the_toss(default_run) -> None:
    _, result = default_run
    assert np.all(np.diff(result.twist_error) < 0.0)


def test_friction_status_is_consistent_with_the_forces_and_the_bound(default_run) -> None:
    """Default mu = 0.8 cannot spin a 30 cm dough to 49 rad/s in 0.08 s: reported, not hidden."""
    config, result = default_run
    s = result.summary()
    assert s["min_normal_force"] > 0.0  # every finger pushes
    assert s["friction_ok"] is False
    assert result.status == "friction_exceeded"
    # the controller-independent bound cannot exceed what the chosen distribution needed
    assert s["friction_mu_lower_bound"] <= s["max_tangential_to_normal_ratio"]
    assert s["friction_mu_lower_bound"] > config.fingers.mu


def test_enough_friction_gives_a_clean_toss() -> None:
    # with mu = 2.5 every tick's wrench is realisable; the status then follows the arm's
    # limits: the assumed RoDyMan limits are exceeded, an unlimited arm tosses cleanly
    config = apply_overrides(PizzaParams(), {"fingers": {"mu": 2.5}})
    result = run_toss(config)
    s = result.summary()
    assert s["friction_ok"] is True and s["mu_required"] <= 2.5
    assert result.status == "limits_exceeded"
    unlimited = rodyman_right_arm(gravity=config.gravity)
    unlimited.model.velocityLimit = np.full(7, np.inf)
    unlimited.model.effortLimit = np.full(7, np.inf)
    unlimited.model.lowerPositionLimit = np.full(7, -np.inf)
    unlimited.model.upperPositionLimit = np.full(7, np.inf)
    assert run_toss(config, robot=unlimited).status == "ok"


def test_limit_usage_is_recomputed_from_the_logged_trajectory() -> None:
    result = run_toss(PizzaParams())
    usage = result.summary()["limit_usage"]
    robot = rodyman_right_arm()
    speed = np.max(np.abs(result.qdot), axis=0) / robot.velocity_limits
    torque = np.max(np.abs(result.tau), axis=0) / robot.torque_limits
    lower, upper = robot.joint_limits
    finite = np.isfinite(lower)
    position = np.zeros(7)
    position[finite] = np.max(np.abs(result.q[:, finite]), axis=0) / upper[finite]
    np.testing.assert_allclose(usage["velocity"], speed, rtol=1e-12)
    np.testing.assert_allclose(usage["torque"], torque, rtol=1e-12)
    np.testing.assert_allclose(usage["position"], position, rtol=1e-12)  # symmetric ranges
    assert usage["within_limits"] == bool(max(speed.max(), torque.max(), position.max()) <= 1)


def test_a_toss_that_needs_a_pulling_finger_is_reported() -> None:
    """Commanding a downward release faster than gravity needs the fingers to pull."""
    config = apply_overrides(PizzaParams(), {"toss": {"twist_perturbation": [0, 0, -6, 0, 0, 0]}})
    result = run_toss(config)
    assert result.status == "pulling_finger"
    assert result.summary()["min_normal_force"] < 0.0


def test_a_gain_too_slow_for_the_workspace_stops_with_a_status() -> None:
    K = [[20.0 if i == j else 0.0 for j in range(6)] for i in range(6)]
    result = run_toss(apply_overrides(PizzaParams(), {"toss": {"K_d": K}}))
    assert result.status in ("arm_singular", "not_released")
    assert not result.released
    assert result.summary()["release_time"] is None


def test_flight_returns_to_release_height_after_table_one_time(default_run) -> None:
    config, result = default_run
    flight = fly_after_release(config, result)
    assert flight is not None
    v_z = result.release.v[2]
    assert flight.summary["duration"] == pytest.approx(2 * v_z / 9.81, abs=1e-3)
    assert flight.summary["apex_height_above_release"] == pytest.approx(
        v_z**2 / (2 * 9.81), rel=1e-3
    )
    assert flight.trajectory.p[-1, 2] == pytest.approx(result.release.p[2], abs=1e-6)


def test_trajectories_follow_the_run_folder_contract(default_run) -> None:
    config, result = default_run
    flight = fly_after_release(config, result)
    traj, series = toss_trajectories(config, result, flight)
    n = traj["t"].shape[0]
    assert traj["q"].shape == (n, 7)
    assert traj["arm_points_world"].shape == (n, 9, 3)
    assert traj["T_world_tool"].shape == (n, 4, 4)
    assert traj["T_world_dough"].shape == (n, 4, 4)
    assert traj["dough_radius"].shape == (n,)
    assert traj["dough_thickness"].shape == (n,)
    assert traj["finger_points_world"].shape == (n, 3, 3)
    assert traj["phase"].dtype == np.int8
    assert set(np.unique(traj["phase"])) == {0, 1}
    assert np.all(np.diff(traj["t"]) > 0)
    # during the toss, the fingertips are on the dough's lower face
    k0 = result.t.size - 1
    tips = traj["finger_points_world"][k0]
    offsets = np.linalg.inv(traj["T_world_dough"][k0]) @ np.c_[tips, np.ones(3)].T
    np.testing.assert_allclose(offsets[2], -config.dough.thickness / 2, atol=1e-9)
    # Fig. 2a: ~5 turns by the time the dough is back at the release height
    assert series["yaw_angle"][-1] / (2 * np.pi) > 4.0


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"toss": {"h_d": 0.0}}, "toss.h_d"),
        ({"toss": {"h_d": -0.5}}, "toss.h_d"),
        ({"toss": {"n_d": -1.0}}, "toss.n_d"),
        ({"toss": {"K_d": [[1.0, 2.0, 0, 0, 0, 0]] + [[0.0] * 6] * 5}}, "toss.K_d"),
        (
            {"toss": {"K_d": [[-1.0 if i == j else 0.0 for j in range(6)] for i in range(6)]}},
            "toss.K_d",
        ),
        ({"fingers": {"radius_fraction": 1.3}}, "fingers.radius_fraction"),
        ({"fingers": {"mu": 0.0}}, "fingers.mu"),
        ({"dough": {"mass": -1.0}}, "dough.mass"),
        ({"toss": {"substeps": 0}}, "toss.substeps"),
    ],
)
def test_bad_parameters_name_the_field(overrides, field: str) -> None:
    config = apply_overrides(PizzaParams(), overrides)
    with pytest.raises(ConfigError) as info:
        run_toss(config)
    assert info.value.field == field


def test_a_layout_that_does_not_fix_the_dough_is_an_error() -> None:
    config = dataclasses.replace(
        PizzaParams(), fingers=dataclasses.replace(PizzaParams().fingers, count=2)
    )
    with pytest.raises(GraspError) as info:
        run_toss(config)
    assert info.value.field == "fingers"


def test_sampled_closed_loop_follows_the_continuous_exponential(default_run) -> None:
    """With hold compensation the 1 kHz loop tracks exp(-K_d t) |e_0| within 2 %."""
    config, result = default_run
    k = config.toss.K_d_matrix[0, 0]
    ideal = result.twist_error[0] * np.exp(-k * (result.t - result.t[0]))
    np.testing.assert_allclose(result.twist_error, ideal, rtol=0.02)


@pytest.mark.soak
@pytest.mark.parametrize("seed", range(20))
def test_soak_random_layouts_gains_and_targets(seed: int) -> None:
    """Random finger rings, SPD gains and targets: the outcome is a status, the constraint
    residual stays tiny, and a released dough has the commanded twist within tolerance.

    Run with ``pytest -m soak tests/scenarios/test_toss_scenario.py``.
    """
    rng = np.random.default_rng(1000 + seed)
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    K = Q @ np.diag(rng.uniform(80.0, 140.0, size=6)) @ Q.T
    overrides = {
        "fingers": {
            "count": int(rng.integers(3, 6)),
            "radius_fraction": float(rng.uniform(0.3, 0.95)),
            "phase_deg": float(rng.uniform(0.0, 360.0)),
        },
        "toss": {
            "h_d": float(rng.uniform(0.2, 0.6)),
            "n_d": float(rng.uniform(0.0, 5.0)),
            "K_d": [list(map(float, row)) for row in 0.5 * (K + K.T)],
        },
    }
    result = run_toss(apply_overrides(PizzaParams(), overrides))
    s = result.summary()
    assert result.status in {"ok", "friction_exceeded", "pulling_finger", "arm_singular"}
    assert s["max_constraint_residual"] < 1e-8
    if result.released:
        assert s["release_twist_error_norm"] < PizzaParams().toss.release_tolerance


def test_a_preload_no_finger_forces_can_keep_is_reported() -> None:
    # at the release the fingers carry about 0.85 N each (the least normal force of the
    # distribution): no forces keep all three at 2 N, whatever mu
    config = apply_overrides(PizzaParams(), {"fingers": {"min_normal_force": 2.0}})
    result = run_toss(config)
    assert result.status == "below_min_normal_force"
    assert result.summary()["mu_required"] is None
    light = apply_overrides(PizzaParams(), {"fingers": {"min_normal_force": 0.1}})
    assert (
        run_toss(light).summary()["mu_required"] >= run_toss(PizzaParams()).summary()["mu_required"]
    )
