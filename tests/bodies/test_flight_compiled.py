"""The compiled flight (:func:`tosscatch.bodies.flight.rkmk4_flight`) against the Python
RKMK4 (``simulate_flight(..., compiled=False)``: Pinocchio's ``exp3`` and ``Jlog3``, NumPy,
the air's wrench as :func:`~tosscatch.bodies.aero_wrench`'s callable).

The two share only the algorithm; they must agree to rounding over a whole toss in a
vacuum, under a constant wrench, in air with a wind and a stretching dough, and for a
general (non-axisymmetric, time-varying) inertia, and report a blow-up at the same step.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from tosscatch.bodies import DiscAerodynamics, Dough, DoughState, aero_wrench
from tosscatch.bodies.flight import (
    AirWrench,
    FlightTrajectory,
    flight_step_unchecked,
    simulate_flight,
)
from tosscatch.bodies.shape import SpinStretchShape

SHAPE = SpinStretchShape(0.15, 0.01, r_inf=0.2, tau=0.4, t0=1.0)
STRETCH = Dough(mass=0.4, shape=SHAPE)
AIR = AirWrench(DiscAerodynamics(wind=np.array([0.5, -0.2, 0.1])), SHAPE)


def _state() -> DoughState:
    R = np.asarray(pin.exp3(np.array([0.2, -0.1, 0.3])))
    return DoughState(p=np.zeros(3), v=np.array([0.3, 0.1, 2.5]), R=R,
                      omega=np.array([0.8, -0.5, 50.0]), t=1.0)  # fmt: skip


class _Tumbling:
    """A non-axisymmetric body whose inertia turns and grows (no Dough shortcut)."""

    mass = 0.5

    def inertia(self, t: float) -> np.ndarray:
        R = np.asarray(pin.exp3(np.array([0.3, 0.2, 0.1]) * t))
        return (1.0 + 0.2 * t) * R @ np.diag([0.002, 0.003, 0.005]) @ R.T

    def inertia_rate(self, t: float, h: float = 1e-6) -> np.ndarray:
        return (self.inertia(t + h) - self.inertia(t - h)) / (2.0 * h)


def _close(a: FlightTrajectory, b: FlightTrajectory) -> None:
    assert (a.status, a.steps, a.dt) == (b.status, b.steps, b.dt)
    np.testing.assert_array_equal(a.t, b.t)
    for name in ("p", "v", "R", "omega"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.abs(x - y).max() <= 1e-12 * max(1.0, float(np.abs(y).max())), name


@pytest.mark.parametrize(
    "wrench",
    [None, np.array([0.1, 0.2, -0.3, 0.01, 0.02, 0.003]), AIR],
    ids=["vacuum", "constant", "air"],
)
def test_the_compiled_flight_is_the_python_flight(wrench: object) -> None:
    args = (STRETCH, _state(), 0.6, 0.005)
    ours = simulate_flight(*args, wrench=wrench)
    _close(ours, simulate_flight(*args, wrench=wrench, compiled=False))
    assert ours.steps == 120


def test_a_general_inertia_flies_the_same_compiled() -> None:
    args = (_Tumbling(), _state(), 0.3, 0.002)
    _close(simulate_flight(*args), simulate_flight(*args, compiled=False))


def test_the_air_changes_the_flight_as_the_callable_wrench_does() -> None:
    """The air's wrench as data flies as :func:`aero_wrench`'s callable (the reference path
    for any callable), and it is not a vacuum."""
    args = (STRETCH, _state(), 0.5, 0.005)
    ours = simulate_flight(*args, wrench=AIR)
    _close(ours, simulate_flight(*args, wrench=aero_wrench(AIR.aero, SHAPE)))
    assert np.abs(ours.p[-1] - simulate_flight(*args).p[-1]).max() > 1e-3
    s = ours.state(17)
    np.testing.assert_array_equal(AIR(1.3, s), aero_wrench(AIR.aero, SHAPE)(1.3, s))


def test_a_blow_up_stops_both_at_the_same_step() -> None:
    args = (STRETCH, _state(), 0.1, 1e-3)
    wrench = np.array([1e308, 0.0, 0.0, 0.0, 0.0, 0.0])
    ours = simulate_flight(*args, wrench=wrench)
    assert ours.status == "non_finite"
    _close(ours, simulate_flight(*args, wrench=wrench, compiled=False))


@pytest.mark.parametrize("wrench", [None, AIR], ids=["vacuum", "air"])
def test_one_unchecked_step_is_the_checked_flight_of_one_step(wrench: AirWrench | None) -> None:
    """The control loop's one step from a camera instant against ``simulate_flight`` over
    the same single step (to the bit) and against the Python RKMK4 (to rounding)."""
    for h in (1e-4, 1e-3, 4e-3):
        ours = flight_step_unchecked(STRETCH, _state(), h, wrench, 9.81)
        assert ours is not None
        whole = simulate_flight(STRETCH, _state(), h, h, wrench=wrench)
        python = simulate_flight(STRETCH, _state(), h, h, wrench=wrench, compiled=False)
        assert ours.t == whole.final.t
        for name in ("p", "v", "R", "omega"):
            np.testing.assert_array_equal(getattr(ours, name), getattr(whole.final, name))
            np.testing.assert_allclose(getattr(ours, name), getattr(python, name)[-1], atol=1e-12)
    fast_state = DoughState(p=np.zeros(3), v=np.array([1e200, 0.0, 0.0]), R=np.eye(3),
                            omega=np.zeros(3), t=1.0)  # fmt: skip
    assert flight_step_unchecked(STRETCH, fast_state, 1e-3, AIR, 9.81) is None  # drag overflows
