"""The friction screen against a brute force: the largest of every sample's own exact
requirement (:func:`~tosscatch.grasp.min_friction`, one wrench at a time), for a grasp whose
wrench fixes the normal forces (the compiled scan) and for one whose internal forces move
them (the certificate before the conic scan)."""

from __future__ import annotations

import numpy as np
import pytest

from tosscatch.grasp import (
    Grasp,
    contact_frames_under_disc,
    make_grasp,
    min_friction,
    min_friction_along,
)
from tosscatch.planning.toss import TossPlan, TossProblem
from tosscatch.planning.toss.friction_screen import normals_fixed, screened_min_friction
from tosscatch.planning.toss.plan import _friction_order

RADIUS, THICKNESS, GAMMA = 0.15, 0.01, 0.005  # [m], [m], [m]


def _grasp(count: int, tilt: float = 0.0) -> Grasp:
    g_oc = contact_frames_under_disc(RADIUS, THICKNESS, count=count, phase=np.pi / 2)
    c, s = np.cos(tilt), np.sin(tilt)
    g_oc[0, :3, :3] = g_oc[0, :3, :3] @ np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return make_grasp(g_oc, np.eye(4), dough_radius=RADIUS)


def _brute(grasp: Grasp, F: np.ndarray, f_min: float) -> float:
    return max(min_friction(grasp, w, GAMMA, f_min).mu for w in F)


def test_normals_are_fixed_by_three_parallel_fingers_only() -> None:
    # three normal forces against the three equations of F_z, M_x, M_y: fixed; a fourth
    # finger adds an internal pattern (+ - + -) of normal forces; a tilted normal lets the
    # internal tangential forces push on it
    assert normals_fixed(_grasp(3))
    assert not normals_fixed(_grasp(4))
    assert not normals_fixed(_grasp(3, tilt=0.3))


def test_the_compiled_screen_is_the_largest_per_sample_requirement(
    problem: TossProblem, plan: TossPlan
) -> None:
    F = plan.toss.F_o[::4]
    assert normals_fixed(problem.grasp)
    f_min = problem.min_normal_force
    order = _friction_order(problem, F)
    req = screened_min_friction(problem.grasp, F, GAMMA, f_min, order)
    brute = _brute(problem.grasp, F, f_min)
    assert req.status == "ok"
    assert req.mu == pytest.approx(brute, rel=1e-8)
    assert min_friction(problem.grasp, F[req.index], GAMMA, f_min).mu == pytest.approx(
        brute, rel=1e-8
    )  # the index names the worst sample of the trajectory, not of the visiting order
    head = min_friction_along(problem.grasp, F[order[:3]], GAMMA, f_min)
    again = screened_min_friction(problem.grasp, F, GAMMA, f_min, order, resume=head)
    assert (again.mu, again.index) == (req.mu, req.index)  # resumed: the same scan


def test_the_certified_screen_is_the_largest_per_sample_requirement() -> None:
    grasp = _grasp(4)
    rng = np.random.default_rng(7)
    weight = 0.4 * 9.81
    F = np.column_stack(
        (
            rng.normal(0.0, 0.6, 24), rng.normal(0.0, 0.6, 24),
            weight + rng.normal(0.0, 0.5, 24), rng.normal(0.0, 0.02, (24, 2)),
            rng.normal(0.0, 0.03, 24),
        )
    )  # fmt: skip
    demand = np.hypot(F[:, 0], F[:, 1]) / F[:, 2]
    req = screened_min_friction(grasp, F, GAMMA, 0.0, np.argsort(-demand))
    brute = _brute(grasp, F, 0.0)
    assert req.status == "ok"
    assert req.mu == pytest.approx(brute, rel=1e-5)  # the conic bisection's tolerance
