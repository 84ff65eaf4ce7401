"""Free flight: conservation laws, the torque-free symmetric top, Sec. V-B and Table I.

Contracts: the RKMK4 simulator of eqs. (6)-(7) conserves the spatial angular momentum with a
time-varying inertia (axisymmetric dough and a general non-axisymmetric body) and the kinetic
energy with a constant one; it reproduces the analytic torque-free symmetric top and the
ballistic p_d(t); the closed-form predictor agrees with the simulator (two independent
implementations) for constant, default and measured shapes; Table I's formulas agree with a
simulated toss.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from tosscatch.bodies import (
    Dough,
    DoughState,
    MeasuredShape,
    SpinStretchShape,
    apex_height,
    desired_release_twist,
    predict,
    predict_many,
    revolutions,
    simulate_flight,
    time_of_flight,
)
from tosscatch.errors import BodyError

G = 9.81
RIGID = Dough(mass=0.4, radius=0.15, thickness=0.01)
STRETCH = Dough(mass=0.4, shape=SpinStretchShape(r0=0.15, h0=0.01, r_inf=0.18, tau=0.3))
_TM = np.linspace(0.0, 1.2, 25)
MEASURED = Dough(
    mass=0.4,
    shape=MeasuredShape(t=_TM, r=0.15 + 0.01 * np.sin(2.0 * _TM), h=0.01 * (1 + 0.1 * _TM)),
)


def _tilted_spin(t: float = 0.0) -> DoughState:
    """A dough spinning at ~49 rad/s about a normal tilted by ~0.2 rad, thrown upwards."""
    R0 = pin.exp3(np.array([0.2, -0.1, 0.3]))
    return DoughState(p=[0.3, -0.2, 1.0], v=[0.2, -0.1, 3.1], R=R0, omega=[2.0, -1.5, 49.2], t=t)


def _spatial_momentum(body: object, traj: object, k: int) -> np.ndarray:
    t = float(traj.t[k])  # type: ignore[attr-defined]
    return traj.R[k] @ body.inertia(t) @ traj.omega[k]  # type: ignore[attr-defined]


def test_spatial_angular_momentum_conserved_with_changing_shape() -> None:
    traj = simulate_flight(STRETCH, _tilted_spin(), duration=1.0, dt=2e-4)
    assert traj.ok
    pi0 = _spatial_momentum(STRETCH, traj, 0)
    drift = max(
        np.linalg.norm(_spatial_momentum(STRETCH, traj, k) - pi0) for k in range(len(traj.t))
    )
    assert drift / np.linalg.norm(pi0) < 1e-9
    # The shape really changed: c(t) w3 conserved while w3 itself dropped.
    assert traj.omega[-1, 2] < 0.85 * traj.omega[0, 2]


class _WobblyBody:
    """A general body: non-axisymmetric inertia I(t) = Q(t) D(t) Q(t)^T, both time-varying."""

    mass = 1.3

    def _parts(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        a = np.array([0.7, -0.4, 0.9])
        Q = pin.exp3(a * math.sin(1.7 * t))
        dQ = Q @ pin.skew(a * 1.7 * math.cos(1.7 * t) @ pin.Jexp3(a * math.sin(1.7 * t)).T)
        D = np.diag([1.0 + 0.3 * math.sin(3 * t), 2.0 + 0.2 * t, 2.5 - 0.4 * math.cos(t)])
        dD = np.diag([0.9 * math.cos(3 * t), 0.2, 0.4 * math.sin(t)])
        return Q, dQ, D, dD

    def inertia(self, t: float) -> np.ndarray:
        Q, _, D, _ = self._parts(t)
        return Q @ D @ Q.T

    def inertia_rate(self, t: float) -> np.ndarray:
        eps = 1e-6  # central difference of the exact law: error O(eps^2) ~ 1e-12
        return (self.inertia(t + eps) - self.inertia(t - eps)) / (2 * eps)


def test_spatial_angular_momentum_conserved_for_general_varying_inertia() -> None:
    body = _WobblyBody()
    state = DoughState(p=np.zeros(3), v=np.zeros(3), R=np.eye(3), omega=[3.0, -2.0, 5.0])
    traj = simulate_flight(body, state, duration=1.0, dt=5e-4)
    pi0 = _spatial_momentum(body, traj, 0)
    drift = max(np.linalg.norm(_spatial_momentum(body, traj, k) - pi0) for k in range(len(traj.t)))
    assert drift / np.linalg.norm(pi0) < 1e-9
    # ... and the body momentum I w itself is far from constant (a non-trivial test).
    L_end = body.inertia(1.0) @ traj.omega[-1]
    assert np.linalg.norm(L_end - body.inertia(0.0) @ traj.omega[0]) > 0.1 * np.linalg.norm(pi0)


def test_kinetic_energy_conserved_with_constant_inertia() -> None:
    traj = simulate_flight(RIGID, _tilted_spin(), duration=1.0, dt=2e-4)
    I = RIGID.inertia()
    energy = 0.5 * np.einsum("ni,ij,nj->n", traj.omega, I, traj.omega)
    assert np.max(np.abs(energy - energy[0])) / energy[0] < 1e-9


def test_body_rate_follows_torque_free_symmetric_top() -> None:
    # Euler's equations for I = diag(a, a, c): w3 constant and w1 + i w2 turning at
    # Omega = (c - a) w3 / a (Landau-Lifshitz Sec. 36).
    state = _tilted_spin()
    traj = simulate_flight(RIGID, state, duration=0.5, dt=2e-4)
    a, _, c = np.diag(RIGID.inertia())
    w0 = state.omega
    Omega = (c - a) * w0[2] / a
    z = (w0[0] + 1j * w0[1]) * np.exp(1j * Omega * (traj.t - state.t))
    assert np.allclose(traj.omega[:, 0], z.real, atol=1e-8)
    assert np.allclose(traj.omega[:, 1], z.imag, atol=1e-8)
    assert np.allclose(traj.omega[:, 2], w0[2], atol=1e-10)


@pytest.mark.parametrize("body", [RIGID, STRETCH], ids=["rigid", "stretch"])
def test_centre_of_mass_follows_closed_form_pd(body: Dough) -> None:
    # Satici Sec. V-B: p_d(t) = p0 + v0 t - gamma t^2 e3 / 2. The simulator integrates eq. (7)
    # in the body frame, which spins at 49 rad/s, so it is only RK4-accurate: check the
    # size of the error and its fourth-order decay.
    state = _tilted_spin()

    def error(dt: float) -> float:
        traj = simulate_flight(body, state, duration=0.64, dt=dt)
        t = traj.t - state.t
        p_d = state.p + t[:, None] * state.v - 0.5 * G * t[:, None] ** 2 * np.array([0, 0, 1])
        return float(np.max(np.abs(traj.p - p_d)))

    coarse, fine = error(8e-4), error(4e-4)
    assert fine < 1e-8
    assert 12.0 < coarse / fine < 20.0  # 2^4 = 16 for a fourth-order method


@pytest.mark.parametrize("body", [RIGID, STRETCH, MEASURED], ids=["rigid", "stretch", "measured"])
@pytest.mark.parametrize("t_start", [0.0, 0.15])
def test_closed_form_prediction_agrees_with_simulation(body: Dough, t_start: float) -> None:
    state = _tilted_spin(t_start)
    traj = simulate_flight(body, state, duration=0.64, dt=2e-4)
    for k in (len(traj.t) // 3, len(traj.t) - 1):
        pred = predict(body, state, float(traj.t[k]) - t_start)
        assert pred.t == pytest.approx(traj.t[k])
        assert np.max(np.abs(pred.p - traj.p[k])) < 1e-9
        assert np.max(np.abs(pred.v - traj.v[k])) < 1e-9
        assert np.linalg.norm(pin.log3(pred.R.T @ traj.R[k])) < 1e-8
        assert np.max(np.abs(pred.omega - traj.omega[k])) < 1e-6 * np.linalg.norm(state.omega)


@pytest.mark.parametrize("body", [RIGID, STRETCH], ids=["rigid", "stretch"])
def test_prediction_composes_and_inverts(body: Dough) -> None:
    state = _tilted_spin(0.05)
    direct = predict(body, state, 0.5)
    two = predict(body, predict(body, state, 0.2), 0.3)
    back = predict(body, direct, -0.5)
    for a, b in ((direct, two), (back, state)):
        assert a.t == pytest.approx(b.t)
        assert np.allclose(a.p, b.p, atol=1e-12)
        assert np.allclose(a.R, b.R, atol=1e-11)
        assert np.allclose(a.omega, b.omega, atol=1e-9)


@pytest.mark.parametrize("body", [RIGID, STRETCH], ids=["rigid", "stretch"])
def test_predict_many_matches_predict(body: Dough) -> None:
    state = _tilted_spin()
    times = np.array([0.0, 0.3, 0.1, 0.6, -0.05])
    batch = predict_many(body, state, times)
    for k, tau in enumerate(times):
        one = predict(body, state, float(tau))
        assert np.allclose(batch.p[k], one.p, atol=1e-14)
        assert np.allclose(batch.R[k], one.R, atol=1e-12)
        assert np.allclose(batch.omega[k], one.omega, atol=1e-10)
        assert batch.state(k).t == pytest.approx(one.t)


def test_table_one_agrees_with_simulated_toss() -> None:
    # Satici Sec. VI-A: h_d = 0.5 m and n_d = 5 turns from the release twist (Table I).
    h_d, n_d = 0.5, 5.0
    V = desired_release_twist(h_d, n_d)
    assert V[2] == pytest.approx(3.1321, abs=1e-4)
    assert V[5] == pytest.approx(49.199, abs=1e-3)
    t_f = time_of_flight(V[2])
    state = DoughState(p=[0, 0, 1.0], v=V[:3], R=np.eye(3), omega=V[3:])
    traj = simulate_flight(RIGID, state, duration=t_f + 0.05, dt=2e-4)
    z = traj.p[:, 2] - 1.0
    # Landing: linear interpolation of the downward zero crossing of z.
    k = int(np.nonzero((z[:-1] > 0) & (z[1:] <= 0))[0][-1])
    t_land = traj.t[k] - z[k] * (traj.t[k + 1] - traj.t[k]) / (z[k + 1] - z[k])
    assert t_land == pytest.approx(t_f, abs=1e-6)
    # Apex: a parabola through the three samples around the maximum.
    j = int(np.argmax(z))
    za, zb, zc = z[j - 1 : j + 2]
    apex = zb - (za - zc) ** 2 / (8 * (za - 2 * zb + zc))
    assert apex == pytest.approx(apex_height(V[2]), rel=1e-9)
    assert apex == pytest.approx(h_d, rel=1e-9)
    # Revolutions: unwrap the yaw of the body x axis up to the landing sample.
    yaw = np.unwrap(np.arctan2(traj.R[:, 1, 0], traj.R[:, 0, 0]))
    turns_at_land = np.interp(t_land, traj.t, yaw) / (2 * np.pi)
    assert turns_at_land == pytest.approx(revolutions(V[5], t_f), abs=1e-6)
    assert turns_at_land == pytest.approx(n_d, abs=1e-6)


def test_constant_world_force_through_wrench_input() -> None:
    # A world-fixed force f fed as a body wrench R^T f: p(t) = p0 + v0 t + (f/m - g e3) t^2/2.
    f_world = np.array([0.3, -0.2, 2.0])
    state = _tilted_spin()
    traj = simulate_flight(
        RIGID,
        state,
        duration=0.5,
        dt=2e-4,
        wrench=lambda t, s: np.concatenate([s.R.T @ f_world, np.zeros(3)]),
    )
    t = traj.t[-1]
    acc = f_world / RIGID.mass - np.array([0, 0, G])
    assert np.allclose(traj.p[-1], state.p + state.v * t + 0.5 * acc * t**2, atol=1e-9)


def test_constant_body_torque_changes_momentum_at_the_applied_rate() -> None:
    # d/dt pi = R tau (world torque); with a body torque about the symmetry axis of a spinning
    # flat disc the axis stays put, so pi(t) = pi0 + R e3 tau t.
    state = DoughState(p=np.zeros(3), v=np.zeros(3), R=np.eye(3), omega=[0, 0, 10.0])
    traj = simulate_flight(RIGID, state, duration=0.3, dt=1e-3, wrench=[0, 0, 0, 0, 0, 0.02])
    pi_end = traj.R[-1] @ RIGID.inertia() @ traj.omega[-1]
    assert np.allclose(pi_end, RIGID.inertia() @ state.omega + [0, 0, 0.02 * 0.3], atol=1e-12)


def test_blow_up_is_reported_as_status() -> None:
    state = DoughState(p=np.zeros(3), v=np.zeros(3), R=np.eye(3), omega=np.zeros(3))
    traj = simulate_flight(RIGID, state, duration=0.1, dt=1e-3, wrench=[1e308, 0, 0, 0, 0, 0])
    assert traj.status == "non_finite"
    assert not traj.ok
    assert np.all(np.isfinite(traj.p))


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda s: predict(RIGID, s, math.nan), "t"),
        (lambda s: predict(RIGID, s, 0.1, gravity=-1.0), "gravity"),
        (lambda s: predict("dough", s, 0.1), "dough"),  # type: ignore[arg-type]
        (lambda s: predict(RIGID, "state", 0.1), "state"),  # type: ignore[arg-type]
        (lambda s: predict_many(RIGID, s, [0.1, math.inf]), "times"),
        (lambda s: simulate_flight(RIGID, s, duration=0.0, dt=1e-3), "duration"),
        (lambda s: simulate_flight(RIGID, s, duration=0.1, dt=-1e-3), "dt"),
        (lambda s: simulate_flight(RIGID, s, duration=0.1, dt=1e-3, wrench=[1, 2]), "wrench"),
        (lambda s: simulate_flight(object(), s, duration=0.1, dt=1e-3), "body"),
        (
            lambda s: simulate_flight(RIGID, s, 0.1, 1e-3, wrench=lambda t, st: [1.0, 2.0]),
            "wrench(t, state)",
        ),
        (lambda s: desired_release_twist(0.0, 5), "h_d"),
        (lambda s: desired_release_twist(0.5, -1), "n_d"),
        (lambda s: time_of_flight(-1.0), "v0_z"),
        (lambda s: revolutions(10.0, -0.1), "t_flight"),
    ],
)
def test_bad_input_names_the_field(call: object, field: str) -> None:
    with pytest.raises(BodyError) as info:
        call(_tilted_spin())  # type: ignore[operator]
    assert info.value.field == field


def test_predict_many_rejects_non_vector_times() -> None:
    with pytest.raises(BodyError) as info:
        predict_many(RIGID, _tilted_spin(), np.zeros((2, 2)))
    assert info.value.field == "times"
