"""Contracts of the dynamical-system planner on a ballistic path (Schill eqs. (11)-(14))."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tosscatch.errors import PlanningError
from tosscatch.redundancy.ballistic_path import (
    BallisticPath,
    ballistic_path_step,
    plan_ballistic_path,
)

G = 9.81
PATH = BallisticPath((0.13, 0.56), 4.2, math.radians(-39.0), G)


def test_zero_input_reproduces_free_flight() -> None:
    plan = plan_ballistic_path(PATH, 0.06, 1e-3)
    err = np.max(np.linalg.norm(plan.x - PATH.part_position(plan.t), axis=-1))
    assert err < 1e-12
    # The velocity also matches the part's: [u, w0 - g t].
    vel = np.column_stack(
        [np.full_like(plan.t, PATH.horizontal_speed), PATH.initial_vertical_speed - G * plan.t]
    )
    assert np.max(np.abs(plan.xdot - vel)) < 1e-11


def test_throwing_point_of_table_i() -> None:
    # Schill Sec. IV-B: the nominal path corresponds to a zero-height throw from x = -2.15 m.
    u, w0 = PATH.horizontal_speed, PATH.initial_vertical_speed
    t_back = (w0 - math.sqrt(w0**2 + 2 * G * PATH.x0[1])) / G  # x2(t) = 0, t < 0
    x_throw = PATH.x0[0] + u * t_back
    # -2.160 m from the rounded Table I values; the paper states -2.15 m.
    assert x_throw == pytest.approx(-2.15, abs=0.015)


@pytest.mark.parametrize("gamma_g", [-1.0, 2.0, 6.0])
def test_stays_on_path_and_speed_law(gamma_g: float) -> None:
    gamma = gamma_g * G
    plan = plan_ballistic_path(PATH, 0.06, 1e-3, gamma)
    assert plan.path_error_max < 1e-9  # on the parabola x2(x1)
    alpha = PATH.heading_at(plan.x[:, 0])
    e_t = np.column_stack([np.cos(alpha), np.sin(alpha)])
    # Velocity tangent to the path, speed derivative -g sin(alpha) - gamma_rel.
    speed = np.linalg.norm(plan.xdot, axis=-1)
    assert np.max(np.abs(plan.xdot - speed[:, None] * e_t)) < 1e-12
    tangential = np.sum(plan.xddot * e_t, axis=-1)
    assert np.max(np.abs(tangential - (-G * np.sin(alpha) - gamma))) < 1e-9


def test_acceleration_matches_finite_differences() -> None:
    ramp = lambda t: 4 * G * t / 0.06  # noqa: E731
    fine = plan_ballistic_path(PATH, 0.06, 1e-5, ramp)
    fd = np.gradient(fine.xdot, fine.t, axis=0, edge_order=2)
    assert np.max(np.abs(fd[5:-5] - fine.xddot[5:-5])) < 1e-5 * np.max(np.abs(fine.xddot))


def test_rk4_converges_with_fourth_order() -> None:
    ramp = lambda t: 0.0 if t < 0.03 else 4 * G * (t - 0.03) / 0.03  # noqa: E731
    path = BallisticPath((0.13, 0.56), 1.0, math.radians(-60.0), G)  # strongly curved
    ref = plan_ballistic_path(path, 0.06, 0.06 / 3840, ramp)
    errs = []
    for n in (15, 30, 60):
        plan = plan_ballistic_path(path, 0.06, 0.06 / n, ramp)
        errs.append(np.linalg.norm(plan.xi[-1] - ref.xi[-1]))
    # The ramp has a kink at 30 ms on the grid; away from it RK4 is fourth order.
    assert errs[0] / errs[1] > 12 and errs[1] / errs[2] > 12


def test_real_time_step_equals_plan() -> None:
    plan = plan_ballistic_path(PATH, 0.01, 1e-3, 3 * G)
    xi = PATH.initial_state()
    for _ in range(10):
        xi = ballistic_path_step(PATH, xi, 3 * G, 1e-3)
    assert np.allclose(xi, plan.xi[-1], atol=1e-15)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"x0": (0.1, 0.5), "v0": 0.0, "heading": 0.0}, "v0"),
        ({"x0": (0.1, 0.5), "v0": 1.0, "heading": 2.0}, "heading"),
        ({"x0": (0.1, np.nan), "v0": 1.0, "heading": 0.0}, "x0"),
    ],
)
def test_bad_path_input(kwargs: dict, field: str) -> None:
    with pytest.raises(PlanningError) as info:
        BallisticPath(**kwargs)
    assert info.value.field == field


def test_bad_plan_input() -> None:
    with pytest.raises(PlanningError, match="dt"):
        plan_ballistic_path(PATH, 0.01, 0.02)
    with pytest.raises(PlanningError, match="t_f"):
        plan_ballistic_path(PATH, -1.0)
