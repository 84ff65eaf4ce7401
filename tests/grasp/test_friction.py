"""The exact friction requirement against polyhedral cones solved by a linear program.

With the friction disc of each finger replaced by a regular N-gon, feasibility is a linear
program (``scipy.optimize.linprog``, no conic solver): the inscribed polygon needs at least
the exact mu, the circumscribed one at most, and the two brackets close as ``1/cos(pi/N)``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pinocchio as pin
import pytest
from grasp_support import RADIUS, THICKNESS, grasp_offset
from scipy.optimize import linprog

from tosscatch.errors import GraspError
from tosscatch.grasp import (
    contact_frames_under_disc,
    distribute_wrench,
    friction,
    make_grasp,
    min_friction,
    min_friction_along,
)
from tosscatch.grasp.friction import RTOL

GAMMA = 0.005  # [m]


def _grasp(count: int = 3, tilt: float = 0.0, seed: int = 0):
    g_oc = contact_frames_under_disc(RADIUS, THICKNESS, count=count, phase=np.pi / 2)
    rng = np.random.default_rng(seed)
    for g in g_oc:  # tilted contact normals: the general (non-parallel) case
        g[:3, :3] = np.asarray(pin.exp3(rng.normal(size=3) * tilt))
    return make_grasp(g_oc, grasp_offset(), dough_radius=RADIUS)


def _polygon_mu(grasp, F_o, gamma, min_normal, sides, inscribed) -> float:
    """Least mu with N-gon friction discs, by bisection on LP feasibility."""
    k = grasp.k
    Dt = grasp.D.T
    angles = 2 * np.pi * np.arange(sides) / sides
    c = math.cos(math.pi / sides) if inscribed else 1.0

    def feasible(mu: float) -> bool:
        rows, rhs = [], []
        for i in range(k):
            for a in angles:  # cos a f_x + sin a f_y - c mu f_z <= 0
                r = np.zeros(4 * k)
                r[4 * i : 4 * i + 3] = [math.cos(a), math.sin(a), -c * mu]
                rows.append(r)
                rhs.append(0.0)
            for sign in (1.0, -1.0):  # +-m_z - gamma f_z <= 0
                r = np.zeros(4 * k)
                r[4 * i + 2], r[4 * i + 3] = -gamma, sign
                rows.append(r)
                rhs.append(0.0)
        bounds = [(None, None), (None, None), (min_normal, None), (None, None)] * k
        res = linprog(np.zeros(4 * k), A_ub=np.array(rows), b_ub=rhs, A_eq=Dt, b_eq=F_o,
                      bounds=bounds, method="highs")  # fmt: skip
        return res.status == 0

    if not feasible(100.0):
        return math.inf
    lo, hi = 0.0, 100.0
    if feasible(0.0):
        return 0.0
    while hi - lo > 1e-7 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi


def assert_meets_cones(grasp, F, lam, mu, gamma, min_normal, rtol_equality) -> None:
    """Forces ``lam`` (k, 4) meet P(mu), recomputed here with NumPy: ``D^T Lambda = F``
    within ``rtol_equality`` of ``max(1, |F|)``, and every cone exactly."""
    scale = max(1.0, float(np.abs(F).max()))
    np.testing.assert_allclose(grasp.D.T @ lam.ravel(), F, atol=rtol_equality * scale)
    fz = lam[:, 2]
    assert np.all(fz >= min_normal)
    assert np.all(np.hypot(lam[:, 0], lam[:, 1]) <= mu * fz)
    assert np.all(np.abs(lam[:, 3]) <= gamma * fz)


def _random_wrench(rng, grasp) -> np.ndarray:
    # a dough pushed up and spun: mostly along the normal, a yaw moment, some of the rest
    F = rng.normal(size=6) * [1.0, 1.0, 0.0, 0.05, 0.05, 0.0]
    F[2] = rng.uniform(2.0, 40.0)
    F[5] = rng.uniform(-1.0, 1.0) * 0.3 * F[2] * RADIUS
    return F


@pytest.mark.parametrize(("count", "tilt"), [(3, 0.0), (4, 0.2), (5, 0.1)])
def test_exact_mu_lies_between_the_polygon_brackets(count, tilt):
    grasp = _grasp(count, tilt, seed=count)
    rng = np.random.default_rng(10 + count)
    for _ in range(6):
        F = _random_wrench(rng, grasp)
        exact = min_friction(grasp, F, GAMMA)
        inner = _polygon_mu(grasp, F, GAMMA, 0.0, 64, inscribed=True)
        outer = _polygon_mu(grasp, F, GAMMA, 0.0, 64, inscribed=False)
        if math.isinf(inner):
            assert math.isinf(outer) == math.isinf(exact.mu)
            continue
        assert exact.status == "ok"
        assert outer * (1 - 1e-5) <= exact.mu <= inner * (1 + 1e-5)
        assert inner / outer <= 1 / math.cos(math.pi / 64) + 1e-6  # the bracket closes
        # the reported forces realise the wrench within the cones at the reported mu
        lam = exact.lam
        assert np.allclose(grasp.D.T @ lam.ravel(), F, atol=1e-6)
        assert np.all(np.hypot(lam[:, 0], lam[:, 1]) <= exact.mu * lam[:, 2] + 1e-6)
        assert np.all(np.abs(lam[:, 3]) <= GAMMA * lam[:, 2] + 1e-6)


def test_polygons_converge_to_the_exact_mu_from_above():
    grasp = _grasp(3)
    F = _random_wrench(np.random.default_rng(3), grasp)
    exact = min_friction(grasp, F, GAMMA).mu
    gaps = [_polygon_mu(grasp, F, GAMMA, 0.0, n, True) - exact for n in (8, 16, 32, 64)]
    assert all(g >= -RTOL * exact for g in gaps)
    assert all(b < a for a, b in itertools.pairwise(gaps))
    assert gaps[-1] <= 2e-3 * exact


def test_a_minimum_normal_force_raises_the_requirement():
    grasp = _grasp(3)
    F = _random_wrench(np.random.default_rng(4), grasp)
    free = min_friction(grasp, F, GAMMA, 0.0).mu
    preloaded = min_friction(grasp, F, GAMMA, 0.5 * F[2] / 3).mu
    assert preloaded >= free * (1 - 1e-6)
    assert preloaded == pytest.approx(_polygon_mu(grasp, F, GAMMA, 0.5 * F[2] / 3, 64, True),
                                      rel=2e-3)  # fmt: skip


def test_a_pulling_wrench_needs_infinite_friction():
    grasp = _grasp(3)
    F = np.array([0.0, 0.0, -5.0, 0.0, 0.0, 0.0])  # pull the dough off the hand
    result = min_friction(grasp, F, GAMMA)
    assert result.status == "infeasible" and math.isinf(result.mu)
    assert math.isinf(_polygon_mu(grasp, F, GAMMA, 0.0, 16, inscribed=False))


def test_trajectory_requirement_is_the_worst_sample_and_below_one_distribution():
    grasp = _grasp(3)
    rng = np.random.default_rng(5)
    W = np.array([_random_wrench(rng, grasp) for _ in range(12)])
    along = min_friction_along(grasp, W, GAMMA)
    singles = [min_friction(grasp, F, GAMMA).mu for F in W]
    assert along.mu == pytest.approx(max(singles), rel=2 * RTOL)
    assert along.index == int(np.argmax(singles))
    for F, mu in zip(W, singles, strict=True):  # one distribution's ratio is an upper bound
        forces = distribute_wrench(grasp, F, 0.8, GAMMA)
        if np.all(forces.normal > 0):
            assert mu <= float(np.max(forces.tangential_ratio)) * (1 + 1e-6)


def test_bad_input_names_the_field():
    grasp = _grasp(3)
    with pytest.raises(GraspError, match="wrenches"):
        min_friction_along(grasp, np.zeros((3, 5)), GAMMA)
    with pytest.raises(GraspError, match="gamma"):
        min_friction(grasp, np.zeros(6), -1.0)


@pytest.mark.parametrize(("count", "tilt", "min_normal"), [(3, 0.0, 0.0), (4, 0.2, 0.5)])
def test_certified_bisection_steps_change_no_answer(count, tilt, min_normal, monkeypatch):
    # The bisection takes the distributed forces (and then each solved step's forces) for
    # its steps at or above their ratio mu_c instead of a conic solve, and a sample checked
    # at the running mu first tries the last feasible forces shifted to its wrench; without
    # these certificates every step is solved. The answers, hence mu* and the worst sample,
    # must be the same to the last bit, with fewer solves (the conic bisection's
    # certificates: method="bisection", also where the wrench fixes the normals).
    grasp = _grasp(count, tilt, seed=count)
    rng = np.random.default_rng(count)
    W = np.array([_random_wrench(rng, grasp) for _ in range(8)])
    with_certificate = min_friction_along(grasp, W, GAMMA, min_normal, method="bisection")
    no_certificate = (math.inf, np.full((grasp.k, 4), np.nan))
    monkeypatch.setattr(friction._Feasibility, "certificate", lambda *_: no_certificate)
    monkeypatch.setattr(friction._Feasibility, "cone_ratio", lambda *_: math.inf)
    monkeypatch.setattr(
        friction._Feasibility, "shifted_ratio", lambda *_: (math.inf, no_certificate[1])
    )
    solved = min_friction_along(grasp, W, GAMMA, min_normal, method="bisection")
    assert with_certificate.status == solved.status == "ok"
    assert with_certificate.mu == solved.mu
    assert with_certificate.index == solved.index
    assert with_certificate.solves < solved.solves


def test_certificate_forces_meet_the_cones_at_their_ratio():
    # checked here with NumPy on the forces themselves: D^T Lambda = F_o, f_z >= f_min,
    # |f_t| <= mu_c f_z, |m_z| <= gamma f_z; and mu_c is at least the exact requirement
    # (at least the circumscribed polygon's mu, a lower bound of it)
    grasp = _grasp(4, 0.2, seed=4)
    rng = np.random.default_rng(9)
    problem = friction._Feasibility(grasp, GAMMA, 0.5)
    for _ in range(6):
        F = _random_wrench(rng, grasp)
        mu_c, lam = problem.certificate(F, 0.8)
        assert math.isfinite(mu_c)
        assert_meets_cones(grasp, F, lam, mu_c, GAMMA, 0.5, 1e-9)
        assert mu_c >= _polygon_mu(grasp, F, GAMMA, 0.5, 16, inscribed=False) * (1 - 1e-6)


def test_shifted_forces_realise_the_new_wrench():
    # the least-norm shift of feasible forces to another wrench: D^T Lambda' = F_o' (checked
    # with NumPy), and the least change of the forces that does it (any other realising
    # shift, e.g. along the null space of D^T, is longer)
    grasp = _grasp(4, 0.2, seed=4)
    rng = np.random.default_rng(3)
    problem = friction._Feasibility(grasp, GAMMA, 0.0)
    F0 = _random_wrench(rng, grasp)
    basis = min_friction(grasp, F0, GAMMA).lam
    null = np.linalg.svd(grasp.D.T)[2][6:]  # rows spanning the null space of D^T
    for _ in range(5):
        F1 = F0 + 0.05 * rng.normal(size=6) * np.abs(F0).max()
        _, shifted = problem.shifted_ratio(basis, F1)
        np.testing.assert_allclose(grasp.D.T @ shifted.ravel(), F1, atol=1e-9 * abs(F1).max())
        step = np.linalg.norm(shifted - basis)
        other = shifted.ravel() + null.T @ rng.normal(size=len(null))
        assert step < np.linalg.norm(other - basis.ravel())
