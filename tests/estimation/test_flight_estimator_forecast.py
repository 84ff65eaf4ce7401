"""The covariance forecast (:meth:`FlightEstimator.forecast_translation_covariance`).

The forecast fuses each future frame into a copy as its own prediction. In a vacuum the
translation filter is linear, so its covariance after real noisy frames must equal the
forecast to rounding whatever the measurements were; in air the covariance depends on the
data only through the linearisation point, so the two agree closely but not exactly. The
forecast must leave the estimator as it was. Scenario as ``test_flight_estimator_air``: a
paper-sized toss seen by a 100 Hz camera with 2 mm / 1 deg noise, started from the release.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from tosscatch.bodies import DiscAerodynamics, Dough, DoughState, aero_wrench, simulate_flight
from tosscatch.errors import EstimationError
from tosscatch.estimation import FlightEstimator

DOUGH = Dough(mass=0.4, radius=0.15, thickness=0.01)
RATE = 100.0  # [Hz]
FRAMES = 30
START_STD = np.array([1e-3] * 3 + [0.02] * 3 + [math.radians(0.5)] * 3 + [0.5] * 3)
RELEASE = DoughState(p=[0.33, -0.25, 1.63], v=[0.1, -0.1, 3.1], R=np.eye(3), omega=[0.7, -0.5, 49])


def _track(air: bool) -> tuple[FlightEstimator, list[DoughState], np.random.Generator]:
    aero = DiscAerodynamics() if air else None
    wrench = aero_wrench(aero, DOUGH.shape) if aero is not None else None
    truth = simulate_flight(DOUGH, RELEASE, FRAMES / RATE, 1.0 / RATE, wrench=wrench)
    est = FlightEstimator(DOUGH, sigma_p=0.002, sigma_theta=math.radians(1.0), aero=aero)
    est.start(RELEASE, np.diag(START_STD**2))
    return est, [truth.state(k) for k in range(1, FRAMES + 1)], np.random.default_rng(3)


@pytest.mark.parametrize(("air", "rtol"), [(False, 1e-9), (True, 2e-2)], ids=["vacuum", "air"])
def test_the_forecast_is_the_covariance_the_frames_give(air: bool, rtol: float) -> None:
    est, states, rng = _track(air)
    before = est.covariance.copy()
    times = np.array([s.t for s in states])
    forecast = est.forecast_translation_covariance(times)
    np.testing.assert_array_equal(est.covariance, before)  # the estimator is unchanged
    for k, s in enumerate(states):
        R_meas = pin.exp3(rng.normal(size=3) * math.radians(1.0)) @ s.R
        assert est.update(s.t, s.p + rng.normal(size=3) * 0.002, R_meas).accepted
        P = est.covariance[:6, :6]
        scale = np.sqrt(np.outer(np.diag(P), np.diag(P)))  # relative to the variances
        assert np.max(np.abs(forecast[k] - P) / scale) < rtol, k


def test_the_forecast_is_below_the_prediction_and_refuses_times_going_backwards() -> None:
    est, states, _ = _track(air=False)
    times = np.array([s.t for s in states])
    sigma_z = np.sqrt(est.forecast_translation_covariance(times)[:, 2, 2])
    sigma_pred = np.array([math.sqrt(est.predict(t).cov_p[2, 2]) for t in times])
    assert np.all(sigma_z < sigma_pred)  # every frame adds information
    assert sigma_z[-1] < 0.2 * sigma_pred[-1]
    with pytest.raises(EstimationError, match="frame_times"):
        est.forecast_translation_covariance(times[::-1])
    with pytest.raises(EstimationError, match="frame_times"):
        est.forecast_translation_covariance([est.t - 0.01])


@pytest.mark.parametrize("air", [False, True], ids=["vacuum", "air"])
def test_fusing_its_own_prediction_is_predict_then_update(air: bool) -> None:
    """``fuse_own_prediction`` (one propagation) against the public ``predict`` and ``update``
    (two), frame after frame: the same estimate and covariance to the last bit."""
    once, states, _ = _track(air)
    twice, _, _ = _track(air)
    for s in states:
        once.fuse_own_prediction(s.t)
        pred = twice.predict(s.t)
        twice.update(s.t, pred.p, pred.R)
        np.testing.assert_array_equal(once.covariance, twice.covariance)
        np.testing.assert_array_equal(once.state.p, twice.state.p)
        np.testing.assert_array_equal(once.state.R, twice.state.R)
    assert once.accepted_count == twice.accepted_count == FRAMES
    with pytest.raises(EstimationError, match="t"):
        once.fuse_own_prediction(states[0].t)  # before the last frame fused
