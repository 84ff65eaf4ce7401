"""The toss law (Satici eqs. (15)-(16)): its torques realise the commanded wrench exactly, and
the closed loop converges exponentially as exp(-K_d t)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "grasp"))
from grasp_support import make_system, random_arm_state

from tosscatch.control.toss import TossController
from tosscatch.errors import ControlError


def _spd(rng: np.random.Generator, lo: float, hi: float) -> np.ndarray:
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    return Q @ np.diag(rng.uniform(lo, hi, size=6)) @ Q.T


@pytest.mark.parametrize("variable_shape", [False, True])
@pytest.mark.parametrize("seed", range(3))
def test_eq16_torques_produce_the_eq15_wrench_and_acceleration(variable_shape, seed) -> None:
    sysm = make_system(variable_shape=variable_shape)
    rng = np.random.default_rng(seed)
    q, qdot = random_arm_state(rng, speed=2.0)
    state = sysm.initial_state(q, qdot, t=0.02)
    K = _spd(rng, 5.0, 100.0)
    ctrl = TossController(K, rng.normal(size=6) * 3.0)
    terms = sysm.terms(state)
    cmd = ctrl.command(terms, state.V_so)
    sol = sysm.solve(terms, cmd.tau)
    np.testing.assert_allclose(sol.F_o, cmd.F_o, atol=1e-8 * max(1.0, np.abs(cmd.F_o).max()))
    np.testing.assert_allclose(sol.Vdot[:6], -K @ (state.V_so - ctrl.V_d), rtol=1e-8, atol=1e-8)
    assert cmd.torque_residual < 1e-8


def test_closed_loop_twist_error_decays_as_the_matrix_exponential() -> None:
    sysm = make_system()
    rng = np.random.default_rng(21)
    K = _spd(rng, 20.0, 40.0)  # a non-diagonal symmetric positive-definite gain
    V_d = np.array([0.2, -0.1, 0.4, 0.3, -0.2, 3.0])
    ctrl = TossController(K, V_d)
    state = sysm.initial_state(random_arm_state(np.random.default_rng(2), speed=0.0)[0])
    e0 = state.V_so - V_d
    dt = 1e-4  # 10 kHz: the zero-order hold error is O(K dt) = O(0.4 %)
    worst = 0.0
    for k in range(1, 601):
        tau = ctrl.command(sysm.terms(state), state.V_so).tau
        state, _ = sysm.step(state, tau, dt)
        if k % 100 == 0:
            expected = scipy.linalg.expm(-K * k * dt) @ e0
            worst = max(worst, np.linalg.norm(state.V_so - V_d - expected) / np.linalg.norm(e0))
    assert worst < 1e-2
    # contraction at least at the slowest rate, exp(-lambda_min t)
    assert np.linalg.norm(state.V_so - V_d) < 1.01 * np.exp(-20.0 * 0.06) * np.linalg.norm(e0)


@pytest.mark.parametrize(
    "K",
    [
        np.diag([1.0, 1.0, 1.0, 1.0, 1.0, -1.0]),
        np.triu(np.ones((6, 6))) + np.eye(6),  # not symmetric
        np.eye(5),
        np.zeros((6, 6)),
    ],
)
def test_gain_must_be_symmetric_positive_definite_6x6(K) -> None:
    with pytest.raises(ControlError) as info:
        TossController(K, np.zeros(6))
    assert info.value.field == "K_d"


def test_desired_twist_must_be_a_finite_6_vector() -> None:
    with pytest.raises(ControlError) as info:
        TossController(np.eye(6), [0.0, 1.0, np.nan, 0.0, 0.0, 0.0])
    assert info.value.field == "V_d"
