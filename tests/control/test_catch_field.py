"""The catching potential (Satici eq. (17)), its gradient and the desired twist field.

Contracts: the left-trivialised gradient matches finite differences of Psi along exp of
body twists; the time derivative of V_des matches a finite difference along known curves;
along V = V_des, Psi decreases with dPsi/dt = -|grad Psi|^2, also for a moving plan.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from manifold_support import exp_twist as _exp
from manifold_support import fd_se3
from manifold_support import random_pose as _random_pose
from tosscatch.control.catch import (
    CatchGains,
    CatchReference,
    desired_body_twist,
    potential,
    potential_gradient,
)
from tosscatch.errors import ControlError


@pytest.mark.parametrize("seed", range(5))
def test_gradient_matches_finite_differences_on_the_manifold(seed: int) -> None:
    rng = np.random.default_rng(seed)
    T, Tr = _random_pose(rng), _random_pose(rng)
    k_R, k_p = 3.0, 7.0
    G = potential_gradient(T, Tr, k_R, k_p)
    fd = fd_se3(lambda X: potential(X, Tr, k_R, k_p), T)[0]
    assert np.allclose(fd, G, atol=1e-7 * max(1.0, float(np.max(np.abs(G)))))


def test_potential_is_zero_exactly_on_the_plan_up_to_yaw() -> None:
    rng = np.random.default_rng(1)
    Tr = _random_pose(rng)
    yaw = np.eye(4)
    yaw[:3, :3] = np.asarray(pin.exp3(np.array([0.0, 0.0, 1.1])))
    assert potential(Tr @ yaw, Tr, 2.0, 2.0) < 1e-24
    assert np.allclose(potential_gradient(Tr @ yaw, Tr, 2.0, 2.0), 0.0, atol=1e-12)


def _plan_pose(T0: np.ndarray, xi: np.ndarray, c: float, t: float) -> np.ndarray:
    # g*(t) = g*0 exp((t + c t^2) xi): body twist (1 + 2 c t) xi, derivative 2 c xi.
    return T0 @ _exp((t + c * t * t) * xi)


@pytest.mark.parametrize("seed", range(4))
def test_desired_twist_derivative_matches_finite_differences(seed: int) -> None:
    rng = np.random.default_rng(10 + seed)
    T0, Tr0 = _random_pose(rng), _random_pose(rng)
    V = rng.normal(size=6)  # the tool moves with a constant body twist
    xi = rng.normal(size=6)
    c = 0.7
    gains = CatchGains(k_R=4.0, k_p=6.0)

    def field(t: float) -> tuple[np.ndarray, np.ndarray]:
        ref = CatchReference(_plan_pose(Tr0, xi, c, t), (1 + 2 * c * t) * xi, 2 * c * xi)
        return desired_body_twist(T0 @ _exp(t * V), V, ref, gains)

    t, h = 0.3, 1e-6
    _, dV = field(t)
    fd = (field(t + h)[0] - field(t - h)[0]) / (2 * h)
    assert np.allclose(fd, dV, atol=1e-6 * max(1.0, float(np.max(np.abs(dV)))))


@pytest.mark.parametrize("seed", range(3))
def test_psi_decays_along_the_field_for_a_moving_plan(seed: int) -> None:
    """Integrate g' = g V_des^ exactly per small step: Psi' = -|grad Psi|^2."""
    rng = np.random.default_rng(20 + seed)
    T, Tr0 = _random_pose(rng), _random_pose(rng)
    xi = rng.normal(size=6)
    c = 0.4
    gains = CatchGains(k_R=2.0, k_p=3.0)
    dt = 4e-4
    psis, rates = [], []
    for k in range(600):
        t = k * dt
        Tr = _plan_pose(Tr0, xi, c, t)
        ref = CatchReference(Tr, (1 + 2 * c * t) * xi, 2 * c * xi)
        V_des, _ = desired_body_twist(T, np.zeros(6), ref, gains)
        G = potential_gradient(T, Tr, gains.k_R, gains.k_p)
        psis.append(potential(T, Tr, gains.k_R, gains.k_p))
        rates.append(-float(G @ G))
        # midpoint rule on the group: use V_des at the half step
        T_half = T @ _exp(0.5 * dt * V_des)
        t_half = t + 0.5 * dt
        ref_half = CatchReference(
            _plan_pose(Tr0, xi, c, t_half), (1 + 2 * c * t_half) * xi, 2 * c * xi
        )
        V_half, _ = desired_body_twist(T_half, np.zeros(6), ref_half, gains)
        T = T @ _exp(dt * V_half)
    psi = np.array(psis)
    assert np.all(np.diff(psi) < 0.0)
    fd_rate = np.gradient(psi, dt)
    assert np.allclose(fd_rate[5:-5], np.array(rates)[5:-5], rtol=1e-3, atol=1e-6)


def test_gains_are_validated() -> None:
    with pytest.raises(ControlError, match="k_d"):
        CatchGains(k_d=0.0).validate()
    with pytest.raises(ControlError, match="k_n"):
        CatchGains(k_n=-1.0).validate()
