"""The fingertips' gap below the dough: the record's against closed forms and MuJoCo's.

The constructed run's dough falls flat onto the waiting hand; lifting the hand by ``raise_``
puts its fingertips into the dough's path before the contact sample. The face reaches them
``u`` before the contact with ``g u^2 / 2 - V u + raise_ = 0`` (``V`` the dough's speed at the
contact), at the speed ``V - g u``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from validation_support import G, write_run

from tosscatch.validation import MujocoParams, load_run, replay_catch
from tosscatch.validation.gap import catch_start_index, first_touch, mujoco_gaps, record_gaps

RAISE = 0.015  # [m] the waiting hand lifted into the dough's path
A, T_TOSS, FLIGHT = 40.0, 0.05, 0.3  # write_run's defaults [m/s^2, s, s]


def _closed_form_touch() -> tuple[float, float]:
    """Lead [s] of the first touch before the contact, and the approach speed then [m/s]."""
    V = G * FLIGHT - A * T_TOSS  # the dough's fall speed at the contact
    u = (V - math.sqrt(V * V - 2.0 * G * RAISE)) / G
    return u, V - G * u


@pytest.fixture(scope="module")
def raised(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_run(tmp_path_factory.mktemp("raised") / "run", alpha=0.0, hand_raise=RAISE)


def test_the_record_gap_is_the_raise_at_the_contact_and_the_touch_is_closed_form(
    raised: Path,
) -> None:
    record = load_run(raised)
    ci = record.contact_index
    np.testing.assert_allclose(record_gaps(record, [ci]), -RAISE, atol=1e-12)
    touch = first_touch(record)
    lead, speed = _closed_form_touch()
    assert touch.time is not None
    # linear interpolation between 1 ms samples of a parabola: g dt^2 / 8 ~ 1 um, 1 us
    assert touch.lead == pytest.approx(lead, abs=1e-5)
    assert touch.normal_speed == pytest.approx(speed, abs=1e-3)
    assert touch.slip_speed < 1e-9
    assert touch.overlap == pytest.approx(RAISE, abs=1e-9)
    # without the raise the fingertips meet the face exactly at the contact sample
    assert first_touch(load_run(write_run(raised.parent / "flat", alpha=0.0))).time is None


def test_the_catch_restart_is_clear_of_the_dough(raised: Path) -> None:
    record = load_run(raised)
    params = MujocoParams()
    t_c = float(record.t[record.contact_index])
    naive = int(np.searchsorted(record.t, t_c - params.catch_lead, side="right")) - 1
    assert np.min(record_gaps(record, [naive])) < 0.0  # a restart there starts inside
    si = catch_start_index(record, params.catch_lead, params.start_clearance)
    assert np.min(record_gaps(record, [si])) >= params.start_clearance
    assert np.min(record_gaps(record, [si + 1])) < params.start_clearance  # the latest


def test_mujoco_distance_is_our_gap_plus_the_sphere_term(tmp_path: Path) -> None:
    """MuJoCo's sphere-to-cylinder distance is our point finger's gap less
    ``r_tip (1 - cos theta)`` for a hand tilted by ``theta`` against the dough."""
    pytest.importorskip("mujoco")
    import mujoco

    from tosscatch.lie import exp_so3
    from tosscatch.validation.replay import _scene_spec, _set_body
    from tosscatch.validation.scene import build_scene

    record = load_run(write_run(tmp_path / "run", alpha=0.0))
    params = MujocoParams()
    scene = build_scene(_scene_spec(record, 0.8, 0), params, 2e-4)
    rng = np.random.default_rng(3)
    T_d = np.eye(4)
    T_d[:3, :3] = exp_so3(np.array([0.05, -0.02, 0.7]))
    T_d[:3, 3] = [0.1, -0.2, 1.0]
    for _ in range(5):
        theta = rng.uniform(0.0, math.radians(4.0))
        axis = rng.normal(size=3) * np.array([1.0, 1.0, 0.0])
        g_do = np.eye(4)
        g_do[:3, :3] = exp_so3(theta * axis / np.linalg.norm(axis))
        g_do[:3, 3] = [rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01), -0.03]
        T_t = T_d @ g_do  # the tool below the dough, tilted by theta
        _set_body(scene, "dough", T_d, np.zeros(6))
        _set_body(scene, "tool", T_t, np.zeros(6))
        mujoco.mj_forward(scene.model, scene.data)
        pts = T_t[:3, :3] @ record.finger_points_tool.T + T_t[:3, 3:4]
        ours = T_d[:3, 2] @ (T_d[:3, 3:4] - pts) - 0.5 * float(record.dough_thickness[0])
        sphere = params.fingertip_radius * (1.0 - math.cos(theta))
        np.testing.assert_allclose(mujoco_gaps(mujoco, scene), ours - sphere, atol=1e-9)


def test_mujoco_first_contact_is_the_records_first_touch(raised: Path) -> None:
    pytest.importorskip("mujoco")
    params = MujocoParams(hold_time=0.05)
    catch = replay_catch(load_run(raised), params)
    assert catch.start_gap_ours >= params.start_clearance
    assert catch.start_gap_mujoco == pytest.approx(catch.start_gap_ours, abs=1e-7)
    assert catch.touch_ours.time is not None and catch.first_contact_time is not None
    # MuJoCo finds a contact at a step's start and reports that step's end: two steps
    assert catch.first_contact_time == pytest.approx(catch.touch_ours.time, abs=2 * 2e-4)
    assert catch.impact_speed == pytest.approx(catch.touch_ours.normal_speed, abs=0.01)
