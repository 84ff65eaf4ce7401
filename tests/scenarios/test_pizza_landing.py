"""The landing's reference (:mod:`tosscatch.scenarios.pizza.landing`) against finite
differences on SE(3), and its closing profile against its own derivatives.

The reference is derived in closed form (pose, body twist, the twist's derivative); here the
twist is recomputed from the pose by central differences of ``log(T(t - h)^-1 T(t + h))`` and
the derivative from the twist, on a precessing, spinning dough with an offset that has a
lateral part (so that every term of the derivation is exercised).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tosscatch.lie import log_se3
from tosscatch.planning import FlightPrediction
from tosscatch.scenarios.pizza.landing import Landing, LandingProfile, landing_reference

H = 1e-5  # [s] central-difference step


def _flight() -> FlightPrediction:
    R0 = Rotation.from_rotvec([0.2, -0.1, 0.4]).as_matrix()
    return FlightPrediction(
        p0=np.array([0.3, -0.2, 1.1]), v0=np.array([0.2, 0.1, -1.5]), R0=R0,
        omega0=np.array([1.5, -0.8, 45.0]), gravity=9.81, inertia_xy=0.004, inertia_z=0.0079,
    )  # fmt: skip


R_OFF = Rotation.from_rotvec([0.0, 0.0, 0.7]).as_matrix()
P_OFF = np.array([0.003, -0.002, -0.027])
PROFILE = LandingProfile(gap=0.002, speed=0.03, ramp=0.02)


def _ref(t: float):  # type: ignore[no-untyped-def]
    return landing_reference(_flight(), t, R_OFF, P_OFF, PROFILE.closing(t - 0.1))


@pytest.mark.parametrize("t", [0.105, 0.13, 0.2])  # in the ramp, after it
def test_the_twist_is_the_pose_rate(t: float) -> None:
    T0, T1 = _ref(t - H).T_world_ref, _ref(t + H).T_world_ref
    V_fd = log_se3(np.linalg.inv(T0) @ T1) / (2.0 * H)
    V = _ref(t).V_ref_body
    assert np.allclose(V, V_fd, atol=1e-6 * (1.0 + np.abs(V).max())), (V, V_fd)


@pytest.mark.parametrize("t", [0.105, 0.13, 0.2])
def test_the_twist_derivative_is_the_twist_rate(t: float) -> None:
    dV_fd = (_ref(t + H).V_ref_body - _ref(t - H).V_ref_body) / (2.0 * H)
    dV = _ref(t).Vdot_ref_body
    assert np.allclose(dV, dV_fd, atol=1e-4 * (1.0 + np.abs(dV).max())), (dV, dV_fd)


def test_the_profile_is_smooth_and_its_own_derivative() -> None:
    p = PROFILE
    for tau in (0.003, 0.01, 0.019, 0.05):
        s0, s1 = p.closing(tau - H)[0], p.closing(tau + H)[0]
        _, rate, accel = p.closing(tau)
        # central differences err by h^2 s^(3) / 6, below 1e-8 m/s here
        assert rate == pytest.approx((s1 - s0) / (2.0 * H), abs=1e-8)
        r0, r1 = p.closing(tau - H)[1], p.closing(tau + H)[1]
        assert accel == pytest.approx((r1 - r0) / (2.0 * H), abs=1e-5)  # h^2 s^(4) / 6
    # continuous at the start and at the ramp's end (value, rate, acceleration)
    for edge in (0.0, p.ramp):
        before, after = p.closing(edge - 1e-9), p.closing(edge + 1e-9)
        assert np.allclose(before, after, atol=1e-6)
    assert p.closing(0.1)[1] == p.speed


def test_time_to_inverts_the_closing() -> None:
    for distance in (1e-5, 1e-4, 0.0003, 0.002, 0.01):
        tau = PROFILE.time_to(distance)
        assert PROFILE.closing(tau)[0] == pytest.approx(distance, rel=1e-9)


def test_the_landing_starts_at_the_planned_pose_and_closes_along_the_normal() -> None:
    """At t_f the reference is the given tool pose; later the tool origin is ``s(tau)``
    closer to the predicted dough along its normal, and moves as the dough's material point
    there plus ``s'`` along the normal."""
    f = _flight()
    T_tool = np.eye(4)
    T_tool[:3, :3] = f.R(0.1) @ R_OFF
    T_tool[:3, 3] = f.p(0.1) + f.R(0.1) @ P_OFF
    landing = Landing.start(f, 0.0, T_tool, 0.1, PROFILE, sigma_normal=0.0005)
    assert np.allclose(landing.reference(0.1).T_world_ref, T_tool, atol=1e-12)
    assert landing.timeout == pytest.approx(PROFILE.time_to(0.002 + 0.0015))
    t = 0.16
    ref = landing.reference(t)
    n, R, p = f.normal(t), f.R(t), f.p(t)
    s, ds, _ = PROFILE.closing(t - 0.1)
    p_ref = ref.T_world_ref[:3, 3]
    assert n @ (p_ref - p) == pytest.approx(P_OFF[2] + s, abs=1e-12)
    w_world = R @ f.omega(t)
    v_material = f.v(t) + np.cross(w_world, p_ref - p)
    v_ref = ref.T_world_ref[:3, :3] @ ref.V_ref_body[:3]
    assert np.allclose(v_ref - v_material, ds * n, atol=1e-12)
    assert np.allclose(ref.T_world_ref[:3, :3] @ ref.V_ref_body[3:], w_world, atol=1e-12)


# -- the default run -----------------------------------------------------------------------

#: [m/s] the tracking's part of the normal relative velocity at the first touch (the hand
#: follows its reference along the normal within a few mm/s on the default run).
TRACKING_NORMAL = 0.01


@pytest.fixture(scope="module")
def landed():  # type: ignore[no-untyped-def]
    from tosscatch.scenarios.pizza import PizzaConfig, run_pizza

    return run_pizza(PizzaConfig())


def test_the_run_ends_at_the_first_touch_after_the_matched_time(landed) -> None:  # type: ignore[no-untyped-def]
    """Recomputed from the logged samples: no tick after the brake touches the dough before
    the flight's last sample, which does; it comes after the plan's catch time and before
    the landing's timeout."""
    from tosscatch.grasp import hand_clearance
    from tosscatch.scenarios.pizza.samples import after_release, fingers_in_tool

    f = landed.flight
    s = after_release(f, fingers_in_tool(landed.toss))
    points = np.concatenate([s.fingers, s.T_tool[:, None, :3, 3]], axis=1)
    gap = hand_clearance(s.T_dough, s.radius, s.thickness, points).per_sample
    after_brake = s.t > f.t_release + f.separation.duration
    touching = np.flatnonzero(after_brake & (gap <= 0.0))
    assert touching.size and touching[0] == len(s.t) - 1
    assert f.t_matched < f.t_f <= f.t_matched + f.landing.timeout + 1e-3
    touch = landed.catch.first_touch
    assert touch.time == pytest.approx(f.t_f) and touch.before_t_f < 0.0


def test_the_normal_relative_velocity_is_the_closing_and_the_estimate(landed) -> None:  # type: ignore[no-untyped-def]
    """At the first touch the dough's centre moves against the hand, along the normal, as
    the landing's reference says: ``-s' n`` plus the last prediction's error ``(v - v_hat) -
    w_hat x (p - p_hat)``, up to the tracking."""
    tr = landed.trajectories
    k = int(tr["contact_index"])
    T_t, T_o = tr["T_world_tool"][k], tr["T_world_dough"][k]
    V_t, V_o = tr["V_tool_body"][k], tr["V_dough_body"][k]
    R_t, p, v = T_t[:3, :3], T_o[:3, 3], T_o[:3, :3] @ V_o[:3]
    w_t = R_t @ V_t[3:]
    dv = v - (R_t @ V_t[:3] + np.cross(w_t, p - T_t[:3, 3]))
    f = landed.flight
    a = f.landing
    h, pred = f.t_f - a.t_prediction, a.prediction
    rate = a.profile.closing(f.t_f - a.t_matched)[1]
    n_hat = pred.normal(h)
    expected = (v - pred.v(h)) - np.cross(pred.R(h) @ pred.omega(h), p - pred.p(h)) - rate * n_hat
    n = T_o[:3, 2]
    assert abs(float(n @ (dv - expected))) < TRACKING_NORMAL
    assert float(n @ dv) == pytest.approx(landed.catch.impact.relative_normal_velocity, abs=1e-9)


def test_the_window_left_the_landing_room_for_two_standard_deviations(landed) -> None:  # type: ignore[no-untyped-def]
    """The room the first plan's window left after the matched time (``Landing.room``, from a
    covariance forecast made at the plan, before any camera frame) is the landing closing its
    gap plus ``catch.landing_hold_sigma`` standard deviations: the forecast one agrees with
    the standard deviation the frames really gave there (the estimator's log; every frame
    accepted on the default run, the normal within 1.5 deg of the vertical, so its z std is
    the normal's to 3e-4) within 10 % (measured 5 %: in air the forecast linearises about the
    predicted mean and the prior coefficients, the filter about the estimates; the forecast's
    own test bounds it by 2 % for a longer flight). A forecast at half the frame rate would be
    40 % off."""
    f, cc = landed.flight, landed.config.catch
    log, a = f.estimates, f.landing
    assert np.all(log.accepted)
    j = int(np.searchsorted(log.t, a.t_matched, side="right")) - 1  # the frames fused by then
    assert a.t_matched - log.t[j] < 1.0 / landed.config.camera.rate
    prof = a.profile
    assert a.room > prof.ramp  # past the ramp the closing is linear: invert it
    sigma_forecast = (prof.speed * (a.room - 0.5 * prof.ramp) - prof.gap) / cc.landing_hold_sigma
    assert sigma_forecast == pytest.approx(float(log.sigma_p_world[j, 2]), rel=0.1)
