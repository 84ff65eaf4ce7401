"""The compiled optimum at fixed normal forces against Clarabel's bisection and Farkas.

Where the wrench fixes the normal forces (three fingers under the dough), the requirement is
one convex problem, solved by the compiled barrier method of
:mod:`tosscatch.grasp._friction_kernels`. Its answers are checked three ways, each
independent of it: against the conic bisection (``method="bisection"``, Clarabel), by
Clarabel's own infeasibility certificate just below the reported mu, and by the reported
forces meeting every constraint of ``P(mu)`` recomputed here with NumPy.

The bisection accepts Clarabel's forces within the tolerance ``FEASIBILITY_TOL`` of the
constraints, so its answer can lie below the exact ``mu*`` by that tolerance's share of the
tangential load (up to 1.4e-5 relative at the default toss's small requirements); the
comparisons and the infeasibility probe allow that share, and the upper-bound check makes
the bisection's forces exact first (the least-norm shift onto the equality).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from grasp_support import RADIUS, THICKNESS, grasp_offset
from test_friction import GAMMA, _random_wrench, assert_meets_cones

from tosscatch.grasp import (
    Grasp,
    contact_frames_under_disc,
    friction,
    make_grasp,
    min_friction,
    min_friction_along,
)
from tosscatch.grasp.contacts import object_contact_map
from tosscatch.grasp.friction import FEASIBILITY_TOL, RTOL

GAP = 1e-9  # [-] the compiled optimum's certified relative gap


def _parallel_grasp(seed: int):
    """Three fingers under the disc at random places and random yaws (parallel normals)."""
    rng = np.random.default_rng(seed)
    g_oc = contact_frames_under_disc(
        RADIUS, THICKNESS, radius_fraction=rng.uniform(0.5, 0.9), phase=rng.uniform(0, 6.3)
    )
    for g in g_oc:
        g[:2, 3] += rng.normal(size=2) * 0.01  # [m] off the even spacing
        g[:3, :3] = np.asarray(pin.exp3(np.array([0.0, 0.0, rng.uniform(-np.pi, np.pi)])))
    return make_grasp(g_oc, grasp_offset(), dough_radius=RADIUS)


@pytest.fixture(scope="module")
def default_toss():
    """The default pizza run's planned toss: its grasp, every 25th executed wrench, gamma
    and f_min."""
    from tosscatch.robots import rodyman_right_arm
    from tosscatch.scenarios.pizza import PizzaConfig
    from tosscatch.scenarios.pizza.config import make_dough
    from tosscatch.scenarios.pizza.planned_toss import planned_toss_phase
    from tosscatch.scenarios.pizza.toss import make_toss_grasp

    cfg = PizzaConfig()
    dough = make_dough(cfg.dough)
    _, done = planned_toss_phase(cfg.toss_setup(), rodyman_right_arm(), dough)
    assert done is not None
    grasp = make_toss_grasp(cfg, dough)
    F = done.executed.F_o
    return grasp, F[::25], cfg.fingers.torsional_friction, cfg.fingers.min_normal_force


def _tolerance_share(grasp, F, lam) -> float:
    """The tolerance's share of the tangential load [-] (mu units): how far below mu* forces
    accepted within FEASIBILITY_TOL may certify."""
    scale = FEASIBILITY_TOL * max(1.0, float(np.abs(F).max()))
    return 3.0 * scale / float(lam[:, 2].min())


def _exact_ratio(grasp, F, lam, gamma, f_min) -> float:
    """The ratio of forces ``lam`` shifted onto ``D^T Lambda = F`` exactly (least-norm), an
    upper bound of mu* when the shifted forces meet the other constraints; inf if not."""
    Dt = grasp.D.T
    shifted = (lam.ravel() + np.linalg.pinv(Dt) @ (F - Dt @ lam.ravel())).reshape(-1, 4)
    fz = shifted[:, 2]
    if not (np.all(fz >= f_min) and np.all(np.abs(shifted[:, 3]) <= gamma * fz)):
        return math.inf
    return float(np.max(np.hypot(shifted[:, 0], shifted[:, 1]) / fz))


def _check_against_clarabel(grasp, F, gamma, f_min) -> str:
    """Every check of the module docstring on one wrench; the kind of case it was."""
    ours = min_friction(grasp, F, gamma, f_min)
    reference = min_friction(grasp, F, gamma, f_min, method="bisection")
    assert ours.status == reference.status
    if reference.status != "ok":
        return "infeasible"
    mu, mu_b = ours.mu, reference.mu
    share = _tolerance_share(grasp, F, reference.lam)
    assert abs(mu - mu_b) <= RTOL * mu + share
    upper = _exact_ratio(grasp, F, reference.lam, gamma, f_min)
    if math.isfinite(upper):  # the bisection's forces, made exact, bound mu* from above
        assert mu <= upper * (1.0 + GAP) + 1e-12
    # the returned forces meet P(mu), recomputed here (no tolerance on the cones)
    assert_meets_cones(grasp, F, ours.lam, mu, gamma, f_min, 1e-9)
    # Clarabel finds no forces for P just below mu (by 1e-6, and by the tolerance's share
    # within which it accepts forces): the bisection's own test of infeasibility. (Its dual
    # ray, a Farkas certificate, is not reliably returned this close to mu*.)
    probe = mu * (1.0 - 1e-6) - share
    if probe <= 0.0:
        return "zero"
    assert friction._Feasibility(grasp, gamma, f_min).solve(F, probe) is None
    return "ok"


def test_the_default_toss_agrees_with_the_bisection_and_is_proven_optimal(default_toss):
    grasp, W, gamma, f_min = default_toss
    assert friction._structure(grasp).normals_fixed
    kinds = [_check_against_clarabel(grasp, F, gamma, f_min) for F in W]
    assert kinds.count("ok") >= 40  # most of the toss needs friction


@pytest.mark.parametrize("seed", range(6))
def test_random_fixed_normal_grasps_agree_with_the_bisection(seed):
    grasp = _parallel_grasp(seed)
    assert friction._structure(grasp).normals_fixed
    rng = np.random.default_rng(50 + seed)
    f_min = (0.0, 0.5)[seed % 2]  # [N]
    kinds = []
    for _ in range(10):
        F = _random_wrench(rng, grasp)
        F[3:5] += rng.normal(size=2) * F[2] * RADIUS * 0.05  # tilting moments, some tipping
        kinds.append(_check_against_clarabel(grasp, F, GAMMA, f_min))
    assert kinds.count("ok") >= 5, kinds


def test_the_scan_is_the_worst_sample_of_the_bisections_scan(default_toss):
    grasp, W, gamma, f_min = default_toss
    ours = min_friction_along(grasp, W, gamma, f_min)
    reference = min_friction_along(grasp, W, gamma, f_min, method="bisection")
    singles = [min_friction(grasp, F, gamma, f_min).mu for F in W]
    assert ours.status == reference.status == "ok"
    # the same optimum, sample by sample or in one scan (each within its certified gap)
    assert ours.mu == pytest.approx(max(singles), rel=2 * GAP)
    assert ours.index == int(np.argmax(singles))
    assert abs(ours.mu - reference.mu) <= RTOL * reference.mu + _tolerance_share(
        grasp, W[reference.index], reference.lam
    )


def test_a_normal_force_below_the_minimum_needs_infinite_friction():
    grasp = _parallel_grasp(1)
    F = _random_wrench(np.random.default_rng(7), grasp)
    lam = np.linalg.pinv(grasp.D.T) @ F  # the normal forces every solution shares
    f_min = 1.01 * float(lam[2::4].min())  # [N] just above the smallest of them
    for method in ("auto", "bisection"):
        result = min_friction(grasp, F, GAMMA, f_min, method=method)
        assert result.status == "infeasible" and math.isinf(result.mu)
    assert min_friction(grasp, F, GAMMA, 0.99 * f_min / 1.01).status == "ok"


def test_one_finger_twisted_beyond_gamma_needs_infinite_friction():
    # one soft finger: its forces are the wrench's, so a torsion beyond gamma f_z is fatal
    # (a grasp that does not fix the dough: built directly, as make_grasp refuses it)
    g_oc = contact_frames_under_disc(RADIUS, THICKNESS, count=1, radius_fraction=1e-6)
    grasp = Grasp(g_oc, grasp_offset(), object_contact_map(g_oc), (0, 1, 2, 3))
    lam = np.array([0.3, -0.2, 4.0, 0.0])  # [N, N, N, N m]
    for torsion, status in ((0.5 * GAMMA * 4.0, "ok"), (1.5 * GAMMA * 4.0, "infeasible")):
        lam[3] = torsion
        F = grasp.D.T @ lam
        ours = min_friction(grasp, F, GAMMA)
        reference = min_friction(grasp, F, GAMMA, method="bisection")
        assert ours.status == reference.status == status
        if status == "ok":
            assert ours.mu == pytest.approx(np.hypot(0.3, 0.2) / 4.0, rel=RTOL)
        else:
            assert math.isinf(ours.mu)


def test_an_unknown_method_names_the_field():
    from tosscatch.errors import GraspError

    with pytest.raises(GraspError, match="method"):
        min_friction(_parallel_grasp(0), np.zeros(6), GAMMA, method="newton")  # type: ignore[arg-type]


def test_samples_the_compiled_method_leaves_undecided_get_the_bisections_answer():
    # gamma = 0 (no torsion: no strictly feasible point for the barrier) leaves every
    # sample to the conic bisection, through the compiled scan's hand-over and resumption;
    # the answers must be the bisection's own, and an infeasible sample reported alike
    grasp = _parallel_grasp(4)
    rng = np.random.default_rng(11)
    W = np.array([_random_wrench(rng, grasp) for _ in range(6)])
    ours = min_friction_along(grasp, W, 0.0, 0.2)
    reference = min_friction_along(grasp, W, 0.0, 0.2, method="bisection")
    assert ours.status == reference.status == "ok"
    assert (ours.mu, ours.index) == (reference.mu, reference.index)
    np.testing.assert_array_equal(ours.lam, reference.lam)
    pulled = W.copy()
    pulled[3, 2] = -5.0  # [N] a pull off the hand at sample 3
    for gamma in (0.0, GAMMA):
        ours = min_friction_along(grasp, pulled, gamma, 0.2)
        reference = min_friction_along(grasp, pulled, gamma, 0.2, method="bisection")
        assert ours.status == reference.status == "infeasible"
        assert ours.index == reference.index == 3
