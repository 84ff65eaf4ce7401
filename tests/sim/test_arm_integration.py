"""The arm integrators: RK4 is fourth order and conserves energy; Euler converges to it."""

from __future__ import annotations

import numpy as np

from tosscatch.robots import rodyman_home_configuration, rodyman_right_arm
from tosscatch.sim.arm import step_euler, step_rk4


def _energy(robot, q, qd) -> float:  # type: ignore[no-untyped-def]
    return robot.kinetic_energy(q, qd) + robot.potential_energy(q)


def _run(robot, q, qd, dt, steps, method):  # type: ignore[no-untyped-def]
    tau = np.zeros(robot.n)
    for _ in range(steps):
        if method == "rk4":
            q, qd = step_rk4(robot, q, qd, tau, dt)
        else:
            d = robot.dynamics_terms(q, qd)
            q, qd = step_euler(d.M, d.C, d.N, q, qd, tau, dt)
    return q, qd


def test_rk4_is_fourth_order_and_conserves_energy_without_torque() -> None:
    robot = rodyman_right_arm()
    q0 = rodyman_home_configuration() + 0.2
    qd0 = np.array([1.0, -0.5, 0.8, 0.3, -1.0, 0.7, 2.0])
    T = 0.2
    q_ref, qd_ref = _run(robot, q0, qd0, T / 800, 800, "rk4")
    errors = []
    for n in (50, 100):
        q, qd = _run(robot, q0, qd0, T / n, n, "rk4")
        errors.append(np.linalg.norm(np.concatenate([q - q_ref, qd - qd_ref])))
    order = np.log2(errors[0] / errors[1])
    assert 3.5 < order < 4.6
    E0 = _energy(robot, q0, qd0)
    assert abs(_energy(robot, q_ref, qd_ref) - E0) < 1e-8 * max(1.0, abs(E0))


def test_semi_implicit_euler_converges_to_the_rk4_solution() -> None:
    robot = rodyman_right_arm()
    q0 = rodyman_home_configuration() + 0.2
    qd0 = np.array([1.0, -0.5, 0.8, 0.3, -1.0, 0.7, 2.0])
    q_ref, _ = _run(robot, q0, qd0, 1e-4, 1000, "rk4")
    e1 = np.linalg.norm(_run(robot, q0, qd0, 1e-3, 100, "euler")[0] - q_ref)
    e2 = np.linalg.norm(_run(robot, q0, qd0, 5e-4, 200, "euler")[0] - q_ref)
    assert 1.7 < e1 / e2 < 2.3  # first order
