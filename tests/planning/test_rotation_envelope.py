"""The rotational catch plan over its documented envelope (``tosscatch.planning.catch.ENVELOPE``).

Every problem inside the envelope must solve, and each solution is re-checked here from its
dense output (end conditions and ODE residual by the independent compiled check), not by the
solver's own flag. The named cases are the ones that used to fail: a tilted dough under a
fast-spinning tool, a large initial angular acceleration, and the degenerate (zero spin, near
identity) problems where the answer is trivial.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
import os
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from direct_so3 import DirectProblem

from tosscatch.commands.plan import build_problem
from tosscatch.planning import RotationProblem, plan_catch, solve_rotation
from tosscatch.planning.catch import envelope_violation, sample_envelope
from tosscatch.planning.catch._kernels.checks import rotation_check

EXAMPLE = json.loads((Path(__file__).parents[2] / "examples" / "catch_problem.json").read_text())
E3 = np.array([0.0, 0.0, 1.0])


def _example(tilt_deg: float = 0.0, omega_dot=(0.0, 0.0, 0.0), spin: float = 1.0) -> dict:
    d = copy.deepcopy(EXAMPLE)
    d["dough"]["R"] = np.asarray(pin.exp3(np.array([math.radians(tilt_deg), 0.0, 0.0]))).tolist()
    d["tool"]["omega_dot"] = [float(x) for x in omega_dot]
    d["tool"]["omega"] = [spin * x for x in d["tool"]["omega"]]
    d["dough"]["omega"] = [spin * x for x in d["dough"]["omega"]]
    return d


@pytest.mark.parametrize("tilt", [5, 10, 15, 20, 25, 30])
def test_tilted_dough_under_a_fast_spinning_tool(tilt):
    # formerly solver_failed at every tilt (cost ~3e7, normal error 1.16 rad)
    plan = plan_catch(build_problem(_example(tilt)))
    assert plan.status == "ok", plan.status  # verified on the recomputed residuals
    assert plan.residuals["bcf_normal"] <= 1e-9
    assert 8000.0 < plan.cost_rotation < 11000.0  # the untilted example's 8757 plus the tilt


def test_tilt_raises_the_rotational_cost_monotonically():
    costs = [plan_catch(build_problem(_example(t))).cost_rotation for t in (0, 10, 20, 30)]
    assert all(b > a for a, b in itertools.pairwise(costs)), costs


@pytest.mark.parametrize("scale", [0.25, 0.5, 1.0])
def test_large_initial_angular_acceleration(scale):
    plan = plan_catch(build_problem(_example(0.0, np.array([4.0, -6.0, -30.0]) * scale)))
    assert plan.status == "ok"
    if scale == 1.0:
        # an independent direct minimisation on SO(3) (B-spline angular velocity, Magnus
        # integration, SLSQP from several starts) reported the minimum J = 7836.6
        assert plan.cost_rotation == pytest.approx(7836.6, abs=0.05)


@pytest.mark.parametrize("case", ["tilt_25_spin_49", "envelope_sample_3", "envelope_sample_4"])
def test_direct_minimisation_agrees_on_fast_spin(case):
    """An independent direct minimisation (polynomial w(t), Magnus, SLSQP from w = Hermite
    cubic, :mod:`direct_so3`) does not find a lower cost than the plan's, and reaches it to
    within its discretisation error. The envelope samples are the first of their seed with
    t_f <= 0.6 s: beyond it, with large initial accelerations, the direct method's SLSQP does
    not converge from the Hermite start (its polynomial of degree 11 is then too coarse)."""
    if case == "tilt_25_spin_49":
        plan = plan_catch(build_problem(_example(25)))
        tool, n = plan.problem.tool, plan.problem.flight.normal(plan.t_f)
        problem = RotationProblem(tool.R, tool.omega, tool.omega_dot, n, plan.t_f, 0.01, 0.99)
        m = 12
    else:
        rng = np.random.default_rng(int(case[-1]))
        problem = sample_envelope(rng)
        while problem.T > 0.6:
            problem = sample_envelope(rng)
        m = 8
    sol = solve_rotation(problem)
    p = problem
    args = (p.R0, p.omega0, p.omega_dot0, p.n, p.T, p.alpha, p.beta)
    assert sol.status == "ok"
    J, _, success, angle = DirectProblem(*args, m=m, steps=1000).minimise(np.zeros(3 * m))
    assert success and angle <= 1e-9
    assert sol.cost <= J * (1 + 1e-7)  # nothing cheaper exists in the direct method's space
    assert sol.cost * (1 + 1e-3) >= J  # which approximates the optimum from above


def test_degenerate_problems_are_solved():
    # zero spin and zero tilt: every residual is zero and the plan is ok
    plan = plan_catch(build_problem(_example(0.0, spin=0.0)))
    assert plan.status == "ok" and plan.cost_rotation == 0.0
    # zero spin at tiny tilts: formerly failed at every tilt up to 1e-4 rad
    for tilt in (1e-9, 1e-7, 1e-5, 1e-4, 1e-2):
        plan = plan_catch(build_problem(_example(math.degrees(tilt), spin=0.0)))
        assert plan.status == "ok", (tilt, dict(plan.residuals))
    # an accepted rotation 1e-7 off orthonormal is projected onto SO(3) at the boundary
    d = _example()
    d["tool"]["R"] = (np.eye(3) + 1e-7 * np.array([[0, 1, 0], [0, 0, 0], [0, 0, 0.5]])).tolist()
    d["dough"]["R"] = (np.eye(3) + 1e-7 * np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0]])).tolist()
    plan = plan_catch(build_problem(d))
    assert plan.status == "ok"
    R = plan.problem.tool.R
    assert np.max(np.abs(R.T @ R - np.eye(3))) <= 1e-15


def test_near_identity_random_problems():
    # the region of a well-thrown dough: tilt below 0.001 degree, any spin about z
    rng = np.random.default_rng(221)
    for i in range(221):
        tilt = math.radians(rng.uniform(0.0, 1e-3))
        spin = rng.choice([0.0, rng.uniform(0.0, 60.0)])
        R0 = np.asarray(pin.exp3(rng.normal(size=3)))
        n = R0 @ np.asarray(pin.exp3(np.array([tilt, 0.0, 0.0]))) @ E3
        w0 = np.array([*(rng.normal(size=2) * rng.choice([0.0, 1.0])), spin])
        sol = solve_rotation(
            RotationProblem(R0, w0, np.zeros(3), n, rng.uniform(0.2, 0.6), 0.01, 0.99)
        )
        _assert_verified(sol, R0, w0, np.zeros(3), n, i)


def _assert_verified(sol, R0, w0, dw0, n, label) -> None:
    """The solution's own dense output meets the BVP (independent of its Newton flag)."""
    assert sol.status == "ok", (label, sol.status, sol.end_residual)
    T = sol.T
    X = sol.states(np.array([0.0, T]))
    scale_w = max(1.0, float(np.linalg.norm(w0)), float(np.linalg.norm(dw0)) * T)
    assert np.linalg.norm(X[0, 0:3] - w0) <= 1e-9 * scale_w, label
    assert np.linalg.norm(X[1, 0:3]) <= 1e-9 * scale_w, label
    assert np.linalg.norm(X[1, 3:6]) <= 1e-9 * scale_w / T, label
    z = sol.rotation(T)[0][:, 2]
    assert math.atan2(np.linalg.norm(np.cross(z, n)), z @ n) <= 1e-9, label
    ode, quat = rotation_check(
        sol.coefficients, sol.t_steps, sol.h_steps, np.linspace(0, 1, 8), T, sol.alpha, sol.beta
    )
    assert ode <= 1e-7 and quat <= 1e-12, (label, ode, quat)


def _check_envelope(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    for i in range(n):
        p = sample_envelope(rng)
        _assert_verified(solve_rotation(p), p.R0, p.omega0, p.omega_dot0, p.n, i)


def test_random_problems_across_the_envelope():
    """1,000 seeded problems across ENVELOPE: every one solves and verifies."""
    _check_envelope(1000, seed=19)


@pytest.mark.soak
def test_soak_envelope():
    """10^6 problems (TOSSCATCH_SOAK_ENVELOPE overrides): ``pytest -m soak tests/planning``."""
    _check_envelope(int(os.environ.get("TOSSCATCH_SOAK_ENVELOPE", "1000000")), seed=20)


def test_outside_the_envelope_the_status_names_the_quantity():
    # k T ~ 45: single shooting cannot integrate the exp(k t) modes
    R0 = np.eye(3)
    n = np.asarray(pin.exp3(np.array([0.3, 0.0, 0.0]))) @ E3
    sol = solve_rotation(
        RotationProblem(R0, np.array([0.5, 0.2, 3.0]), np.zeros(3), n, 0.8, 3e-4, 1 - 3e-4)
    )
    assert sol.status == "outside_envelope"
    assert "kT = " in sol.envelope_violation and "tilt" not in sol.envelope_violation
    assert (
        envelope_violation(RotationProblem(R0, np.zeros(3), np.zeros(3), R0 @ E3, 0.5, 0.5, 0.5))
        == ""
    )
