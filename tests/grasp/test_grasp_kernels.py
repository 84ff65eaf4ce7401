"""The compiled DAE algebra (grasp._kernels) against independent NumPy references.

``system_terms`` against the Pfaffian rows of :func:`~tosscatch.grasp.constraint_matrix` and
:func:`~tosscatch.grasp.constraint_bias` (all 4k rows, the independent ones picked), the
dough model's ``mass_matrix`` / ``bias_wrench`` and the arm's ``C qdot + N``; ``kkt_solve``
against ``numpy.linalg.solve`` of the KKT matrix of Satici eq. (11) built here.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from grasp_support import make_system, random_arm_state, random_pose

from tosscatch.grasp import _kernels, constraint_bias, constraint_matrix


@pytest.mark.parametrize(("seed", "variable"), [(0, False), (1, False), (2, True), (3, True)])
def test_system_terms_equal_the_numpy_formulas(seed: int, variable: bool) -> None:
    system = make_system(variable_shape=variable)
    rng = np.random.default_rng(seed)
    q, qdot = random_arm_state(rng, speed=2.0)
    arm = system.robot.dynamics_terms(q, qdot)
    g_so = random_pose(rng)  # off the grasp on purpose: Ad_{g_ot} is a general transform
    V_so = rng.normal(size=6)
    t = 0.02
    dough = system.dough
    M_o = dough.mass_matrix(t)
    M, Phi, A, chi, phi_o = _kernels.system_terms(
        system.grasp.D[list(system.grasp.rows)], M_o, dough.inertia_rate(t),
        dough.mass * 9.81, arm.M, arm.C, arm.N, arm.J_body, arm.Jdot_body, arm.g_st, g_so,
        V_so, qdot,
    )  # fmt: skip
    rows = list(system.grasp.rows)
    A_ref = constraint_matrix(system.grasp, g_so, arm.g_st, arm.J_body)[rows]
    chi_ref = constraint_bias(
        system.grasp, g_so, V_so, arm.g_st, arm.J_body @ qdot, arm.Jdot_body @ qdot
    )[rows]
    phi_ref = dough.bias_wrench(g_so[:3, :3], V_so, t, 9.81)
    np.testing.assert_allclose(A, A_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(chi, chi_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(phi_o, phi_ref, rtol=1e-12, atol=1e-12)
    M_ref = np.zeros((13, 13))
    M_ref[:6, :6], M_ref[6:, 6:] = M_o, arm.M
    np.testing.assert_array_equal(M, M_ref)
    np.testing.assert_allclose(Phi, np.concatenate((phi_ref, arm.C @ qdot + arm.N)), atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_kkt_solve_equals_numpy_solve_of_eq11(seed: int) -> None:
    system = make_system()
    rng = np.random.default_rng(10 + seed)
    state = system.initial_state(*random_arm_state(rng, speed=2.0))
    terms = system.terms(state)
    tau = 10.0 * rng.normal(size=7)
    K = np.zeros((19, 19))
    K[:13, :13] = terms.M
    K[:13, 13:] = -terms.A.T
    K[13:, :13] = -terms.A
    rhs = np.concatenate((np.concatenate((np.zeros(6), tau)) - terms.Phi, terms.chi))
    ref = np.linalg.solve(K, rhs)
    got, regular = _kernels.kkt_solve(terms.M, terms.A, terms.Phi, terms.chi, tau)
    assert regular
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-10 * np.max(np.abs(ref)))


def test_kkt_solve_reports_a_singular_system() -> None:
    """Dependent constraint rows make the KKT matrix singular: reported, and solve raises."""
    system = make_system()
    state = system.initial_state(*random_arm_state(np.random.default_rng(3)))
    terms = system.terms(state)
    A = terms.A.copy()
    A[1] = A[0]
    got, regular = _kernels.kkt_solve(terms.M, A, terms.Phi, terms.chi, np.zeros(7))
    assert not regular and np.all(np.isnan(got))
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(np.block([[terms.M, -A.T], [-A, np.zeros((6, 6))]]), np.ones(19))
    with pytest.raises(np.linalg.LinAlgError):
        system.solve(dataclasses.replace(terms, A=A), np.zeros(7))


@pytest.mark.parametrize("seed", range(3))
def test_one_factorisation_solves_eq11_under_two_torques(seed: int) -> None:
    """``kkt_factor`` once, ``kkt_solve_factored`` for two torques: each against
    ``numpy.linalg.solve`` of the KKT matrix built here, and to the bit ``kkt_solve``."""
    system = make_system()
    rng = np.random.default_rng(20 + seed)
    state = system.initial_state(*random_arm_state(rng, speed=2.0))
    terms = system.terms(state)
    K_ref = np.block([[terms.M, -terms.A.T], [-terms.A, np.zeros((6, 6))]])
    K, piv, x = np.empty((19, 19)), np.empty(19, dtype=np.int64), np.empty((19, 1))
    assert _kernels.kkt_factor(terms.M, terms.A, K, piv)
    for tau in 10.0 * rng.normal(size=(2, 7)):
        rhs = np.concatenate((np.concatenate((np.zeros(6), tau)) - terms.Phi, terms.chi))
        ref = np.linalg.solve(K_ref, rhs)
        _kernels.kkt_solve_factored(K, piv, terms.Phi, terms.chi, tau, x)
        np.testing.assert_allclose(x[:, 0], ref, rtol=1e-10, atol=1e-10 * np.max(np.abs(ref)))
        one, regular = _kernels.kkt_solve(terms.M, terms.A, terms.Phi, terms.chi, tau)
        assert regular
        np.testing.assert_array_equal(x[:, 0], one)


def test_the_factorisation_reports_a_singular_system() -> None:
    system = make_system()
    terms = system.terms(system.initial_state(*random_arm_state(np.random.default_rng(4))))
    A = terms.A.copy()
    A[2] = A[5]
    assert not _kernels.kkt_factor(terms.M, A, np.empty((19, 19)), np.empty(19, dtype=np.int64))


@pytest.mark.parametrize("seed", range(3))
def test_system_terms_from_the_chains_bias_equal_those_from_pinocchios_c_and_n(seed: int) -> None:
    """``system_terms_bias`` on the compiled chain's RNEA bias and slot (``arm_slots``,
    ``arm_at``) against ``system_terms`` on Pinocchio's ``C`` and ``N``."""
    case = _off_grasp_case(seed, variable=seed == 2)
    system, q, qdot, g_so, V_so, D_sel, M_o, I_dot, mg, _, ref = case
    work = _kernels.arm_slots(7, 2)
    _kernels.arm_at(*system.robot.chain.arrays(), q, qdot, work, 1)
    g_st, J, Jdot, M_r, bias = (x[1] for x in work[:5])
    got = _kernels.system_terms_bias(
        D_sel, M_o, I_dot, mg, M_r, bias, J, Jdot, g_st, g_so, V_so, qdot
    )
    for ours, theirs in zip(got, ref, strict=True):
        np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-11)


@pytest.mark.parametrize(("seed", "variable"), [(0, False), (1, True), (2, False)])
def test_the_eliminated_constraint_gives_the_kkt_solution(seed: int, variable: bool) -> None:
    """``attached_terms`` / ``attached_rates`` (the arm's ``n`` unknowns, the constraint
    eliminated) against ``numpy.linalg.solve`` of the full KKT matrix of eq. (11) at a state
    off the grasp, under two torques: the same accelerations, and the fingers' wrench
    ``M_o Vdot_so + phi_o`` equal to ``D_sel^T Lambda``."""
    case = _off_grasp_case(10 + seed, variable=variable)
    _, _, qdot, g_so, V_so, D_sel, M_o, I_dot, mg, arm, (M, Phi, A, chi, _) = case
    rng = np.random.default_rng(40 + seed)
    K = np.block([[M, -A.T], [-A, np.zeros((6, 6))]])
    H, r0 = np.empty((7, 7)), np.empty(7)
    AdJ, acc0, phi_o, ok = _kernels.attached_terms(
        M_o, I_dot, mg, arm.M, arm.C @ qdot + arm.N, arm.J_body, arm.Jdot_body, arm.g_st, g_so,
        V_so, qdot, H, r0,
    )  # fmt: skip
    assert ok
    qddot, Vdot = np.empty(7), np.empty(6)
    for tau in 20.0 * rng.normal(size=(2, 7)):
        ref = np.linalg.solve(K, np.concatenate((np.concatenate((np.zeros(6), tau)) - Phi, chi)))
        _kernels.attached_rates(H, r0, AdJ, acc0, tau, qddot, Vdot)
        scale = np.max(np.abs(ref[:13]))
        np.testing.assert_allclose(Vdot, ref[:6], rtol=1e-10, atol=1e-11 * scale)
        np.testing.assert_allclose(qddot, ref[6:13], rtol=1e-10, atol=1e-11 * scale)
        F_ref = D_sel.T @ ref[13:]
        np.testing.assert_allclose(M_o @ Vdot + phi_o, F_ref, atol=1e-10 * np.abs(F_ref).max())


def _off_grasp_case(seed: int, variable: bool) -> tuple[Any, ...]:
    """A random arm state and dough pose off the grasp, the dough's inertias, Pinocchio's arm
    terms and :func:`system_terms` on them: ``(system, q, qdot, g_so, V_so, D_sel, M_o,
    I_dot, mg, arm, (M, Phi, A, chi, phi_o))``."""
    system = make_system(variable_shape=variable)
    rng = np.random.default_rng(30 + seed)
    q, qdot = random_arm_state(rng, speed=2.0)
    g_so, V_so = random_pose(rng), rng.normal(size=6)
    D_sel = np.ascontiguousarray(system.grasp.D[list(system.grasp.rows)])
    M_o, I_dot = system.dough.mass_matrix(0.01), system.dough.inertia_rate(0.01)
    mg = system.dough.mass * 9.81
    arm = system.robot.dynamics_terms(q, qdot)
    terms = _kernels.system_terms(
        D_sel, M_o, I_dot, mg, arm.M, arm.C, arm.N, arm.J_body, arm.Jdot_body, arm.g_st, g_so,
        V_so, qdot,
    )  # fmt: skip
    return system, q, qdot, g_so, V_so, D_sel, M_o, I_dot, mg, arm, terms


def test_a_stage_whose_reduced_mass_matrix_is_indefinite_takes_the_full_kkt_solve() -> None:
    """``stage_rates`` with an arm mass matrix made indefinite (the reduced matrix then fails
    its Cholesky factorisation, as at a diverging state): the rates of the full KKT system,
    against ``numpy.linalg.solve``."""
    _, q, qdot, g_so, V_so, D_sel, M_o, I_dot, mg, arm, _ = _off_grasp_case(7, variable=False)
    M_r = arm.M - 50.0 * np.eye(7)  # indefinite; the 19 x 19 KKT matrix stays regular
    bias = arm.C @ qdot + arm.N
    M, Phi, A, chi, _ = _kernels.system_terms_bias(
        D_sel, M_o, I_dot, mg, M_r, bias, arm.J_body, arm.Jdot_body, arm.g_st, g_so, V_so, qdot
    )
    H, r0 = np.empty((7, 7)), np.empty(7)
    assert not _kernels.attached_terms(
        M_o, I_dot, mg, M_r, bias, arm.J_body, arm.Jdot_body, arm.g_st, g_so, V_so, qdot, H, r0
    )[3]
    tau = np.linspace(-5.0, 5.0, 7)
    y, F = np.concatenate((V_so, q, qdot)), np.empty(20)
    assert _kernels.stage_rates(
        arm.g_st, arm.J_body, arm.Jdot_body, M_r, bias, D_sel, M_o, I_dot, mg, g_so, y, tau, F,
        H, r0,
    )  # fmt: skip
    K = np.block([[M, -A.T], [-A, np.zeros((6, 6))]])
    ref = np.linalg.solve(K, np.concatenate((np.concatenate((np.zeros(6), tau)) - Phi, chi)))
    scale = np.abs(ref[:13]).max()
    np.testing.assert_allclose(F[:6], ref[:6], rtol=1e-10, atol=1e-11 * scale)
    np.testing.assert_array_equal(F[6:13], qdot)
    np.testing.assert_allclose(F[13:], ref[6:13], rtol=1e-10, atol=1e-11 * scale)
