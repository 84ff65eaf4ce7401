"""The sensing's share of the matched catch's error at contact (``catch.estimate_at_contact``).

The plan aims at the estimator's prediction, so the dough's velocity against the hand at
contact splits into the estimate's part, ``(v - v_hat) - w_hat x (p - p_hat)`` (a palm moving
and turning with the predicted dough, under the true one), and the tracking's. Checked here:
the estimate's part recomputed from the plan's own prediction and the logged true dough
accounts for the logged relative velocity up to a few mm/s of tracking; with exact camera
measurements (``camera.noise = false``) the estimate is micrometres off and the relative
velocity an order below the issue's 0.05 m/s, so the seeds that miss that target
(``test_pizza_contact_targets``) miss it by the sensing.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tosscatch.scenarios.pizza import PizzaConfig, PizzaResult, run_pizza

#: [m/s] the tracking's part of the relative velocity at contact: the tool ends within
#: about 0.05 mm and a few mm/s of its plan's end state on the default run.
TRACKING = 0.01


def _run(noise: bool) -> PizzaResult:
    """The default run without the landing: contact at the plan's end, where the hand is
    matched to the plan's prediction (with the landing the hand closes a gap at
    ``catch.landing_speed`` after it, on renewed predictions)."""
    cfg = PizzaConfig()
    catch = dataclasses.replace(cfg.catch, landing="off")
    camera = dataclasses.replace(cfg.camera, noise=noise)
    return run_pizza(dataclasses.replace(cfg, camera=camera, catch=catch))


@pytest.fixture(scope="module")
def noisy() -> PizzaResult:
    return _run(True)


@pytest.fixture(scope="module")
def exact() -> PizzaResult:
    return _run(False)


def _split(result: PizzaResult) -> tuple[np.ndarray, np.ndarray]:
    """(logged relative velocity of the dough's centre (3,), the estimate's part (3,)) [m/s].

    At the plan's end the planned palm moves and turns with the predicted dough; a touch
    before it (the noisy run without the landing: an estimate a few mm off along the normal)
    ends the flight there, and the planned hand still closing on the predicted dough adds
    the plan's approach to the estimate's part."""
    tr = result.trajectories
    k = int(tr["contact_index"])
    T_t, T_o = tr["T_world_tool"][k], tr["T_world_dough"][k]
    V_t, V_o = tr["V_tool_body"][k], tr["V_dough_body"][k]
    R_t, R_o = T_t[:3, :3], T_o[:3, :3]
    p, v = T_o[:3, 3], R_o @ V_o[:3]
    w_t = R_t @ V_t[3:]
    dv = v - (R_t @ V_t[:3] + np.cross(w_t, p - T_t[:3, 3]))
    flight = result.flight
    assert flight is not None and flight.plan is not None and flight.prediction is not None
    if flight.t_f >= flight.t_matched:  # at the plan's end, where the hand is matched
        h, pred = float(flight.plan.t_f), flight.prediction
        w_hat = pred.R(h) @ pred.omega(h)  # the hand's angular velocity by the end condition
        return dv, (v - pred.v(h)) - np.cross(w_hat, p - pred.p(h))
    # a touch before it ends the flight (pizza.flight): the hand the plan had there
    s = flight.plan.sample(flight.t_f - flight.plan_time)
    R_p, p_p = s.T_world_tool[:3, :3], s.T_world_tool[:3, 3]
    v_plan = R_p @ s.V_body[:3] + np.cross(R_p @ s.V_body[3:], p - p_p)
    return dv, v - v_plan


@pytest.mark.parametrize("which", ["noisy", "exact"])
def test_the_estimate_and_the_tracking_make_the_relative_velocity(
    which: str, request: pytest.FixtureRequest
) -> None:
    result: PizzaResult = request.getfixturevalue(which)
    dv, dv_estimate = _split(result)
    assert float(np.linalg.norm(dv - dv_estimate)) < TRACKING
    c = result.catch
    assert c is not None and c.impact is not None and c.estimate_at_contact is not None
    assert float(np.linalg.norm(dv)) == pytest.approx(c.impact.relative_velocity, abs=1e-9)


def test_exact_measurements_leave_only_the_tracking(noisy: PizzaResult, exact: PizzaResult) -> None:
    e_noisy, e_exact = noisy.catch.estimate_at_contact, exact.catch.estimate_at_contact  # type: ignore[union-attr]
    assert e_noisy is not None and e_exact is not None
    assert e_exact.position_error_m < 1e-5  # only the air coefficients' and the prior's
    assert e_noisy.position_error_m > 30.0 * e_exact.position_error_m
    assert exact.catch.impact.relative_velocity < 0.2 * 0.05  # type: ignore[union-attr]
    # the estimator's own covariance does not depend on the noise drawn: frame by frame (the
    # noisy run without the landing touches first, so its flight and last plan end sooner)
    log_noisy, log_exact = noisy.flight.estimates, exact.flight.estimates  # type: ignore[union-attr]
    assert log_noisy is not None and log_exact is not None
    n = min(len(log_noisy.t), len(log_exact.t))
    np.testing.assert_array_equal(log_noisy.t[:n], log_exact.t[:n])
    np.testing.assert_allclose(log_noisy.sigma_p_world[:n], log_exact.sigma_p_world[:n], rtol=1e-3)
