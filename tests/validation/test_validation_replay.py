"""Each phase replayed in MuJoCo on a constructed run whose answer is known in closed form.

The toss needs ``mu = I_zz alpha / (rho m (a + g))`` (about 1.0 here): with mu = 2 MuJoCo
releases the dough with the rigid-body twist (within 0.1 %) and a peak friction demand at
that closed form; with mu = 0.5 the dough slips and the twist is far off. The flight in a
vacuum about the disc's axis is exact. A flat drop onto the still hand stays; a fast
spinning one lands sliding and is flagged.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from validation_support import needed_mu, write_run

from tosscatch.validation import (
    MujocoParams,
    Thresholds,
    catch_verdict,
    load_run,
    replay_catch,
    replay_flight,
    replay_toss,
    toss_verdict,
)

pytest.importorskip("mujoco")

PARAMS = MujocoParams(hold_time=0.2)


@pytest.fixture(scope="module")
def spinning(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_run(tmp_path_factory.mktemp("spin") / "run")


@pytest.fixture(scope="module")
def flat(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_run(tmp_path_factory.mktemp("flat") / "run", alpha=0.0)


def test_toss_with_enough_friction_releases_the_rigid_twist(spinning: Path) -> None:
    record = load_run(spinning)
    toss = replay_toss(record, PARAMS, mu=2.0)
    assert toss.relative_error < 1e-3
    assert not toss.contact_lost
    assert abs(toss.yaw_slip_deg) < 0.05 and toss.in_plane_slip < 1e-4
    assert toss.max_slip_speed < 0.01
    assert toss.peak_friction_demand == pytest.approx(needed_mu(40.0, 400.0), rel=0.02)
    assert toss.max_penetration < 1e-4 and toss.warnings == 0
    assert toss_verdict(toss, record, Thresholds()).status == "agrees"


def test_toss_without_enough_friction_slips_and_both_say_it_fails(spinning: Path) -> None:
    record = load_run(spinning)
    toss = replay_toss(record, PARAMS, mu=0.5)
    assert toss.relative_error > 0.1
    assert abs(toss.yaw_slip_deg) > 5.0
    assert toss.max_slip_speed > 0.1
    verdict = toss_verdict(toss, record, Thresholds())
    assert (verdict.ours, verdict.mujoco, verdict.status) == ("fails", "fails", "agrees")


@pytest.mark.parametrize(("claimed", "status"), [(0.1, "disagrees"), (0.49, "agrees")])
def test_toss_disagrees_when_ours_claims_success_but_mujoco_slips(
    tmp_path: Path, claimed: float, status: str
) -> None:
    """Claim a smaller need in the summary: at mu = 0.5 ours says success, MuJoCo slips; a
    claim within ``mu_band`` (5 %) of the replay's mu is a borderline case and agrees."""
    import json

    folder = write_run(tmp_path / "run", mu=0.5)
    summary = json.loads((folder / "summary.json").read_text())
    summary["toss"]["max_tangential_to_normal_ratio"] = claimed
    (folder / "summary.json").write_text(json.dumps(summary))
    record = load_run(folder)
    verdict = toss_verdict(replay_toss(record, PARAMS), record, Thresholds())
    assert (verdict.ours, verdict.mujoco, verdict.status) == ("succeeds", "fails", status)


def test_flight_in_a_vacuum_is_exact(spinning: Path) -> None:
    flight = replay_flight(load_run(spinning), PARAMS)
    assert flight.position_deviation < 1e-6
    assert flight.normal_angle_deg < 1e-6
    assert flight.spin_mujoco == pytest.approx(flight.spin_ours, abs=1e-9)
    assert flight.inertia_ratio == pytest.approx(1.0)


def test_flat_drop_stays_and_agrees(flat: Path) -> None:
    record = load_run(flat)
    catch = replay_catch(record, PARAMS)
    assert catch.first_contact_time is not None
    assert catch.first_contact_time == pytest.approx(catch.contact_time, abs=2e-3)
    assert catch.impact_speed == pytest.approx(9.81 * 0.3 - 2.0, abs=0.02)  # v_r - g t
    assert catch.slip_speed_at_contact < 1e-3
    assert catch.drift < 1e-4 and catch.tilt_deg < 0.1
    assert catch_verdict(catch, "caught", Thresholds()).status == "agrees"
    assert catch_verdict(catch, "missed", Thresholds()).status == "disagrees"


def test_spinning_drop_lands_sliding_and_is_unreliable(spinning: Path) -> None:
    catch = replay_catch(load_run(spinning), PARAMS)
    # 20 rad/s at the fingertips' radius 0.09 m on a still hand
    assert catch.slip_speed_at_contact == pytest.approx(20.0 * 0.09, rel=0.02)
    assert catch_verdict(catch, "caught", Thresholds()).status == "unreliable"


def test_a_run_folder_without_the_replay_keys_is_misuse(tmp_path: Path) -> None:
    from tosscatch.errors import ValidationError

    folder = write_run(tmp_path / "run")
    with np.load(folder / "trajectories.npz") as npz:
        arrays = {k: npz[k] for k in npz.files if k != "V_tool_body"}
    np.savez(folder / "trajectories.npz", **arrays)
    with pytest.raises(ValidationError, match=r"trajectories\.npz: V_tool_body"):
        load_run(folder)
    with pytest.raises(ValidationError, match=r"^RUN_DIR:"):
        load_run(tmp_path)


def test_the_catch_replay_follows_the_absorb_after_the_contact(flat: Path, tmp_path: Path) -> None:
    """With absorb poses in the folder, the hand's motion goes on along them after the
    contact (their twists by central differences), instead of stopping at the contact."""
    import shutil

    from tosscatch.lie import exp_se3
    from tosscatch.validation.replay import _catch_motion

    folder = tmp_path / "run"
    shutil.copytree(flat, folder)
    with np.load(folder / "trajectories.npz") as npz:
        arrays = {k: npz[k] for k in npz.files}
    ci = int(arrays["contact_index"])
    t_c, T_c = float(arrays["t"][ci]), arrays["T_world_tool"][ci]
    V = np.array([0.0, 0.0, -0.5, 0.0, 0.0, 2.0])  # sinking and turning on
    t_a = t_c + np.arange(200) * 1e-3
    arrays["absorb_t"] = t_a
    arrays["absorb_T_world_tool"] = np.array([T_c @ exp_se3(V * (s - t_c)) for s in t_a])
    np.savez(folder / "trajectories.npz", **arrays)
    record = load_run(folder)
    motion = _catch_motion(record, ci - 10, ci)
    assert motion.t[-1] == pytest.approx(t_a[-1])
    T_end, _ = motion.at(float(t_a[-1]))
    np.testing.assert_allclose(T_end, arrays["absorb_T_world_tool"][-1], atol=1e-12)
    _, V_mid = motion.at(float(t_a[100]) + 0.5e-3)
    np.testing.assert_allclose(V_mid, V, atol=1e-9)
    # without the absorb (the stop mode's folders) the hand stops at the contact
    assert _catch_motion(load_run(flat), ci - 10, ci).t[-1] == pytest.approx(t_c)
