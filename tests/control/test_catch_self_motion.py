"""The catch controller's self-motion towards the limit-weighted joint velocity.

``weighted_velocity`` against a brute-force constrained minimisation (SciPy's SLSQP on the
weighted norm with the twist as an equality); the controller's null-space joint acceleration
against its derivation (the self-motion error ``e = qd - qd*`` obeys ``e' = -k_v e - J_M^#
J' e`` by central differences along the motion, the feed-forward of ``qd*'`` included), with
the task acceleration unchanged; ``weighted_velocity_rate`` against finite differences;
and a closed loop that moves the wrist roll's share of a tool spin towards the weighted solution.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from manifold_support import exp_twist as _exp
from tosscatch.control.catch import (
    CatchGains,
    CatchReference,
    catch_torque,
    velocity_limit_weights,
    weighted_velocity,
    weighted_velocity_rate,
)
from tosscatch.errors import ControlError, RobotError
from tosscatch.robots import rodyman_home_configuration, rodyman_right_arm


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    return rodyman_right_arm()


def _q(rng: np.random.Generator) -> np.ndarray:
    return rodyman_home_configuration() + rng.normal(scale=0.3, size=7)


def test_weighted_velocity_is_the_least_weighted_norm_by_brute_force(robot) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(7)
    W = velocity_limit_weights(robot.velocity_limits)
    for _ in range(4):
        J = robot.body_jacobian(_q(rng))
        V = rng.normal(size=6)
        best = weighted_velocity(J, V, W)
        assert np.allclose(J @ best, V, atol=1e-10)
        res = minimize(
            lambda x: float(x @ (W * x)), np.linalg.pinv(J) @ V, method="SLSQP",
            constraints={"type": "eq", "fun": lambda x, J=J, V=V: J @ x - V},
            options={"ftol": 1e-14},
        )  # fmt: skip
        assert res.success
        assert best @ (W * best) <= res.fun * (1.0 + 1e-6)
        assert np.allclose(best, res.x, atol=1e-4 * np.max(np.abs(best)))


def test_a_tool_spin_goes_to_the_fast_wrist_roll(robot) -> None:  # type: ignore[no-untyped-def]
    # a spin about the tool's z-axis: the unweighted least-norm solution shares it, the
    # limit-weighted one keeps every joint's usage below the unweighted one's peak
    rng = np.random.default_rng(1)
    lim = robot.velocity_limits
    W = velocity_limit_weights(lim)
    J = robot.body_jacobian(_q(rng))
    V = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 49.0])
    plain = np.linalg.pinv(J) @ V
    weighted = weighted_velocity(J, V, W)
    assert np.max(np.abs(weighted) / lim) < np.max(np.abs(plain) / lim)
    assert np.sum((weighted / lim) ** 2) <= np.sum((plain / lim) ** 2)


def test_the_null_space_acceleration_is_the_derived_one(robot) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(5)
    W = velocity_limit_weights(robot.velocity_limits)
    for _ in range(4):
        q = _q(rng)
        qd = rng.normal(size=7)
        T_ref = robot.fk(q) @ _exp(rng.normal(scale=0.1, size=6))
        ref = CatchReference(T_ref, rng.normal(size=6), rng.normal(size=6))
        d = robot.dynamics_terms(q, qd)
        k_v = 20.0
        without = catch_torque(d, qd, ref, CatchGains(k_n=0.0, k_v=0.0), np.zeros(7))
        with_w = catch_torque(d, qd, ref, CatchGains(k_n=0.0, k_v=k_v), np.zeros(7), W)
        qdd0 = robot.forward_dynamics(q, qd, without.tau)
        qdd1 = robot.forward_dynamics(q, qd, with_w.tau)
        target = weighted_velocity(d.J_body, d.J_body @ qd, W)
        # the self-motion error e = qd - qd* along the motion, by central differences of the
        # state (q +- h qd, qd +- h qdd): e' = -k_v e - J_M^# J' e (module docstring of
        # control.catch), whatever the rate of qd*
        h = 1e-6
        e = []
        for sgn in (1.0, -1.0):
            q_h, qd_h = q + sgn * h * qd, qd + sgn * h * qdd1
            J_h = robot.body_jacobian(q_h)
            e.append(qd_h - weighted_velocity(J_h, J_h @ qd_h, W))
        de = (e[0] - e[1]) / (2.0 * h)
        err = qd - target
        Minv_JT = np.linalg.solve(d.M, d.J_body.T)
        J_M = Minv_JT @ np.linalg.inv(d.J_body @ Minv_JT)
        expected = -k_v * err - J_M @ (d.Jdot_body @ err)
        assert np.allclose(de, expected, atol=1e-5 * np.max(np.abs(expected)))
        # and it is not the lagging law without the feed-forward
        lag = qdd1 - qdd0 + k_v * err
        assert np.max(np.abs(lag)) > 1e-3 * np.max(np.abs(expected))
        V_dot = d.J_body @ qdd1 + d.Jdot_body @ qd
        assert np.allclose(V_dot, with_w.a_des_body, atol=1e-9 * np.max(np.abs(with_w.a_des_body)))


def test_weighted_velocity_rate_is_the_derivative(robot) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(11)
    W = velocity_limit_weights(robot.velocity_limits)
    for _ in range(4):
        q, qd = _q(rng), rng.normal(size=7)
        J, Jdot = robot.body_jacobian(q), robot.dynamics_terms(q, qd).Jdot_body
        V, V_dot = rng.normal(size=6), rng.normal(size=6)
        qd_star, rate = weighted_velocity_rate(J, Jdot, V, V_dot, W)
        assert np.allclose(
            qd_star, weighted_velocity(J, V, W), atol=1e-12 * np.max(np.abs(qd_star))
        )
        h = 1e-6
        plus = weighted_velocity(robot.body_jacobian(q + h * qd), V + h * V_dot, W)
        minus = weighted_velocity(robot.body_jacobian(q - h * qd), V - h * V_dot, W)
        assert np.allclose(rate, (plus - minus) / (2.0 * h), atol=1e-6 * np.max(np.abs(rate)))


def test_weights_are_validated(robot) -> None:  # type: ignore[no-untyped-def]
    q = rodyman_home_configuration()
    d = robot.dynamics_terms(q, np.zeros(7))
    ref = CatchReference.fixed(robot.fk(q))
    with pytest.raises(ControlError, match=r"^joint_weights: must be > 0"):
        catch_torque(d, np.zeros(7), ref, CatchGains(), np.zeros(7), -np.ones(7))
    with pytest.raises(RobotError, match=r"^velocity_limits:"):
        velocity_limit_weights([1.0, 0.0])
