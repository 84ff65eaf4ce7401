"""The planner's flight prediction moved in time, and the osculating flight of a flight in air.

Contracts: ``rebased(t)`` is the bodies' closed-form flight re-started at ``t`` (an
independent implementation, :func:`tosscatch.bodies.predict`); rebasing there and back is the
identity; the osculating flight through a state of a flight in air has that state's
position, velocity, normal and normal rate at the osculation time, and elsewhere differs by
no more than half the largest air acceleration times the squared time offset.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from tosscatch.bodies import (
    DiscAerodynamics,
    Dough,
    DoughState,
    aero_wrench,
    predict,
    simulate_flight,
)
from tosscatch.errors import PlanningError
from tosscatch.planning import FlightPrediction

DOUGH = Dough(mass=0.4, radius=0.15, thickness=0.01)


def _state(seed: int) -> DoughState:
    rng = np.random.default_rng(seed)
    return DoughState(
        p=[0.3, -0.25, 1.6],
        v=np.array([0.1, -0.1, 3.1]) + rng.normal(size=3) * 0.1,
        R=pin.exp3(rng.normal(size=3) * 0.1),
        omega=np.array([0.75, -0.5, 49.0]) + rng.normal(size=3),
    )


@pytest.mark.parametrize("t", [-0.3, 0.0, 0.17, 0.45])
def test_rebased_is_the_bodies_flight_restarted_there(t: float) -> None:
    state = _state(1)
    flight = FlightPrediction.from_dough(DOUGH, state)
    moved = flight.rebased(t)
    there = FlightPrediction.from_dough(DOUGH, predict(DOUGH, state, t))
    for name in ("p0", "v0", "R0", "omega0"):
        assert np.allclose(getattr(moved, name), getattr(there, name), atol=1e-12), name
    for s in (-0.1, 0.0, 0.2):
        assert np.allclose(moved.p(s), flight.p(t + s), atol=1e-12)
        assert np.allclose(moved.R(s), flight.R(t + s), atol=1e-12)
        assert np.allclose(moved.normal_rate(s), flight.normal_rate(t + s), atol=1e-10)
    back = moved.rebased(-t)
    assert np.allclose(back.p0, flight.p0, atol=1e-12)
    assert np.allclose(back.R0, flight.R0, atol=1e-12)
    assert np.allclose(back.omega0, flight.omega0, atol=1e-12)


def test_osculating_flight_of_a_flight_in_air() -> None:
    state = _state(2)
    air = DiscAerodynamics()
    T = 0.4  # [s]: the osculation (catch) time
    truth = simulate_flight(DOUGH, state, 0.5, 1e-3, wrench=aero_wrench(air, DOUGH.shape))
    k_T = round(T / truth.dt)
    at_T = truth.state(k_T)
    a, c = DOUGH.principal_inertia(T)
    osc = FlightPrediction(at_T.p, at_T.v, at_T.R, at_T.omega, 9.81, a, c).rebased(-T)
    assert np.allclose(osc.p(T), at_T.p, atol=1e-12)
    assert np.allclose(osc.v(T), at_T.v, atol=1e-12)
    assert np.allclose(osc.normal(T), at_T.R[:, 2], atol=1e-12)
    w_world = at_T.R @ at_T.omega
    assert np.allclose(osc.normal_rate(T), np.cross(w_world, at_T.R[:, 2]), atol=1e-9)
    # away from T: the air's acceleration, at most |a_air|, makes the difference
    a_air = max(
        float(np.linalg.norm(air.force(truth.v[k], truth.R[k][:, 2], 0.15))) / DOUGH.mass
        for k in range(len(truth.t))
    )
    for dt in (-0.2, -0.05, -0.02, 0.02, 0.05, 0.1):
        k = k_T + round(dt / truth.dt)
        gap = float(np.linalg.norm(osc.p(T + dt) - truth.p[k]))
        assert gap <= 0.5 * a_air * dt * dt * (1.0 + 1e-6) + 1e-9
    assert float(np.linalg.norm(osc.p(0.0) - state.p)) > 0.005  # the air really acted


def test_rebased_rejects_a_non_finite_time() -> None:
    flight = FlightPrediction.from_dough(DOUGH, _state(3))
    with pytest.raises(PlanningError) as info:
        flight.rebased(math.nan)
    assert info.value.field == "t"


def test_the_body_angular_acceleration_is_eulers_and_the_rates_derivative() -> None:
    """``omega_rate`` against central differences of ``omega`` and against Euler's
    torque-free equations ``I^-1 (I w x w)`` with the full inertia (independent forms)."""
    a, c = 0.0023, 0.0045
    flight = FlightPrediction(
        np.zeros(3), np.zeros(3), np.eye(3), np.array([1.3, -0.7, 49.0]), 9.81, a, c
    )
    inertia = np.array([a, a, c])
    h = 1e-6
    for t in (0.0, 0.013, 0.2):
        fd = (flight.omega(t + h) - flight.omega(t - h)) / (2.0 * h)
        assert np.allclose(flight.omega_rate(t), fd, rtol=1e-6, atol=1e-6)
        w = flight.omega(t)
        euler = np.cross(inertia * w, w) / inertia
        assert np.allclose(flight.omega_rate(t), euler, rtol=1e-12, atol=1e-12)
