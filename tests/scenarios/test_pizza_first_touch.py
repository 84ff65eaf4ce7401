"""The catch's first touch (``catch.first_touch``) against a hand and dough of known motion.

A level disc falls at a constant speed while spinning about its normal above a hand at rest;
its lower face reaches a fingertip at a time known in closed form, and there the dough's
material point moves at the fall speed along the normal and at ``spin x radius`` in its
plane. The first touch must be the first control tick at or after that time, with those
speeds, whatever the tick's phase relative to the crossing.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from tosscatch.bodies import DoughTrajectory
from tosscatch.scenarios.pizza.catch import first_touch
from tosscatch.scenarios.pizza.samples import AfterRelease

RADIUS, THICKNESS = 0.15, 0.004  # [m]


def _scene(fall: float, spin: float, lead: float, dt: float = 1e-3):  # type: ignore[no-untyped-def]
    """Samples from t = 0 (the release, the first sample) over 0.2 s; the lower face starts
    ``lead`` [m] above a fingertip at ``(0.1, 0, 0)``, the palm at the origin."""
    t = np.arange(0.0, 0.2 + 0.5 * dt, dt)
    n = len(t)
    centre_z = lead + 0.5 * THICKNESS - fall * t  # the disc's centre above the origin
    angle = spin * t
    R = np.zeros((n, 3, 3))
    R[:, 0, 0], R[:, 0, 1] = np.cos(angle), -np.sin(angle)
    R[:, 1, 0], R[:, 1, 1] = np.sin(angle), np.cos(angle)
    R[:, 2, 2] = 1.0
    p = np.zeros((n, 3))
    p[:, 2] = centre_z
    v = np.tile([0.0, 0.0, -fall], (n, 1))
    omega = np.tile([0.0, 0.0, spin], (n, 1))  # body; the normal is the world z
    dough = DoughTrajectory(t=t, p=p, v=v, R=R, omega=omega)
    T_tool = np.tile(np.eye(4), (n, 1, 1))
    finger = np.array([0.1, 0.0, 0.0])
    T_dough = np.tile(np.eye(4), (n, 1, 1))
    T_dough[:, :3, :3], T_dough[:, :3, 3] = R, p
    samples = AfterRelease(
        t=t[1:], T_tool=T_tool[1:], T_dough=T_dough[1:],
        fingers=np.tile(finger, (n - 1, 1, 1)),
        radius=np.full(n - 1, RADIUS), thickness=np.full(n - 1, THICKNESS),
    )  # fmt: skip
    arm = SimpleNamespace(V_tool=np.zeros((n, 6)))
    flight = SimpleNamespace(t_release=0.0, dough_true=dough, arm=arm)
    return samples, flight


@pytest.mark.parametrize("lead", [0.0101, 0.01037, 0.0109])
def test_the_first_touch_is_the_first_tick_past_the_crossing(lead: float) -> None:
    fall, spin, dt = 0.1, 40.0, 1e-3
    samples, flight = _scene(fall, spin, lead, dt)
    touch = first_touch(samples, flight, start=0.0, t_matched=0.15)  # type: ignore[arg-type]
    assert touch is not None
    crossing = lead / fall  # [s] the lower face at the fingertip's height
    tick = math.ceil(crossing / dt - 1e-9) * dt
    assert touch.time == pytest.approx(tick, abs=1e-12)
    assert touch.before_t_f == pytest.approx(0.15 - tick, abs=1e-12)
    assert touch.point == "finger 1"  # the palm is level with it: the first point of equal gap
    assert touch.normal_speed == pytest.approx(fall, rel=1e-9)
    assert touch.slip_speed == pytest.approx(spin * 0.1, rel=1e-9)


def test_the_hand_twist_enters_the_relative_speeds() -> None:
    """A tool (its samples fixed, its logged twist given) falling 0.05 m/s slower than the
    dough and turning with its spin about the same axis closes at 0.05 m/s without slip:
    the speeds are the hand's point against the dough's material point, not the dough's."""
    fall, spin = 0.1, 40.0
    samples, flight = _scene(fall, spin, 0.0105)
    flight.arm.V_tool[:] = [0.0, 0.0, -fall + 0.05, 0.0, 0.0, spin]
    touch = first_touch(samples, flight, start=0.0, t_matched=1.0)  # type: ignore[arg-type]
    assert touch is not None
    assert touch.normal_speed == pytest.approx(0.05, rel=1e-9)
    assert touch.slip_speed == pytest.approx(0.0, abs=1e-12)


def test_no_touch_within_the_start_window() -> None:
    samples, flight = _scene(0.1, 40.0, 0.0)  # touching from the release on
    assert first_touch(samples, flight, start=0.0, t_matched=1.0) is not None  # type: ignore[arg-type]
    late = first_touch(samples, flight, start=0.05, t_matched=1.0)  # type: ignore[arg-type]
    assert late is not None and late.time > 0.05
