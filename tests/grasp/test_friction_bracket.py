"""The bracketed bisection of the friction requirement against plain bisection by Clarabel.

The bracket (one descent step gives forces whose ratio bounds mu* from above; a probe's dual
ray proves a floor below which P is infeasible) only decides which bisection steps need a
conic solve. The reference is the same bisection with the bracket switched off: every step
below the certificates' ratio solved by Clarabel, as before the bracket existed. The two must
report the same status and mu* within the bracket ``RTOL``, on random wrenches and grasps
(parallel and tilted normals, with and without a minimum normal force), on wrenches near
the tipping limit (mu* large or infinite), and on trajectories whose samples all need
nearly the same mu (every sample then checked at the running maximum, near its boundary).
The floors are checked against an independent linear program (inscribed friction polygons,
``scipy.optimize.linprog``), the descent's forces against the cones recomputed here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from grasp_support import RADIUS
from test_friction import GAMMA, _grasp, _polygon_mu, _random_wrench, assert_meets_cones

from tosscatch.grasp import friction, min_friction, min_friction_along
from tosscatch.grasp.friction import RTOL

BISECTION = "bisection"  # the bracket belongs to the conic bisection (also at fixed normals)
CASES = [(3, 0.0, 0.0), (3, 0.0, 0.5), (4, 0.2, 0.5), (5, 0.1, 0.0)]  # count, tilt, f_min [N]


def _plain(monkeypatch: pytest.MonkeyPatch) -> None:
    """Switch the bracket off: the bisection solves every step below its certificates."""
    monkeypatch.setattr(
        friction, "_bracket", lambda problem, F_o, lo, certified: (*certified, -math.inf, 0.0)
    )


def _tipping(rng: np.random.Generator) -> np.ndarray:
    """A wrench whose tilting moment is near the fingers' limit (some finger near f_min)."""
    F = _spun(rng)
    direction = rng.normal(size=2)
    F[3:5] = direction / np.linalg.norm(direction) * F[2] * RADIUS * rng.uniform(0.1, 1.0)
    return F


def _pulling(rng: np.random.Generator) -> np.ndarray:
    """A wrench with a net pull off the hand: no pushing fingers realise it."""
    F = _spun(rng)
    F[2] = -rng.uniform(0.1, 5.0)
    return F


def _spun(rng: np.random.Generator) -> np.ndarray:
    return _random_wrench(rng, None)


def _wrenches(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    kinds = (_spun, _spun, _tipping, _spun, _tipping, _pulling)
    return [kinds[j % len(kinds)](rng) for j in range(n)]


def _agree(ours, reference) -> None:
    assert ours.status == reference.status
    if reference.status == "ok":
        assert abs(ours.mu - reference.mu) <= RTOL * reference.mu


@pytest.mark.parametrize(("count", "tilt", "min_normal"), CASES)
def test_bracketed_requirement_agrees_with_plain_bisection(count, tilt, min_normal, monkeypatch):
    grasp = _grasp(count, tilt, seed=count)
    wrenches = _wrenches(np.random.default_rng(100 + count), 60)
    ours = [min_friction(grasp, F, GAMMA, min_normal, method=BISECTION) for F in wrenches]
    _plain(monkeypatch)
    reference = [min_friction(grasp, F, GAMMA, min_normal, method=BISECTION) for F in wrenches]
    for mine, theirs in zip(ours, reference, strict=True):
        _agree(mine, theirs)
    if tilt == 0.0:  # both kinds exercised (tilted fingers hold a pull by friction up to 100)
        assert {r.status for r in reference} == {"ok", "infeasible"}
    # fewer solves; with parallel normals (one descent step is exact) less than half
    assert sum(r.solves for r in ours) < (0.5 if tilt == 0.0 else 1.0) * sum(
        r.solves for r in reference
    )


@pytest.mark.parametrize(("count", "tilt", "min_normal"), CASES)
def test_trajectories_near_their_boundary_agree(count, tilt, min_normal, monkeypatch):
    # every sample a tiny perturbation of one wrench: each is checked at a running maximum
    # within 1e-7..1e-3 of its own requirement, where the answers are the hardest
    grasp = _grasp(count, tilt, seed=count)
    rng = np.random.default_rng(200 + count)
    trajectories = []
    for _ in range(3):
        F = _spun(rng)
        scales = 10.0 ** rng.uniform(-7, -3, size=(12, 1))
        trajectories.append(F * (1.0 + scales * rng.normal(size=(12, 6))))
    ours = [min_friction_along(grasp, W, GAMMA, min_normal, method=BISECTION) for W in trajectories]
    _plain(monkeypatch)
    reference = [
        min_friction_along(grasp, W, GAMMA, min_normal, method=BISECTION) for W in trajectories
    ]
    for mine, theirs, W in zip(ours, reference, trajectories, strict=True):
        _agree(mine, theirs)
        if theirs.status == "ok":  # the reported sample needs the reported mu
            alone = min_friction(grasp, W[mine.index], GAMMA, min_normal, method=BISECTION).mu
            assert alone == pytest.approx(theirs.mu, rel=2 * RTOL)


@pytest.mark.parametrize(("count", "tilt", "min_normal"), CASES)
def test_a_probes_floor_is_below_the_inscribed_polygons_requirement(count, tilt, min_normal):
    # Farkas: below the floor no forces exist, so none exist for the inscribed polygon (a
    # subset of each friction disc) either; the LP needs at least the floor, up to its
    # own feasibility tolerance
    grasp = _grasp(count, tilt, seed=count)
    rng = np.random.default_rng(300 + count)
    problem = friction._Feasibility(grasp, GAMMA, min_normal)
    floors = 0
    for F in _wrenches(rng, 6):
        mu = min_friction(grasp, F, GAMMA, min_normal).mu
        if not math.isfinite(mu) or mu == 0.0:
            continue
        for probe in (0.9 * mu, mu * (1.0 - 1e-4)):
            if problem.solve(F, probe) is not None or problem.ray is None:
                continue
            floor = problem.floor(F, problem.ray)
            if floor == -math.inf:
                continue
            floors += 1
            inner = _polygon_mu(grasp, F, GAMMA, min_normal, 128, inscribed=True)
            assert floor <= inner * (1.0 + 1e-6)
            assert floor >= probe * (1.0 - 1e-6)  # the ray proves at least where it was found
    assert floors >= 3


@pytest.mark.parametrize(("count", "tilt", "min_normal"), CASES)
def test_descent_forces_meet_the_cones_at_their_ratio(count, tilt, min_normal):
    # recomputed here with NumPy: D^T Lambda = F_o, f_z >= f_min, |f_t| <= ratio f_z,
    # |m_z| <= gamma f_z; the ratio bounds mu* from above (at least the circumscribed
    # polygon's mu, a lower bound of mu*); with parallel normals, fixed by the wrench, one
    # step reaches mu* itself
    grasp = _grasp(count, tilt, seed=count)
    rng = np.random.default_rng(400 + count)
    problem = friction._Feasibility(grasp, GAMMA, min_normal)
    for F in [_spun(rng) for _ in range(5)]:
        start, lam0 = problem.certificate(F, 1.0)
        if not math.isfinite(start):
            continue
        ratio, lam = problem.descend(F, start, lam0)
        assert ratio <= start
        assert_meets_cones(grasp, F, lam, ratio, GAMMA, min_normal, 1e-7)
        outer = _polygon_mu(grasp, F, GAMMA, min_normal, 64, inscribed=False)
        assert ratio >= outer * (1.0 - 1e-6)
        if tilt == 0.0:
            assert ratio <= min_friction(grasp, F, GAMMA, min_normal).mu * (1.0 + 1e-5)
