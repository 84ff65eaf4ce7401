"""The catching controller on the full RoDyMan arm dynamics (Satici Sec. VI-B).

Contracts: with a fixed target Psi decreases monotonically and converges exponentially at
the rate the closed-loop analysis predicts; the null-space term leaves the task-space
acceleration unchanged to round-off (checked with Pinocchio's ABA, independent of the
controller's own linear algebra); the null-space term alone increases the dynamic
manipulability while the tool stays where it is.
"""

from __future__ import annotations

import numpy as np
import pytest

from manifold_support import exp_twist as _exp
from tosscatch.control.catch import (
    CatchGains,
    CatchReference,
    catch_torque,
    catch_torque_unchecked,
)
from tosscatch.errors import ControlError
from tosscatch.robots import rodyman_home_configuration, rodyman_right_arm
from tosscatch.robots.manipulability import (
    dynamic_manipulability,
    dynamic_manipulability_gradient,
)
from tosscatch.sim.arm import step_rk4

DT = 1e-3  # [s] control period


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    return rodyman_right_arm()


def _q0() -> np.ndarray:
    return rodyman_home_configuration() + np.array([0.1, -0.2, 0.1, 0.1, 0.2, -0.1, 0.1])


def _simulate(robot, q, qd, ref, gains, steps, null_space=False):  # type: ignore[no-untyped-def]
    psis, ws, poses = [], [], []
    for _ in range(steps):
        d = robot.dynamics_terms_unchecked(q, qd)
        grad = None
        if null_space:
            w = dynamic_manipulability(robot, q)
            grad = dynamic_manipulability_gradient(robot, q) / w
            ws.append(w)
        cmd = catch_torque_unchecked(d, qd, ref, gains, grad)
        psis.append(cmd.psi)
        poses.append(np.array(d.g_st))
        q, qd = step_rk4(robot, q, qd, cmd.tau, DT)
    return np.array(psis), np.array(ws), np.array(poses)


def test_fixed_target_psi_decreases_monotonically_and_exponentially(robot) -> None:  # type: ignore[no-untyped-def]
    gains = CatchGains(k_R=15.0, k_p=25.0, k_d=80.0)
    q = _q0()
    T_target = robot.fk(q) @ _exp(np.array([0.05, -0.03, 0.04, 0.2, -0.1, 0.3]))
    psi, _, _ = _simulate(robot, q, np.zeros(7), CatchReference.fixed(T_target), gains, 400)
    assert np.all(np.diff(psi) <= 1e-12 * psi[0])
    # Closed-loop analysis (module docstring): the slowest mode of Psi decays at
    # min(2 k_p, 4 k_R, 2 k_d) once the velocity error has died out.
    rate = min(2 * gains.k_p, 4 * gains.k_R, 2 * gains.k_d)
    t = np.arange(psi.size) * DT
    window = (t > 0.2) & (t < 0.4)
    slope = np.polyfit(t[window], np.log(psi[window]), 1)[0]
    assert slope == pytest.approx(-rate, rel=0.1)
    assert psi[-1] < 1e-8 * psi[0]


def test_null_space_term_leaves_the_task_acceleration_unchanged(robot) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = _q0() + rng.normal(scale=0.3, size=7)
        qd = rng.normal(scale=1.0, size=7)
        T_ref = robot.fk(q) @ _exp(rng.normal(scale=0.1, size=6))
        ref = CatchReference(T_ref, rng.normal(size=6), rng.normal(size=6))
        d = robot.dynamics_terms(q, qd)
        grad = dynamic_manipulability_gradient(robot, q) / dynamic_manipulability(robot, q)
        accel = []
        for gains, g in [
            (CatchGains(k_n=0.0, k_v=0.0), None),
            (CatchGains(k_n=5.0, k_v=20.0), grad),
            (CatchGains(k_n=50.0, k_v=0.0), rng.normal(size=7)),
        ]:
            cmd = catch_torque(d, qd, ref, gains, g)
            qdd = robot.forward_dynamics(q, qd, cmd.tau)
            Vdot = d.J_body @ qdd + d.Jdot_body @ qd
            scale = float(np.max(np.abs(cmd.a_des_body)))
            assert np.allclose(Vdot, cmd.a_des_body, atol=1e-9 * scale)
            accel.append(Vdot)
            if g is not None:
                assert float(np.max(np.abs(cmd.tau_null))) > 1e-3  # the term is not vacuous
        assert np.allclose(accel[1], accel[0], atol=1e-9 * float(np.max(np.abs(accel[0]))))


def test_manipulability_increases_under_the_null_space_term_alone(robot) -> None:  # type: ignore[no-untyped-def]
    q = _q0()
    T_here = robot.fk(q)
    gains = CatchGains(k_n=2.0, k_v=20.0)
    psi, w, poses = _simulate(
        robot, q, np.zeros(7), CatchReference.fixed(T_here), gains, 300, null_space=True
    )
    assert np.all(np.diff(w) > 0.0)
    assert w[-1] > 1.05 * w[0]
    # The motion is a self-motion: the tool stays put, up to the drift of holding the torque
    # over each 1 ms period (the law is exact in continuous time), which Psi then corrects.
    assert float(np.max(np.abs(poses[:, :3, 3] - T_here[:3, 3]))) < 1e-5
    z_dot = np.clip(poses[:, :3, 2] @ T_here[:3, 2], -1.0, 1.0)
    assert float(np.max(np.arccos(z_dot))) < 1e-4  # [rad]
    assert float(np.max(psi)) < 1e-6


def test_bad_inputs_raise_control_errors(robot) -> None:  # type: ignore[no-untyped-def]
    q = _q0()
    d = robot.dynamics_terms(q, np.zeros(7))
    ref = CatchReference.fixed(d.g_st)
    with pytest.raises(ControlError, match="qdot"):
        catch_torque(d, np.full(7, np.nan), ref, CatchGains())
    with pytest.raises(ControlError, match="terms"):
        catch_torque(d.M, np.zeros(7), ref, CatchGains())  # type: ignore[arg-type]
    with pytest.raises(ControlError, match="qdot"):
        catch_torque(d, np.zeros(6), ref, CatchGains())
    with pytest.raises(ControlError, match="k_p"):
        catch_torque(d, np.zeros(7), ref, CatchGains(k_p=-1))


def test_manipulability_by_product_agrees_with_the_robot_module(robot) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = _q0() + rng.normal(scale=0.3, size=7)
        d = robot.dynamics_terms(q, np.zeros(7))
        cmd = catch_torque(d, np.zeros(7), CatchReference.fixed(d.g_st), CatchGains())
        assert cmd.manipulability == pytest.approx(dynamic_manipulability(robot, q), rel=1e-9)
