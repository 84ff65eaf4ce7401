"""The verdict logic on constructed replay results, and the mu search on known step functions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tosscatch.validation import (
    CatchReplay,
    FlightReplay,
    Thresholds,
    catch_verdict,
    flight_verdict,
    lowest_mu,
    overall,
)
from tosscatch.validation.gap import FirstTouch
from tosscatch.validation.report import precession_cone_deg


def _catch(**changes: object) -> CatchReplay:
    base = {
        "mu": 0.8,
        "start_time": 0.5,
        "contact_time": 0.51,
        "hold_time": 0.5,
        "first_contact_time": 0.511,
        "slip_speed_at_contact": 0.1,
        "impact_speed": 1.0,
        "bounce_height": 0.001,
        "time_airborne": 0.0,
        "drift": 0.002,
        "tilt_deg": 1.0,
        "spin_left": 0.0,
        "height_at_end": 0.0,
        "contact_share_end": 1.0,
        "inside_support": True,
        "max_penetration": 1e-4,
        "warnings": 0,
        "finite": True,
        "start_gap_ours": 0.001,
        "start_gap_mujoco": 0.001,
        "touch_ours": FirstTouch(None, 0.0, 0.0, 0.0, 0.0),
    }
    base.update(changes)
    return CatchReplay(**base)  # type: ignore[arg-type]


def _flight(deviation: float, angle: float) -> FlightReplay:
    return FlightReplay(
        "ours",
        0.4,
        True,
        np.zeros(3),
        np.zeros(3),
        deviation,
        angle,
        43.8,
        49.2,
        0.89,
        43.8,
        0,
        True,
    )


def test_catch_statuses() -> None:
    thr = Thresholds()
    assert catch_verdict(_catch(), "caught", thr).status == "agrees"
    assert catch_verdict(_catch(), "missed", thr).status == "disagrees"
    for change in (
        {"inside_support": False},
        {"tilt_deg": 25.0},
        {"contact_share_end": 0.2},
        {"height_at_end": 0.02},
        {"first_contact_time": None},
    ):
        v = catch_verdict(_catch(**change), "caught", thr)
        assert (v.status, v.mujoco) == ("disagrees", "does not stay"), change
    assert catch_verdict(_catch(slip_speed_at_contact=0.6), "caught", thr).status == "unreliable"
    assert catch_verdict(_catch(max_penetration=0.002), "caught", thr).status == "unreliable"
    assert catch_verdict(_catch(warnings=1), "caught", thr).status == "unreliable"


def test_flight_statuses_allow_the_precession_cone() -> None:
    thr = Thresholds()
    assert flight_verdict(_flight(0.001, 1.0), 0.3, thr).status == "agrees"  # 1.0 <= 0.5 + 0.6
    assert flight_verdict(_flight(0.001, 1.2), 0.3, thr).status == "disagrees"
    assert flight_verdict(_flight(0.003, 0.0), 0.3, thr).status == "disagrees"


def test_precession_cone_of_a_tilted_spin() -> None:
    # I = diag(a, a, 2a): L = (a wx, 0, 2a wz); angle atan(wx / (2 wz))
    cone = precession_cone_deg(np.array([0, 0, 0, 1.0, 0, 10.0]), (1.0, 1.0, 2.0))
    assert cone == pytest.approx(math.degrees(math.atan(1.0 / 20.0)))


def test_overall() -> None:
    assert overall(["agrees", "agrees"]) == "agrees"
    assert overall(["agrees", "unreliable", "disagrees"]) == "disagrees"
    assert overall(["agrees", "unreliable"]) == "unreliable"
    assert overall([]) == "unreliable"


def test_lowest_mu_finds_a_threshold_to_its_tolerance() -> None:
    calls: list[float] = []

    def succeeds(mu: float) -> bool:
        calls.append(mu)
        return mu >= 1.234

    sweep = lowest_mu(succeeds, [0.5, 1.0, 1.5, 2.0], tolerance=0.01)
    assert sweep.lowest is not None and 1.234 <= sweep.lowest <= 1.234 + 0.01
    assert sweep.outcomes == [False, False, True, True]
    assert len(calls) < 4 + 8
    assert lowest_mu(lambda mu: False, [0.5, 1.0]).lowest is None
    floor = lowest_mu(lambda mu: True, [0.5, 1.0])
    assert floor.lowest == 0.5 and floor.at_grid_floor


def test_lowest_mu_takes_the_value_from_which_all_succeed() -> None:
    """An isolated success below the threshold does not count."""
    sweep = lowest_mu(lambda mu: mu == 0.5 or mu >= 1.6, [0.5, 1.0, 1.5, 2.0], tolerance=0.01)
    assert sweep.lowest is not None and 1.6 <= sweep.lowest <= 1.61


def test_the_catch_reason_names_the_records_early_touch() -> None:
    touch = FirstTouch(
        time=0.4876, lead=0.0224, overlap=0.00074, normal_speed=0.162, slip_speed=0.82
    )
    reason = catch_verdict(
        _catch(touch_ours=touch, first_contact_time=0.488), "caught", Thresholds()
    ).reason
    assert "reach the dough 22.4 ms before its contact sample" in reason
    assert "0.74 mm inside" in reason and "0.162 m/s" in reason and "0.82 m/s" in reason
    assert "MuJoCo's first contact is 22.0 ms before it" in reason
    assert "reach the dough" not in catch_verdict(_catch(), "caught", Thresholds()).reason
