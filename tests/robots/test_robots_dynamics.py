"""Dynamics contracts: M, C, N of Satici eq. (8), inverse/forward dynamics, energy."""

from __future__ import annotations

import numpy as np
import pytest
from robots_support import random_screw_robot

from tosscatch.robots import DynamicsTerms, Robot, rodyman_right_arm

SEED = 7031


def _robots() -> list[tuple[str, Robot]]:
    rng = np.random.default_rng(SEED)
    return [
        ("rodyman", rodyman_right_arm()),
        ("random6", random_screw_robot(rng, 6)),
        ("random_mixed", random_screw_robot(rng, 4, joint_types=["prismatic", "revolute"] * 2)),
    ]


ROBOTS = _robots()
IDS = [name for name, _ in ROBOTS]


@pytest.mark.parametrize(("name", "robot"), ROBOTS, ids=IDS)
def test_mass_matrix_is_symmetric_positive_definite(name: str, robot: Robot) -> None:
    rng = np.random.default_rng(SEED + 1)
    for _ in range(20):
        M = robot.mass_matrix(rng.uniform(-np.pi, np.pi, robot.n))
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0.0


@pytest.mark.parametrize(("name", "robot"), ROBOTS, ids=IDS)
def test_mdot_minus_2c_is_skew_symmetric(name: str, robot: Robot) -> None:
    """Mdot from central differences of M along qdot; N = Mdot - 2C must be skew."""
    rng = np.random.default_rng(SEED + 2)
    h = 1e-6
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        qdot = rng.normal(size=robot.n)
        Mdot = (robot.mass_matrix(q + h * qdot) - robot.mass_matrix(q - h * qdot)) / (2 * h)
        S = Mdot - 2.0 * robot.coriolis_matrix(q, qdot)
        scale = max(1.0, float(np.abs(Mdot).max()))
        np.testing.assert_allclose(S + S.T, 0.0, atol=1e-7 * scale)


@pytest.mark.parametrize(("name", "robot"), ROBOTS, ids=IDS)
def test_equation_of_motion_terms_agree_with_rnea(name: str, robot: Robot) -> None:
    """tau = M qddot + C qdot + N, with N = dU/dq (central differences of the potential)."""
    rng = np.random.default_rng(SEED + 3)
    h = 1e-6
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        qdot, qddot = rng.normal(size=robot.n), rng.normal(size=robot.n)
        N = robot.gravity(q)
        tau = robot.mass_matrix(q) @ qddot + robot.coriolis_matrix(q, qdot) @ qdot + N
        np.testing.assert_allclose(robot.inverse_dynamics(q, qdot, qddot), tau, atol=1e-10)
        dU = [
            (robot.potential_energy(q + h * e) - robot.potential_energy(q - h * e)) / (2 * h)
            for e in np.eye(robot.n)
        ]
        np.testing.assert_allclose(N, dU, atol=1e-7)
        T = 0.5 * qdot @ robot.mass_matrix(q) @ qdot
        assert robot.kinetic_energy(q, qdot) == pytest.approx(T, rel=1e-12)


@pytest.mark.parametrize(("name", "robot"), ROBOTS, ids=IDS)
def test_inverse_and_forward_dynamics_invert_each_other(name: str, robot: Robot) -> None:
    rng = np.random.default_rng(SEED + 4)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        qdot, qddot = rng.normal(size=robot.n), rng.normal(size=robot.n)
        tau = robot.inverse_dynamics(q, qdot, qddot)
        np.testing.assert_allclose(robot.forward_dynamics(q, qdot, tau), qddot, atol=1e-8)
        tau2 = rng.normal(size=robot.n) * 5.0
        qddot2 = robot.forward_dynamics(q, qdot, tau2)
        np.testing.assert_allclose(robot.inverse_dynamics(q, qdot, qddot2), tau2, atol=1e-8)


@pytest.mark.parametrize(("name", "robot"), ROBOTS, ids=IDS)
def test_dynamics_terms_agree_with_the_single_calls(name: str, robot: Robot) -> None:
    rng = np.random.default_rng(SEED + 5)
    q = rng.uniform(-np.pi, np.pi, robot.n)
    qdot = rng.normal(size=robot.n)
    terms = robot.dynamics_terms(q, qdot)
    assert isinstance(terms, DynamicsTerms)
    np.testing.assert_allclose(terms.g_st, robot.fk(q), atol=1e-15)
    np.testing.assert_allclose(terms.J_body, robot.body_jacobian(q), atol=1e-15)
    np.testing.assert_allclose(terms.Jdot_body, robot.body_jacobian_dot(q, qdot), atol=1e-15)
    np.testing.assert_allclose(terms.M, robot.mass_matrix(q), atol=1e-15)
    np.testing.assert_allclose(terms.C, robot.coriolis_matrix(q, qdot), atol=1e-15)
    np.testing.assert_allclose(terms.N, robot.gravity(q), atol=1e-15)
    # The result owns its arrays: a later call must not change an earlier result.
    before = {k: np.copy(getattr(terms, k)) for k in ("g_st", "J_body", "Jdot_body", "M", "C", "N")}
    robot.dynamics_terms(q + 0.3, -qdot)
    for key, value in before.items():
        np.testing.assert_array_equal(getattr(terms, key), value)


def _rk4_energy_drift(
    robot: Robot, q0: np.ndarray, qdot0: np.ndarray, dt: float, T: float
) -> float:
    """Classical RK4 on (q, qdot) with tau = 0; max |E(t) - E(0)| / E(0)."""
    zero = np.zeros(robot.n)

    def f(x: np.ndarray) -> np.ndarray:
        q, qd = x[: robot.n], x[robot.n :]
        return np.concatenate((qd, robot.forward_dynamics(q, qd, zero)))

    def energy(x: np.ndarray) -> float:
        q, qd = x[: robot.n], x[robot.n :]
        return robot.kinetic_energy(q, qd) + robot.potential_energy(q)

    x = np.concatenate((q0, qdot0))
    E0 = energy(x)
    drift = 0.0
    for _ in range(round(T / dt)):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        drift = max(drift, abs(energy(x) - E0) / abs(E0))
    return drift


def test_energy_is_conserved_without_gravity_and_torque() -> None:
    """Gravity off, tau = 0: classical RK4, dt = 0.25 ms, over 1 s; relative drift < 1e-8."""
    robot = rodyman_right_arm().with_gravity([0.0, 0.0, 0.0])
    np.testing.assert_array_equal(robot.gravity_vector, 0.0)
    rng = np.random.default_rng(SEED + 6)
    q0 = rng.uniform(-1.0, 1.0, 7)
    qdot0 = rng.uniform(-1.0, 1.0, 7)  # [rad/s]
    drift = _rk4_energy_drift(robot, q0, qdot0, dt=2.5e-4, T=1.0)
    assert drift < 1e-8


def test_energy_is_conserved_with_gravity() -> None:
    """Total energy T + U with gravity on (a pendulum swing of the arm), same integrator."""
    robot = rodyman_right_arm()
    rng = np.random.default_rng(SEED + 7)
    q0 = rng.uniform(-1.0, 1.0, 7)
    drift = _rk4_energy_drift(robot, q0, np.zeros(7), dt=2.5e-4, T=0.5)
    assert drift < 1e-8


def test_gravity_can_be_changed_and_original_is_untouched() -> None:
    robot = rodyman_right_arm()
    off = robot.with_gravity(np.zeros(3))
    q = np.full(7, 0.3)
    np.testing.assert_array_equal(off.gravity(q), 0.0)
    np.testing.assert_allclose(robot.gravity_vector, [0.0, 0.0, -9.81])
    assert np.abs(robot.gravity(q)).max() > 0.1
    np.testing.assert_allclose(off.mass_matrix(q), robot.mass_matrix(q), atol=1e-15)
