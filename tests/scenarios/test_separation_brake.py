"""The separation brake (:mod:`tosscatch.scenarios.pizza.separation`).

Its reference twist and its rate against finite differences of its own poses (on the
manifold: ``log(T(t)^-1 T(t + h)) / h``); its palm stays parallel to the dough's lower face
on the torque-free flight through the release state (integrated here by RKMK4, not the
closed form the brake uses), and its separation along the normal is
``(1 + brake_margin - n_z) g t^2 / 2``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from tosscatch.bodies import Dough, DoughState, simulate_flight
from tosscatch.planning import FlightPrediction, ToolState
from tosscatch.scenarios.pizza.separation import DEPTH, SeparationBrake, separation_time

G = 9.81


def _release() -> tuple[Dough, DoughState]:
    dough = Dough(mass=0.2, radius=0.15, thickness=0.01)
    R = np.asarray(pin.exp3(np.array([0.02, -0.03, 0.3])))
    state = DoughState(
        np.array([0.33, -0.25, 1.63]), np.array([0.02, -0.02, 0.9]), R,
        np.array([0.75, -0.5, 49.0]), 0.0,
    )  # fmt: skip
    return dough, state


def _brake(margin: float = 0.005) -> tuple[SeparationBrake, Dough, DoughState]:
    dough, state = _release()
    l_h = 0.025
    tool = ToolState(
        state.p - l_h * state.R[:, 2], state.v, np.zeros(3), state.R, state.omega, np.zeros(3)
    )
    flight = FlightPrediction.from_dough(dough, state, G)
    return SeparationBrake.of(tool, flight, 0.0, G, 0.2, margin), dough, state


def test_the_reference_twist_is_the_derivative_of_its_poses() -> None:
    brake, _, _ = _brake()
    h = 1e-6
    for t in (0.0, 0.02, 0.05):
        a, b, c = brake.reference(t - h), brake.reference(t), brake.reference(t + h)
        V_fd = pin.log6(np.linalg.inv(a.T_world_ref) @ c.T_world_ref).vector / (2 * h)
        assert np.allclose(V_fd, b.V_ref_body, atol=1e-5 * np.max(np.abs(b.V_ref_body)))
        dV_fd = (c.V_ref_body - a.V_ref_body) / (2 * h)
        assert np.allclose(dV_fd, b.Vdot_ref_body, atol=1e-4 * max(1.0, np.max(np.abs(dV_fd))))


def test_the_palm_stays_parallel_and_separates_at_the_brake_margin() -> None:
    brake, dough, state = _brake()
    s = brake.duration
    assert s == pytest.approx(separation_time(DEPTH * 0.005, G, 0.2))
    traj = simulate_flight(dough, state, s, 1e-4, gravity=G)
    n0 = state.R[:, 2]
    # the margin at separation_time(margin), DEPTH margins at the brake's end (vertical normal)
    scale = (1.2 - n0[2]) / 0.2
    for t, depth in ((separation_time(0.005, G, 0.2), 0.005), (s, DEPTH * 0.005)):
        i = int(np.argmin(np.abs(traj.t - t)))
        t_i = float(traj.t[i])
        T = brake.reference(t_i).T_world_ref
        gap = float(n0 @ (traj.state(i).p - T[:3, 3])) - 0.025
        assert gap == pytest.approx(depth * scale * (t_i / t) ** 2, rel=1e-6)
    for i in range(0, len(traj.t), 50):
        t = float(traj.t[i])
        truth = traj.state(i)
        T = brake.reference(t).T_world_ref
        tilt = math.acos(min(1.0, float(T[:3, 2] @ truth.R[:, 2])))
        assert tilt < 1e-6  # parallel to the lower face (rad)
        n0 = state.R[:, 2]
        gap = float(n0 @ (truth.p - T[:3, 3])) - 0.025
        # the hand at -(1 + 0.2) g along n0, the dough at -g along z: n0 . relative accel
        assert gap == pytest.approx(0.5 * G * (1.2 - n0[2]) * t * t, abs=1e-8)
