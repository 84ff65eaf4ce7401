"""The full pizza scenario (Satici Sec. VII) with the paper's toss and ``stop`` catch.

Contracts: with estimation noise on and the dough flying in air, the paper preset's tool
reaches the true catch point (``l_h`` under the true dough) within 5 mm and aligns its z-axis
with the dough's within 1 degree at t_f, for the default seed and seeds 0-9, and reports the
impact there as needing contact simulation (the rigid grasp cannot resolve it); so it does in
the paper's vacuum; the summary's distance to the vacuum flight is the closed form's;
the run is reproducible from its seed; the trajectories follow the run-folder contract; a
throw that leaves the workspace ends with a failure status and a reason; bad configuration
raises a ConfigError naming the field.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tosscatch.errors import ConfigError
from tosscatch.scenarios.pizza import PizzaConfig, PizzaResult, paper_preset, run_pizza


@pytest.fixture(scope="module")
def default_run() -> PizzaResult:
    return run_pizza(paper_preset())


def test_default_run_catches_the_dough_within_the_targets(default_run: PizzaResult) -> None:
    res = default_run
    assert res.config.camera.noise
    c = res.catch
    # the paper's idealised toss enforces no limits, and the arm exceeds them before contact
    assert c is not None and c.status == "caught" and c.outcome == "limits_exceeded", res.reason
    assert not c.limit_usage.within
    assert c.impact is not None and c.impact.needs_contact_simulation
    # the paper's toss needs more friction than the fingers have: the headline says so
    assert res.toss.status == "friction_exceeded"
    assert res.status == "toss_friction_exceeded" and not res.ok
    assert c.z_axis_angle_deg < 1.0
    assert c.position_error_m < 0.005
    # recompute the two numbers from the reported poses (independently of the run's code)
    R_tool, R_dough = np.array(c.R_tool), np.array(c.R_dough)
    angle = math.degrees(math.acos(np.clip(R_tool[:, 2] @ R_dough[:, 2], -1.0, 1.0)))
    assert angle == pytest.approx(c.z_axis_angle_deg, abs=1e-9)
    p_catch = np.array(c.p_dough) - res.config.l_h * R_dough[:, 2]
    err = float(np.linalg.norm(np.array(c.p_tool) - p_catch))
    assert err == pytest.approx(c.position_error_m, abs=1e-12)
    # the catch is in the dough's descent, after the release
    assert c.t_f > c.t_release > 0.0
    assert c.replans > 5
    assert c.revolutions > 0.0


def _assert_paper_catch(res: PizzaResult) -> None:
    """The paper preset's catch: geometrically caught within the targets at t_f, its outcome
    the stop mode's unresolved impact, or limits_exceeded exactly when the usage exceeds them."""
    assert res.catch is not None and res.catch.outcome in (
        "limits_exceeded",
        "impact_unresolved",
    ), res.reason
    assert (res.catch.outcome == "limits_exceeded") == (not res.catch.limit_usage.within)
    assert res.catch.status == "caught"  # the geometric catch at t_f
    assert res.catch.z_axis_angle_deg < 1.0
    assert res.catch.position_error_m < 0.005


@pytest.mark.parametrize("seed", range(1, 10))
def test_other_noise_seeds_catch_within_the_targets(seed: int) -> None:
    """The targets hold in air for other camera-noise draws, not only the default seed (on the
    paper's throw, whose toss takes a tenth of the planned one's time to simulate)."""
    res = run_pizza(dataclasses.replace(paper_preset(), seed=seed))
    assert res.config.aero.enabled
    _assert_paper_catch(res)


@pytest.fixture(scope="module")
def paper_run() -> PizzaResult:
    return run_pizza(paper_preset())


def test_the_air_moves_the_dough_away_from_the_vacuum_flight(paper_run: PizzaResult) -> None:
    """The summary's vacuum flight is the closed form from the release; drag lowers the dough
    (on the paper's 0.5 m throw: the default planned toss flies 0.17 s, too short to tell)."""
    from tosscatch.bodies import DoughState, predict
    from tosscatch.scenarios.pizza import make_dough

    default_run = paper_run

    c = default_run.catch
    assert c is not None
    air = c.flight_vs_vacuum
    assert air.air
    toss = default_run.toss.report
    t_r = toss.release_time
    # the release state from the toss summary, flown in a vacuum by the closed form
    R_r = np.array(default_run.trajectories["T_world_dough"][toss.ticks][:3, :3])
    V = np.array(toss.release_twist)
    release = DoughState(
        p=toss.release_position, v=toss.release_velocity_world, R=R_r, omega=V[3:], t=t_r
    )
    dough = make_dough(default_run.config.dough, stretch_start=t_r)
    vacuum = predict(dough, release, c.t_f - t_r, default_run.config.gravity)
    assert np.allclose(air.p_vacuum, vacuum.p, atol=1e-6)
    gap = np.linalg.norm(np.array(c.p_dough) - vacuum.p)
    assert air.position_m == pytest.approx(gap, abs=1e-6)
    # drag on a face-on disc (about 1 m/s^2 at 3 m/s) over ~0.45 s: centimetres, downwards
    assert 0.01 < air.position_m < 0.2
    assert air.height_m < -0.01
    # the estimator's drag coefficient moved towards the truth (the model's value) from its
    # prior, and its reported std shrank below the prior's 20 %
    k = c.aero_coefficients
    assert k is not None and k.true is not None
    assert k.std[1] < 0.2 * k.true[1]
    assert abs(k.estimated[1] - k.true[1]) < 3.0 * k.std[1]
    assert any(note.startswith("Flight: ours flies in air") for note in default_run.differences)


def test_the_paper_vacuum_still_catches() -> None:
    """The paper's vacuum, from the preset file ``examples/pizza_vacuum.toml``."""
    from pathlib import Path

    from tosscatch.config import apply_overrides, load_toml

    preset = Path(__file__).resolve().parents[2] / "examples" / "pizza_vacuum.toml"
    res = run_pizza(apply_overrides(paper_preset(), load_toml(preset)))
    assert not res.config.aero.enabled
    _assert_paper_catch(res)
    air = res.catch.flight_vs_vacuum
    assert not air.air and res.catch.aero_coefficients is None
    assert air.position_m < 5e-5  # RKMK4 at 5 ms against the closed form
    assert not any(note.startswith("Flight:") for note in res.differences)


def test_manipulability_dips_during_the_toss(paper_run: PizzaResult) -> None:
    """On the paper's toss (the planned toss's wrist holds still while the dough spins up)."""
    default_run = paper_run
    assert default_run.catch is not None
    w = default_run.catch.manipulability
    assert w.min < w.start
    assert w.min <= w.end


def test_our_catch_time_costs_no_more_than_the_papers(paper_run: PizzaResult) -> None:
    """On the release plan's problem, J at our t_f is at most J at the paper's t_f (on the
    paper's toss: after the planned toss's 1.6 s the paper's t_f is before the release)."""
    default_run = paper_run
    assert default_run.catch is not None
    cmp = default_run.catch.first_plan_cost_at_paper_t_f
    assert cmp is not None
    assert cmp.paper_time_admissible is True
    assert cmp.cost_ours <= cmp.cost_paper_t_f
    notes = default_run.summary()["differences_from_paper"]
    assert any(note.startswith("Catch time:") for note in notes)


def test_trajectories_follow_the_run_folder_contract(default_run: PizzaResult) -> None:
    tr = default_run.trajectories
    t = tr["t"]
    n = t.size
    assert np.all(np.diff(t) > 0.0)
    assert default_run.catch is not None
    assert t[-1] == pytest.approx(default_run.catch.t_f, abs=1e-12)
    assert tr["q"].shape == (n, 7)
    assert tr["arm_points_world"].shape[0] == n and tr["arm_points_world"].shape[2] == 3
    for key in ("T_world_tool", "T_world_dough"):
        assert tr[key].shape == (n, 4, 4)
        assert np.allclose(tr[key][:, 3], [0.0, 0.0, 0.0, 1.0])
    assert tr["finger_points_world"].shape == (n, 3, 3)
    assert tr["dough_radius"].shape == (n,) and tr["dough_thickness"].shape == (n,)
    assert tr["phase"].dtype == np.int8
    assert set(np.unique(tr["phase"])) == {0, 1, 2} and tr["phase"][-1] == 2
    assert np.all(np.diff(tr["phase"]) >= 0)
    assert tr["T_world_tool_catch"].shape == (4, 4)
    for value in tr.values():
        assert np.all(np.isfinite(value))
    # the logged tool pose is the forward kinematics of the logged joints
    from tosscatch.robots import rodyman_right_arm

    robot = rodyman_right_arm()
    for k in (0, n // 2, n - 1):
        assert np.allclose(robot.fk(tr["q"][k]), tr["T_world_tool"][k], atol=1e-9)


def test_summary_has_the_contract_keys(default_run: PizzaResult) -> None:
    s = default_run.summary()
    assert {"status", "toss", "catch", "params", "seed", "paper", "timing"} <= set(s)
    assert s["toss"] == default_run.toss.summary()
    assert s["catch"]["status"] == "caught" and s["status"] == "toss_friction_exceeded"
    assert s["catch"]["outcome"] == "limits_exceeded"
    assert s["catch"]["mode"] == "stop" and s["catch"]["absorb"] is None
    for key in (
        "t_f",
        "p_dough",
        "R_dough",
        "p_tool",
        "R_tool",
        "z_axis_angle_deg",
        "position_error_m",
        "revolutions",
        "manipulability",
    ):
        assert key in s["catch"]
    assert set(s["catch"]["manipulability"]) == {"start", "min", "end"}
    assert np.array(s["catch"]["R_tool"]).shape == (3, 3)
    shares = s["timing"]["shares"]
    assert {"planning", "control", "dynamics"} <= set(shares)
    assert sum(shares.values()) == pytest.approx(1.0, abs=1e-9)


def test_a_throw_out_of_the_workspace_fails_with_a_reason() -> None:
    base = paper_preset()  # the paper's toss law applies the twist perturbation
    toss = dataclasses.replace(base.toss, twist_perturbation=(2.5, -0.1, 0.0, 0.75, -0.5, 0.0))
    res = run_pizza(dataclasses.replace(base, toss=toss))
    assert res.flight is not None and res.catch is None
    assert res.flight.status in ("unreachable", "no_catch"), res.flight.reason
    # the headline is the first phase that failed; the flight's failure is in the reason
    expected = res.flight.status if res.toss.status == "ok" else f"toss_{res.toss.status}"
    assert res.status == expected
    assert res.flight.status in res.reason
    assert not res.ok


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"camera": {"rate": -1.0}}, "camera.rate"),
        ({"catch": {"alpha": 1.5}}, "catch.alpha"),
        ({"catch": {"integrator": "verlet"}}, "catch.integrator"),
        ({"seed": -3}, "seed"),
        ({"aero": {"air_density": -1.0}}, "aero.air_density"),
        ({"aero": {"c_d0": 2.0}}, "aero.c_d90"),
        ({"release": {"sigma_v": 0.0}}, "release.sigma_v"),
    ],
)
def test_out_of_range_values_name_the_field(change: dict, field: str) -> None:
    from tosscatch.config import apply_overrides

    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        apply_overrides(PizzaConfig(), change).validate()


def test_unknown_key_names_it() -> None:
    from tosscatch.config import apply_overrides

    with pytest.raises(ConfigError, match=r"camera\.fps"):
        apply_overrides(PizzaConfig(), {"camera": {"fps": 100}})


def test_a_toss_that_never_releases_ends_with_toss_failed() -> None:
    base = paper_preset()  # the paper's toss law runs until max_duration
    toss = dataclasses.replace(base.toss, max_duration=0.01)
    res = run_pizza(dataclasses.replace(base, toss=toss))
    assert res.status == "toss_failed"
    assert "not_released" in res.reason
    assert res.catch is None and res.flight is None
    assert res.summary()["catch"] == {}
    assert res.trajectories["t"].size == res.toss.report.ticks + 1


def test_a_non_finite_torque_stops_the_run_with_an_explicit_status(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from tosscatch.scenarios.pizza import flight

    real = flight.catch_torque_unchecked
    calls = {"n": 0}

    def poisoned(*args, **kwargs):  # type: ignore[no-untyped-def]
        cmd = real(*args, **kwargs)
        calls["n"] += 1
        if calls["n"] == 20:
            return dataclasses.replace(cmd, tau=np.full_like(cmd.tau, np.nan))
        return cmd

    monkeypatch.setattr(flight, "catch_torque_unchecked", poisoned)
    res = run_pizza(paper_preset())
    assert res.flight is not None and res.flight.status == "non_finite"
    assert "torque" in res.flight.reason and "non_finite" in res.reason
    assert res.catch is None and not res.ok
    assert np.all(np.isfinite(res.trajectories["q"]))


def test_hand_clearance_is_recomputed_from_the_run_folder(default_run: PizzaResult) -> None:
    # each fingertip's and the palm's depth below the dough's lower face, by plain loops over
    # the logged flight samples, against the summary's minimum
    assert default_run.catch is not None
    tr, clear = default_run.trajectories, default_run.catch.hand_clearance
    t_f = default_run.catch.t_f
    t_start = default_run.catch.t_release + clear.start_window_s
    best = first = math.inf
    for k in np.flatnonzero((tr["phase"] == 1) & (tr["t"] < t_f - clear.window_before_t_f_s)):
        T = tr["T_world_dough"][k]
        n, c = T[:3, 2], T[:3, 3]
        for p in [*tr["finger_points_world"][k], tr["T_world_tool"][k][:3, 3]]:
            depth = float(n @ (c - p)) - 0.5 * tr["dough_thickness"][k]
            if np.linalg.norm((c - p) - (n @ (c - p)) * n) <= tr["dough_radius"][k]:
                if tr["t"][k] > t_start:
                    best = min(best, depth)
                elif tr["t"][k] > default_run.catch.t_release:
                    first = min(first, depth)
    assert clear.min_clearance_before_contact_m == pytest.approx(best, abs=1e-12)
    # the paper's toss has no separation brake, so no start window (the brake's is tested
    # in test_separation_brake.py and on the default run's seeds, test_pizza_contact_targets)
    assert clear.start_window_s == 0.0 and clear.min_clearance_in_start_window_m is None
    assert first == math.inf
    assert abs(clear.fingertips_at_t_f_m) < 5e-3  # the fingertips meet the lower face


def test_trajectories_hold_exactly_the_contract_keys(default_run: PizzaResult) -> None:
    """The serialiser writes the keys of ``tosscatch.io.contract`` and nothing else."""
    from tosscatch.io.contract import (
        PIZZA_ABSORB_KEYS,
        PIZZA_KEYS,
        PIZZA_OPTIONAL_KEYS,
        PIZZA_REPLAY_KEYS,
        PIZZA_TOSS_KEYS,
    )

    expected = {"q", *PIZZA_KEYS, *PIZZA_OPTIONAL_KEYS, *PIZZA_REPLAY_KEYS, *PIZZA_TOSS_KEYS}
    expected |= set(PIZZA_ABSORB_KEYS)
    assert set(default_run.trajectories) == expected
