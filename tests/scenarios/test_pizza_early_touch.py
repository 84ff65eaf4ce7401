"""A touch before the hand is matched: where the flight ends, and how the catch judges it.

A level disc spins about its normal and comes down onto a hand at rest (not matched: the
hand does not move with it); its lower face closes on the fingertip as
``h(t) = a tau + b tau^2`` with ``tau = t_c - t``, so it touches at ``t_c`` (closed form),
its material point there closing at ``a + 2 b (t_c - t)`` along the normal and slipping at
``spin x 0.1 m`` in its plane. The flight's touch check, run at every control tick as the
flight runs it, must end at the first tick at or after ``t_c``; the catch's first touch on
the samples the flight logged up to there must carry those speeds; and the verdict must
call the touch a landing when it is gentle (``catch.touch_speed_max``) and a collision,
naming the speeds, when the disc slips fast. A run on the UR5 whose finger touches before
the hand is matched must end its flight at that touch.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from robot_support import needs_erd
from tosscatch.bodies import DoughState, DoughTrajectory
from tosscatch.scenarios.pizza import PizzaConfig
from tosscatch.scenarios.pizza.catch import CatchSetup, _clearance, _verdict, first_touch
from tosscatch.scenarios.pizza.flight import hand_touches
from tosscatch.scenarios.pizza.samples import AfterRelease

RADIUS, THICKNESS = 0.15, 0.004  # [m]
FINGER = np.array([[0.1, 0.0, 0.0]])  # [m] tool frame; the palm at the tool origin
DT = 1e-3  # [s] control period
T_C = 0.12345  # [s] the closed-form touch, between two ticks
A, B = 0.04, 2.5  # [m/s], [m/s^2]: the lower face's height above the fingertip, h(t) above
T_MATCHED = T_C + 0.01  # [s] the plan's catch time, after the touch
SPEED_MAX = PizzaConfig().catch.touch_speed_max  # [m/s] the default bound


def _dough_at(t: float, spin: float) -> DoughState:
    tau = T_C - t
    z = A * tau + B * tau * tau + 0.5 * THICKNESS  # the centre above the hand's plane
    angle = spin * t
    R = np.array(
        [[math.cos(angle), -math.sin(angle), 0.0], [math.sin(angle), math.cos(angle), 0.0],
         [0.0, 0.0, 1.0]]
    )  # fmt: skip
    v = np.array([0.0, 0.0, -(A + 2.0 * B * tau)])
    return DoughState(t=t, p=np.array([0.0, 0.0, z]), v=v, R=R, omega=np.array([0.0, 0.0, spin]))


def _fly(spin: float):  # type: ignore[no-untyped-def]
    """The flight's tick loop on the scene: the samples logged until the first touch."""
    T_tool = np.eye(4)
    states = []
    for k in range(1000):
        t = k * DT
        dough = _dough_at(t, spin)
        states.append(dough)
        if k > 0 and hand_touches(T_tool, FINGER, dough, RADIUS, THICKNESS):
            break
    n = len(states)
    dough_true = DoughTrajectory(
        t=np.array([s.t for s in states]), p=np.array([s.p for s in states]),
        v=np.array([s.v for s in states]), R=np.array([s.R for s in states]),
        omega=np.array([s.omega for s in states]),
    )  # fmt: skip
    T_dough = np.tile(np.eye(4), (n, 1, 1))
    T_dough[:, :3, :3], T_dough[:, :3, 3] = dough_true.R, dough_true.p
    samples = AfterRelease(
        t=dough_true.t[1:], T_tool=np.tile(T_tool, (n - 1, 1, 1)), T_dough=T_dough[1:],
        fingers=np.tile(FINGER, (n - 1, 1, 1)),
        radius=np.full(n - 1, RADIUS), thickness=np.full(n - 1, THICKNESS),
    )  # fmt: skip
    flight = SimpleNamespace(
        t_release=0.0, dough_true=dough_true, arm=SimpleNamespace(V_tool=np.zeros((n, 6)))
    )
    return samples, flight


def _judge(spin: float):  # type: ignore[no-untyped-def]
    samples, flight = _fly(spin)
    touch = first_touch(samples, flight, start=0.0, t_matched=T_MATCHED)  # type: ignore[arg-type]
    assert touch is not None
    setup = CatchSetup(
        gravity=9.81, l_h=0.025, position_tolerance=0.005, angle_tolerance_deg=1.0,
        control_rate=1.0 / DT, mode="matched", approach_margin=0.005, contact_window=0.05,
        touch_speed_max=SPEED_MAX,
    )  # fmt: skip
    t_contact = float(samples.t[-1])
    clearance = _clearance(samples, 0.0, min(T_MATCHED, t_contact), 0.05, 0.0)
    usage = SimpleNamespace(within=True)
    absorb = SimpleNamespace(status="at_rest", duration=0.55)
    verdict = _verdict(
        setup, ("caught", "at the catch point"), clearance, usage,  # type: ignore[arg-type]
        None, absorb, touch,  # type: ignore[arg-type]
    )  # fmt: skip
    return samples, touch, verdict


def _closed_form(spin: float) -> tuple[float, float, float]:
    """The first tick at or after t_c, and the normal and slip speeds there."""
    tick = math.ceil(T_C / DT) * DT
    return tick, A + 2.0 * B * (T_C - tick), abs(spin) * 0.1


def test_the_flight_ends_at_the_first_tick_past_the_touch() -> None:
    samples, touch, _ = _judge(0.5)
    tick, normal, slip = _closed_form(0.5)
    assert samples.t[-1] == pytest.approx(tick, abs=1e-12)  # the contact is that tick
    assert touch.time == pytest.approx(tick, abs=1e-12)
    assert touch.before_t_f == pytest.approx(T_MATCHED - tick, abs=1e-12) and touch.before_t_f > 0
    assert touch.normal_speed == pytest.approx(normal, rel=1e-9)
    assert touch.slip_speed == pytest.approx(slip, rel=1e-9)


def test_a_gentle_touch_before_matching_lands() -> None:
    _, touch, (status, reason) = _judge(0.5)
    _, normal, slip = _closed_form(0.5)
    assert math.hypot(normal, slip) < SPEED_MAX  # the scene is gentle by the default bound
    assert touch.relative_speed == pytest.approx(math.hypot(normal, slip), rel=1e-9)
    assert status == "caught", reason
    assert "touched the dough" in reason and "a landing within" in reason


def test_a_fast_slip_before_matching_collides_naming_the_speeds() -> None:
    spin = 5.0  # 0.5 m/s of slip at the fingertip, as the unmatched touches MuJoCo lost
    _, touch, (status, reason) = _judge(spin)
    _, normal, slip = _closed_form(spin)
    assert math.hypot(normal, slip) > SPEED_MAX
    assert touch.relative_speed == pytest.approx(math.hypot(normal, slip), rel=1e-9)
    assert status == "collided"
    assert f"approaching at {normal:.3f} m/s" in reason
    assert f"slipping at {slip:.3f} m/s" in reason
    assert f"{math.hypot(normal, slip):.3f} m/s relative" in reason


def test_no_bound_makes_every_early_touch_a_collision() -> None:
    samples, flight = _fly(0.5)
    touch = first_touch(samples, flight, start=0.0, t_matched=T_MATCHED)  # type: ignore[arg-type]
    setup = CatchSetup(9.81, 0.025, 0.005, 1.0, 1.0 / DT, "matched", 0.005, 0.05, 0.0)
    clearance = _clearance(samples, 0.0, float(samples.t[-1]), 0.05, 0.0)
    status, _ = _verdict(
        setup, ("caught", ""), clearance, SimpleNamespace(within=True),  # type: ignore[arg-type]
        None, SimpleNamespace(status="at_rest", duration=0.5), touch,  # type: ignore[arg-type]
    )  # fmt: skip
    assert status == "collided"


# -- a run whose finger touches before the hand is matched ------------------------------------


@pytest.fixture(scope="module")
def ur5_seed0():  # type: ignore[no-untyped-def]
    from tosscatch.config import apply_overrides
    from tosscatch.scenarios.pizza import run_pizza

    # the README's UR5 cell (h_d 0.1 m, n_d 0.1), seed 0, default noise: with the replans
    # keeping the margin itself (no standard deviations added) finger 2 touches about 6 ms
    # before the hand is matched
    table = {
        "robot": "ur5",
        "toss": {"h_d": 0.1, "n_d": 0.1},
        "catch": {"approach_margin_sigma": 0.0},
    }
    return run_pizza(apply_overrides(PizzaConfig(), table))


@needs_erd
def test_the_flight_stops_at_a_touch_during_the_matched_plan(ur5_seed0) -> None:  # type: ignore[no-untyped-def]
    """Recomputed from the logged samples: the first tick after the brake at which the hand
    touches the true dough is the flight's last, before the plan's catch time; the landing
    never started, and the catch's first touch is that contact."""
    from tosscatch.grasp import hand_clearance
    from tosscatch.scenarios.pizza.samples import after_release, fingers_in_tool

    f = ur5_seed0.flight
    s = after_release(f, fingers_in_tool(ur5_seed0.toss))
    points = np.concatenate([s.fingers, s.T_tool[:, None, :3, 3]], axis=1)
    gap = hand_clearance(s.T_dough, s.radius, s.thickness, points).per_sample
    touching = np.flatnonzero((s.t > f.t_release + f.separation.duration) & (gap <= 0.0))
    assert touching.size and touching[0] == len(s.t) - 1
    assert f.t_f < f.t_matched and f.landing is None
    touch = ur5_seed0.catch.first_touch
    assert touch.time == pytest.approx(f.t_f) and touch.before_t_f > 0.0
    # the absorb starts from the contact, the arm's state there
    assert ur5_seed0.absorb is not None and ur5_seed0.absorb.t[0] == pytest.approx(f.t_f)
    np.testing.assert_array_equal(ur5_seed0.absorb.q[0], f.arm.q[-1])
    reason = ur5_seed0.catch.outcome_reason
    if touch.relative_speed > SPEED_MAX:
        assert ur5_seed0.catch.outcome == "collided" and "above catch.touch_speed_max" in reason
    else:
        assert "a landing within" in reason


# -- replans keep the margin plus the estimate's standard deviation along the normal ----------


@pytest.fixture(scope="module")
def ur5_seed6():  # type: ignore[no-untyped-def]
    from tosscatch.config import apply_overrides
    from tosscatch.scenarios.pizza import run_pizza

    # seed 6: with the margin itself the executed clearance fell 0.14 mm short of it
    table = {"robot": "ur5", "seed": 6, "toss": {"h_d": 0.1, "n_d": 0.1}}
    return run_pizza(apply_overrides(PizzaConfig(), table))


@needs_erd
def test_replans_keep_the_margin_plus_the_estimates_deviation(ur5_seed6) -> None:  # type: ignore[no-untyped-def]
    """The last replan's approach margin is the configured one plus k standard deviations of
    its estimate along the predicted normal (recomputed from the prediction and covariance
    the plan was made on); the plan keeps it against the estimate, and the executed hand
    keeps the configured margin against the true dough."""
    from tosscatch.scenarios.pizza.landing import normal_std

    f, cc = ur5_seed6.flight, ur5_seed6.config.catch
    assert f.counts.replans > 0 and cc.approach_margin_sigma > 0.0
    pose, plan = f.pose_at_t_f, f.plan
    n = f.prediction.normal(pose.t - f.plan_time)
    sigma = normal_std(pose.cov_p, n)
    assert sigma > 0.0
    margin = plan.problem.approach.margin
    assert margin == pytest.approx(cc.approach_margin + cc.approach_margin_sigma * sigma, rel=1e-12)
    assert plan.clearance.minimum >= margin - 1e-9
    assert ur5_seed6.catch.min_clearance_before_contact >= cc.approach_margin
