"""The issue-14 targets at contact on the default run, seeds 0-9 (noise on); slow (soak).

The contact is the first touch: the first control tick at which a fingertip or the palm is
at gap <= 0 below the true dough (``hand_clearance`` on every tick after the separation
brake). Every number is recomputed here from the run's own samples and the true dough at
that tick, not read from the summary: that the first touch is the run's last flight sample
and comes no earlier than the plan's catch time (where the hand is matched), the tool's
velocity at the dough's centre against the dough's (``v_t + w_t x (p_d - p_t)``) and its
normal part, the spins about the normal, the position and z-axis errors, the executed
clearance from the end of the separation brake until the contact window before the matched
time and, within the brake, that no point is inside, and the joint limits from the release to
contact on every tick.

Every seed must also end `caught` with the absorb at rest within mu and the limits.

Targets not met today are expected to fail (strict), each with the measured numbers in its
reason.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from tosscatch.grasp import hand_clearance
from tosscatch.scenarios.pizza import PizzaConfig, run_pizza
from tosscatch.scenarios.pizza.samples import after_release, fingers_in_tool

SEEDS = range(10)


def _contact(seed: int) -> dict[str, float]:
    cfg = PizzaConfig(seed=seed)
    res = run_pizza(cfg)
    flight = res.flight
    assert flight is not None and flight.status == "reached_t_f", res.reason
    truth, arm, robot = flight.truth_at_t_f, flight.arm, cfg.arm()
    assert truth is not None
    T, V = arm.T_tool[-1], robot.body_jacobian(arm.q[-1]) @ arm.qdot[-1]
    R_t, p_t = T[:3, :3], T[:3, 3]
    v_t, w_t = R_t @ V[:3], R_t @ V[3:]
    n = truth.R[:, 2]
    p_catch = truth.p - cfg.l_h * n
    s = after_release(flight, fingers_in_tool(res.toss))
    points = np.concatenate([s.fingers, s.T_tool[:, None, :3, 3]], axis=1)
    start = flight.separation.duration if flight.separation is not None else 0.0
    early = s.t < flight.t_matched - cfg.catch.contact_window
    later = early & (s.t > flight.t_release + start)
    gap = hand_clearance(s.T_dough, s.radius, s.thickness, points).per_sample
    touching = np.flatnonzero((s.t > flight.t_release + start) & (gap <= 0.0))
    dv = truth.v - v_t - np.cross(w_t, truth.p - p_t)
    lim = robot.velocity_limits
    lower, upper = robot.joint_limits
    held = res.catch.absorb if res.catch is not None else None
    return {
        "lateral_nees": _lateral_nees(flight, truth),
        "caught": 1.0 if res.status == "caught" else 0.0,
        "absorb_at_rest": 1.0 if held is not None and held.at_rest else 0.0,
        "absorb_mu": held.mu_required / cfg.fingers.mu if held is not None else math.inf,
        "absorb_limits": max(held.limit_usage.peak().values()) if held is not None else math.inf,
        "relative_velocity": float(np.linalg.norm(dv)),
        "relative_normal_velocity": float(n @ dv),
        "first_touch_is_contact": 1.0 if touching.size and touching[0] == len(s.t) - 1 else 0.0,
        "touch_after_matched": float(s.t[touching[0]] - flight.t_matched)
        if touching.size
        else -math.inf,
        "relative_spin": float(truth.omega[2] - n @ w_t),
        "position": float(np.linalg.norm(p_t - p_catch)),
        "z_deg": math.degrees(math.acos(min(1.0, float(R_t[:, 2] @ n)))),
        # empty (inf) when the plan is shorter than the contact window after the brake (the
        # landing's plan on the default run): the first touch then guards the approach alone
        "clearance": float(np.min(gap[later], initial=np.inf)),
        "inside_brake": float(np.min(gap[early & ~later], initial=np.inf)),
        "velocity": float(np.max(np.abs(arm.qdot) / lim)),
        "position_limits": 0.0 if np.all((arm.q >= lower) & (arm.q <= upper)) else 2.0,
        "torque": float(np.max(np.abs(arm.tau) / robot.torque_limits)),
    }


def _lateral_nees(flight, truth) -> float:  # type: ignore[no-untyped-def]
    """``e^T P^+ e`` of the last plan's predicted centre in the true dough's plane (2 dof),
    with ``P`` the estimator's position covariance there: chi-square with 2 dof when the
    estimator's covariance is honest."""
    pred, pose = flight.prediction, flight.pose_at_t_f
    e = truth.p - pred.p(flight.t_f - flight.plan_time)  # the prediction at the contact
    n = truth.R[:, 2]
    L = np.eye(3) - np.outer(n, n)
    return float((L @ e) @ np.linalg.pinv(L @ pose.cov_p @ L, rcond=1e-9) @ (L @ e))


@pytest.fixture(scope="module")
def contacts() -> list[dict[str, float]]:
    return [_contact(seed) for seed in SEEDS]


@pytest.mark.soak
def test_met_targets_at_contact(contacts) -> None:  # type: ignore[no-untyped-def]
    for seed, c in zip(SEEDS, contacts, strict=True):
        assert c["first_touch_is_contact"] == 1.0, (seed, c)  # no touch before the contact
        assert c["touch_after_matched"] >= 0.0, (seed, c)  # not before the hand is matched
        assert c["relative_normal_velocity"] < 0.0, (seed, c)  # the dough lands, closing
        assert c["position"] < 5e-3, (seed, c)
        assert c["z_deg"] < 1.0, (seed, c)
        assert c["inside_brake"] >= 0.0, (seed, c)  # no point inside during the brake
        assert c["clearance"] >= 5e-3, (seed, c)  # catch.approach_margin after the brake
        assert c["position_limits"] <= 1.0 and c["torque"] <= 1.0, (seed, c)


@pytest.mark.soak
def test_the_velocity_limits_hold_along_the_landing(contacts) -> None:  # type: ignore[no-untyped-def]
    """Met since the catch window leaves room for the landing to close its gap plus two
    forecast standard deviations of the estimate (``catch.landing_hold_sigma``) and the brake
    separates at 0.5 g: with the expected 45 ms alone, seeds 1, 2, 4 and 5 (landings of 55-73
    ms) ran past joint 6's speed limit (1.08-1.46)."""
    for seed, c in zip(SEEDS, contacts, strict=True):
        assert c["velocity"] <= 1.0, (seed, c)


@pytest.mark.soak
def test_the_spin_is_matched_at_contact(contacts) -> None:  # type: ignore[no-untyped-def]
    """Met since the brake ends 1.15 margins below (separation.DEPTH): at 1.6 the plan was
    too short for the wrist to settle on the spin before the touch (seeds 0 and 8: 1.2 and
    2.6 rad/s)."""
    for seed, c in zip(SEEDS, contacts, strict=True):
        assert abs(c["relative_spin"]) < 1.0, (seed, c)


@pytest.mark.soak
def test_every_seed_is_caught_and_held(contacts) -> None:  # type: ignore[no-untyped-def]
    """The issue's "seeds 0-9 all caught": the headline, and the absorb's own numbers."""
    for seed, c in zip(SEEDS, contacts, strict=True):
        assert c["caught"] == 1.0 and c["absorb_at_rest"] == 1.0, (seed, c)
        assert c["absorb_mu"] < 1.0 and c["absorb_limits"] <= 1.0, (seed, c)


@pytest.mark.soak
def test_the_estimate_at_contact_is_within_its_covariance(contacts) -> None:  # type: ignore[no-untyped-def]
    """The mean 2-dof NEES over the seeds is inside chi-square(2 n) / n's central 95 %:
    the estimator's covariance, which bounds what a palm turning with the estimate can
    match (``catch.estimate_at_contact``), is neither optimistic nor inflated."""
    nees = [c["lateral_nees"] for c in contacts]
    k = len(nees)
    low, high = chi2.ppf([0.025, 0.975], 2 * k) / k
    assert low <= float(np.mean(nees)) <= high, nees


@pytest.mark.soak
@pytest.mark.xfail(
    strict=True,
    reason="relative velocity (0.056-0.124 m/s, every seed above 0.05): by design the "
    "landing closes at catch.landing_speed = 0.05 m/s along the normal, plus the estimate's "
    "velocity error (its std 0.008-0.012 m/s) and the lateral slide of the estimate's "
    "1-1.8 mm lateral error at the 49-52 rad/s spin (test_pizza_estimate_at_contact: with "
    "exact measurements 0.004 m/s without a landing)",
)
def test_unmet_targets(contacts) -> None:  # type: ignore[no-untyped-def]
    for c in contacts:
        assert c["relative_velocity"] < 0.05
