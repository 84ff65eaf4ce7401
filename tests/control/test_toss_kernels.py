"""The compiled toss law (control._kernels) against an independent NumPy reference of Satici
eqs. (15)-(16): ``numpy.linalg.solve``, ``inv`` and ``lstsq`` on the same system terms."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "grasp"))
from grasp_support import make_system, random_arm_state

from tosscatch.control import TossController, _kernels
from tosscatch.grasp import SystemTerms


def _reference(terms: SystemTerms, K_d, V_so, V_d, Vdot_d, tau_ref):
    """Satici eqs. (15)-(16) written out with LAPACK calls."""
    F_o = terms.M_o @ (Vdot_d - K_d @ (V_so - V_d)) + terms.phi_o
    A, M = terms.A, terms.M
    Lam = np.linalg.solve(A[:, :6].T, F_o)
    rhs = A @ np.linalg.solve(M, terms.Phi) - A @ np.linalg.solve(M, A.T @ Lam) - terms.chi
    G = A[:, 6:] @ np.linalg.inv(terms.arm.M)
    tau = tau_ref + np.linalg.lstsq(G, rhs - G @ tau_ref, rcond=None)[0]
    return tau, F_o, Lam, G, rhs


def _case(seed: int, variable: bool):
    system = make_system(variable_shape=variable)
    rng = np.random.default_rng(seed)
    state = system.initial_state(*random_arm_state(rng, speed=2.0), t=0.02)
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    K_d = Q @ np.diag(rng.uniform(5.0, 100.0, size=6)) @ Q.T
    return system.terms(state), state.V_so, K_d, rng


@pytest.mark.parametrize(("seed", "variable"), [(0, False), (1, True), (2, False), (3, True)])
def test_toss_torques_equal_the_lapack_formulas(seed: int, variable: bool) -> None:
    terms, V_so, K_d, rng = _case(seed, variable)
    V_d, Vdot_d, tau_ref = 3.0 * rng.normal(size=6), rng.normal(size=6), 5.0 * rng.normal(size=7)
    tau, F_o, Lam, residual, regular = _kernels.toss_torques(
        K_d, terms.M_o, terms.phi_o, V_so, V_d, Vdot_d, terms.M, terms.Phi, terms.A, terms.chi,
        terms.arm.M, tau_ref,
    )  # fmt: skip
    tau_ref_, F_ref, Lam_ref, G, rhs = _reference(terms, K_d, V_so, V_d, Vdot_d, tau_ref)
    assert regular
    np.testing.assert_allclose(F_o, F_ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(F_ref)))
    np.testing.assert_allclose(Lam, Lam_ref, rtol=1e-11, atol=1e-11 * np.max(np.abs(Lam_ref)))
    np.testing.assert_allclose(tau, tau_ref_, rtol=1e-11, atol=1e-11 * np.max(np.abs(tau_ref_)))
    # the reported |G tau - rhs| is that of the LAPACK terms at the kernel's torque, and
    # rounding of the terms' scale
    scale = np.linalg.norm(G) * np.linalg.norm(tau) + np.linalg.norm(rhs)
    assert abs(residual - np.linalg.norm(G @ tau - rhs)) < 1e-13 * scale
    assert residual < 1e-13 * scale


def test_the_minimum_norm_step_is_the_pseudo_inverse_solution() -> None:
    """Zero reference torque: the step is ``G^+ rhs`` (``numpy.linalg.pinv``), orthogonal to
    the null space of ``G`` (any other solution differs by a null-space vector)."""
    rng = np.random.default_rng(5)
    Gt = rng.normal(size=(7, 6))
    r = rng.normal(size=6)
    x, regular = _kernels._min_norm(Gt, r)
    assert regular
    np.testing.assert_allclose(x, np.linalg.pinv(Gt.T) @ r, rtol=1e-12, atol=1e-12)
    null = np.linalg.svd(Gt.T)[2][-1]
    assert abs(null @ x) < 1e-12


def test_a_rank_deficient_G_falls_back_to_lstsq() -> None:
    """Two equal arm rows of ``A`` make ``G`` rank-deficient: the kernel reports it and the
    controller returns lstsq's pseudo-inverse torque (the LAPACK path)."""
    terms, V_so, K_d, rng = _case(7, False)
    A = terms.A.copy()
    A[1, 6:] = A[0, 6:]
    bad = dataclasses.replace(terms, A=A)
    V_d, tau_ref = rng.normal(size=6), rng.normal(size=7)
    *_, regular = _kernels.toss_torques(
        K_d, bad.M_o, bad.phi_o, V_so, V_d, np.zeros(6), bad.M, bad.Phi, bad.A, bad.chi,
        bad.arm.M, tau_ref,
    )  # fmt: skip
    assert not regular
    cmd = TossController(K_d, V_d).command(bad, V_so, tau_ref=tau_ref)
    tau_ref_, *_ = _reference(bad, K_d, V_so, V_d, np.zeros(6), tau_ref)
    np.testing.assert_allclose(cmd.tau, tau_ref_, rtol=1e-12, atol=1e-12)
