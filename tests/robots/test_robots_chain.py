"""The compiled chain kernels (:mod:`tosscatch.robots.chain`) against Pinocchio and calculus.

Every term of :func:`dynamics_terms_unchecked` is compared with Pinocchio's on every arm of
the catalogue at random states; ``C`` also with the Christoffel symbols of finite
differences of Pinocchio's ``M`` and through the skew-symmetry of ``Mdot - 2 C``; ``Jdot``
with finite differences of the chain's own ``J``; RNEA with Pinocchio's and with
``M qddot + C qdot + N``. A random arm with prismatic joints and a frame that is not on the
last link covers what the catalogue does not.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from robots_support import random_screw_robot

from tosscatch.robots import Robot, load_robot
from tosscatch.robots.chain import (
    Chain,
    chain_of,
    dynamics_bias_into,
    dynamics_terms_unchecked,
    rnea_into,
    rnea_unchecked,
    tool_velocity_into,
    weighted_velocity_into,
)

ARMS = ("rodyman", "panda", "ur5", "talos_left_arm")
TERMS = ("g_st", "J_body", "Jdot_body", "M", "C", "N")
#: Bound on the difference to Pinocchio, relative to the term's largest entry (at least 1):
#: the two sum in different orders; the largest seen is about 7e-14 (RNEA of the TALOS arm).
REL = 1e-12


def _arm(name: str) -> Robot:
    return load_robot(name)


def _terms(robot: Robot, q: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, ...]:
    return dynamics_terms_unchecked(*robot.chain.arrays(), q, qdot)


def _random_states(robot: Robot, count: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    n = robot.n
    return [
        (rng.uniform(-np.pi, np.pi, n), 3.0 * rng.normal(size=n), rng.normal(size=n))
        for _ in range(count)
    ]


def _close(ours: np.ndarray, ref: np.ndarray, rel: float = REL) -> None:
    scale = max(1.0, float(np.abs(ref).max()))
    assert np.abs(ours - ref).max() <= rel * scale


@pytest.mark.parametrize("name", ARMS)
def test_every_term_equals_pinocchios(name: str) -> None:
    robot = _arm(name)
    for q, qdot, _ in _random_states(robot, 200, seed=1):
        ref = robot.dynamics_terms(q, qdot)
        for field, ours in zip(TERMS, _terms(robot, q, qdot), strict=True):
            _close(ours, getattr(ref, field))


@pytest.mark.parametrize("name", ARMS)
def test_rnea_equals_pinocchios_and_the_equation_of_motion(name: str) -> None:
    robot = _arm(name)
    ch = robot.chain
    for q, qdot, qddot in _random_states(robot, 100, seed=2):
        tau = rnea_unchecked(
            ch.placements, ch.axes, ch.revolute, ch.mass, ch.com, ch.inertia, ch.gravity,
            q, qdot, qddot,
        )  # fmt: skip
        _close(tau, robot.inverse_dynamics(q, qdot, qddot))
        _, _, _, M, C, N = _terms(robot, q, qdot)
        _close(tau, M @ qddot + C @ qdot + N)


@pytest.mark.parametrize("name", ARMS)
def test_one_forward_pass_gives_the_tool_terms_and_rnea(name: str) -> None:
    """:func:`tool_velocity_into` then :func:`rnea_into` against Pinocchio's ``g_st``,
    ``J``, ``Jdot`` and RNEA at the same state."""
    robot = _arm(name)
    ch, n = robot.chain, robot.n
    T, SV = np.empty((n, 4, 4)), np.empty((3, n, 6))
    g, J, Jdot, tau = np.empty((4, 4)), np.empty((6, n)), np.empty((6, n)), np.empty(n)
    for q, qdot, qddot in _random_states(robot, 50, seed=6):
        tool_velocity_into(
            ch.placements, ch.axes, ch.revolute, ch.tool, ch.support, q, qdot, T, *SV, g, J, Jdot
        )
        rnea_into(T, *SV, ch.mass, ch.com, ch.inertia, ch.gravity, qdot, qddot, tau)
        ref = robot.dynamics_terms(q, qdot)
        for ours, theirs in ((g, ref.g_st), (J, ref.J_body), (Jdot, ref.Jdot_body)):
            _close(ours, theirs)
        _close(tau, robot.inverse_dynamics(q, qdot, qddot))


def _bias_terms(ch: Chain, q: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, ...]:
    n = q.shape[0]
    out = (np.empty((4, 4)), np.empty((6, n)), np.empty((6, n)), np.empty((n, n)), np.empty(n))
    scratch = (np.empty((n, 4, 4)), np.empty((4, n, 6)), np.empty((3, 6, 6)), np.empty((4, 6)))
    dynamics_bias_into(*ch.arrays(), q, qdot, *out, *scratch)
    return out


@pytest.mark.parametrize("name", ARMS)
def test_the_bias_pass_gives_c_qdot_plus_n_and_the_same_terms(name: str) -> None:
    """:func:`dynamics_bias_into`: ``g_st``, ``J``, ``Jdot``, ``M`` those of
    :func:`dynamics_terms_unchecked` to the bit (the same sums), the bias by RNEA against
    Pinocchio's nonlinear effects and the full pass's ``C qdot + N``."""
    robot = _arm(name)
    for q, qdot, _ in _random_states(robot, 100, seed=8):
        g, J, Jdot, M, bias = _bias_terms(robot.chain, q, qdot)
        ref = _terms(robot, q, qdot)
        for ours, full in zip((g, J, Jdot, M), ref[:4], strict=True):
            np.testing.assert_array_equal(ours, full)
        _close(bias, ref[4] @ qdot + ref[5])
        _close(bias, pin.nonLinearEffects(robot.model, robot.data, q, qdot))


def test_weighted_velocity_is_the_least_weighted_norm_solution() -> None:
    """Against the KKT system of ``min qdot^T W qdot`` subject to ``J qdot = V``."""
    rng = np.random.default_rng(9)
    for n in (6, 7, 9):
        J, W_inv, V = rng.normal(size=(6, n)), rng.uniform(0.5, 30.0, n) ** 2, rng.normal(size=6)
        qdot = np.empty(n)
        assert weighted_velocity_into(J, W_inv, V.reshape(6, 1).copy(), qdot)
        K = np.block([[np.diag(1.0 / W_inv), J.T], [J, np.zeros((6, 6))]])
        ref = np.linalg.solve(K, np.concatenate((np.zeros(n), V)))[:n]
        _close(qdot, ref, rel=1e-10)
    assert not weighted_velocity_into(np.zeros((6, 7)), np.ones(7), np.ones((6, 1)), qdot)


def _mass_derivatives(robot: Robot, q: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """``dM/dq_k`` (k, n, n) by central differences of Pinocchio's ``M``."""
    out = []
    for k in range(robot.n):
        e = np.zeros(robot.n)
        e[k] = eps
        out.append((robot.mass_matrix(q + e) - robot.mass_matrix(q - e)) / (2.0 * eps))
    return np.array(out)


@pytest.mark.parametrize("name", ARMS)
def test_coriolis_is_the_christoffel_matrix_of_the_mass_matrix(name: str) -> None:
    """``C_ij = 1/2 sum_k (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qdot_k`` (finite
    differences of ``M``; truncation about 1e-10 of ``|C|``)."""
    robot = _arm(name)
    for q, qdot, _ in _random_states(robot, 5, seed=3):
        dM = _mass_derivatives(robot, q)
        christoffel = 0.5 * (
            np.einsum("kij,k->ij", dM, qdot)
            + np.einsum("jik,k->ij", dM, qdot)
            - np.einsum("ikj,k->ij", dM, qdot)
        )
        C = _terms(robot, q, qdot)[4]
        _close(C, christoffel, rel=1e-7)


def _rate(robot: Robot, q: np.ndarray, qdot: np.ndarray, term: int) -> np.ndarray:
    """``d/dt`` of the chain's term number ``term`` along ``qdot`` (central differences)."""
    eps = 1e-6
    plus = _terms(robot, q + eps * qdot, qdot)[term]
    return (plus - _terms(robot, q - eps * qdot, qdot)[term]) / (2.0 * eps)


@pytest.mark.parametrize("name", ARMS)
def test_mdot_minus_2c_is_skew_symmetric(name: str) -> None:
    robot = _arm(name)
    for q, qdot, _ in _random_states(robot, 5, seed=4):
        C = _terms(robot, q, qdot)[4]
        K = _rate(robot, q, qdot, 3) - 2.0 * C
        _close(K + K.T, np.zeros_like(K), rel=1e-7 * float(np.abs(C).max()))


@pytest.mark.parametrize("name", ARMS)
def test_jdot_is_the_time_derivative_of_j(name: str) -> None:
    robot = _arm(name)
    for q, qdot, _ in _random_states(robot, 5, seed=5):
        _close(_terms(robot, q, qdot)[2], _rate(robot, q, qdot, 1), rel=1e-7)


def test_prismatic_joints_and_a_frame_on_an_inner_link() -> None:
    """A random 5-joint arm with two prismatic joints, its terms at the tool and at the
    frame of link 3 (Jacobian columns of joints 4 and 5 zero)."""
    kinds = ["revolute", "prismatic", "revolute", "prismatic", "revolute"]
    robot = random_screw_robot(np.random.default_rng(6), n=5, joint_types=kinds)
    model, data = robot.model, robot.data
    link3 = robot.frame_id("link3")
    inner = chain_of(model, link3)
    assert inner.support == 3
    assert list(inner.revolute) == [k == "revolute" for k in kinds]
    for q, qdot, qddot in _random_states(robot, 50, seed=7):
        ref = robot.dynamics_terms(q, qdot)
        for field, ours in zip(TERMS, _terms(robot, q, qdot), strict=True):
            _close(ours, getattr(ref, field))
        g, J, Jdot, *_ = dynamics_terms_unchecked(*inner.arrays(), q, qdot)
        pin.computeJointJacobiansTimeVariation(model, data, q, qdot)
        _close(g, pin.updateFramePlacement(model, data, link3).homogeneous)
        local = pin.ReferenceFrame.LOCAL
        _close(J, pin.getFrameJacobian(model, data, link3, local))
        _close(Jdot, pin.getFrameJacobianTimeVariation(model, data, link3, local))
        assert np.all(J[:, 3:] == 0.0)
        ch = robot.chain
        tau = rnea_unchecked(
            ch.placements, ch.axes, ch.revolute, ch.mass, ch.com, ch.inertia, ch.gravity,
            q, qdot, qddot,
        )  # fmt: skip
        _close(tau, robot.inverse_dynamics(q, qdot, qddot))
        _close(_bias_terms(ch, q, qdot)[4], ref.C @ qdot + ref.N)
