"""The resolved joint motion in compiled loops on the arm's chain against the Pinocchio
reference (:func:`~tosscatch.planning.toss.resolve_motion` with ``compiled=False``), and its
kernels against NumPy, Pinocchio and the rates' own constraint.

The two paths share only the twist table: the reference calls Pinocchio's kinematics at
every RK4 stage, its ``Jdot`` and RNEA at every sample, and NumPy's solves; the compiled path
does all of it on :mod:`tosscatch.robots.chain`. They must agree to rounding (relative to the
quantity's size) on the toss's, the brake's and the absorb's profiles and on several arms.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from toss_plan_support import make_problem

from tosscatch.bodies import Dough, DoughState
from tosscatch.lie import adjoint
from tosscatch.planning.toss import TwistProfile, resolve_motion
from tosscatch.planning.toss._kernels import (
    RATES_NON_FINITE,
    RATES_SINGULAR,
    integrate_rates,
    motion_torques,
)
from tosscatch.planning.toss.joint_motion import JointMotion, _accelerations, _weights
from tosscatch.planning.toss.release import BrakeProfile
from tosscatch.robots import load_robot
from tosscatch.scenarios.pizza.absorb_plan import AbsorbProfile

FIELDS = ("q", "qdot", "qddot", "tau", "g_st", "V_st", "V_so", "Vdot_so", "F_o", "sigma_min")
#: Bound on the difference, relative to the field's largest entry (at least 1): the chain
#: and Pinocchio agree to about 1e-14 per call, and RK4 carries that along the motion.
REL = 1e-10


def _close(a: JointMotion, b: JointMotion) -> None:
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        scale = max(1.0, float(np.abs(y).max()))
        assert np.abs(x - y).max() <= REL * scale, name


def _both(*args, **kw) -> tuple[JointMotion, JointMotion]:  # type: ignore[no-untyped-def]
    return resolve_motion(*args, **kw), resolve_motion(*args, compiled=False, **kw)


@pytest.fixture(scope="module")
def toss():  # type: ignore[no-untyped-def]
    problem = make_problem(0.02, 0.5)
    R0 = problem.robot.fk(problem.q0)[:3, :3] @ problem.grasp.g_to[:3, :3]
    return problem, TwistProfile.build(problem.V_release, R0, 0.6, 0.2)


def test_the_toss_profile_resolves_to_the_reference_motion(toss) -> None:  # type: ignore[no-untyped-def]
    problem, profile = toss
    t = np.linspace(0.0, 0.8, 161)
    a, b = _both(problem.robot, problem.q0, problem.grasp.g_to, profile, t,
                 dough=problem.dough, gravity=problem.gravity)  # fmt: skip
    _close(a, b)
    assert np.abs(a.qdot).max() > 1.0  # the test moves the arm
    assert a.least_sigma() == float(np.min(a.sigma_min))  # the screened least, every SVD's


def test_the_brake_and_absorb_profiles_resolve_to_the_reference_motion(toss) -> None:  # type: ignore[no-untyped-def]
    problem, _ = toss
    robot, g_to = problem.robot, problem.grasp.g_to
    dough = Dough(mass=0.4, radius=0.15, thickness=0.01)
    g_so = robot.fk(problem.q0) @ g_to
    release = DoughState(p=g_so[:3, 3], v=np.array([0.1, 0.2, 0.9]), R=g_so[:3, :3],
                         omega=np.array([0.8, -0.5, 20.0]), t=1.6)  # fmt: skip
    brake = BrakeProfile.build(release, dough, 9.81, 0.5, 0.02)
    t = 1.6 + np.linspace(0.0, 1.2 * brake.duration, 41)
    _close(*_both(robot, problem.q0, g_to, brake, t, dough=None, gravity=9.81))
    absorb = AbsorbProfile(v_c_world=np.array([0.2, -0.1, -1.1]),
                           w_c_body=np.array([1.0, -0.6, 20.0]), t_contact=0.3,
                           close_time=0.01, translation_time=0.08, spin_time=0.5,
                           tilt_share=0.3, tilt_turn=0.2, tilt_ramp=0.1)  # fmt: skip
    t = np.linspace(0.3, 0.9, 121)
    _close(*_both(robot, problem.q0, g_to, absorb, t, dough=dough, gravity=9.81))


@pytest.mark.parametrize(
    ("name", "q0"),
    [
        ("panda", [0.1, -0.6, 0.2, -2.2, 0.1, 1.8, 0.7]),
        ("ur5", [0.3, -1.2, 1.5, -1.8, -1.5, 0.4]),
        ("talos_left_arm", [0.4, 0.5, 0.3, -1.2, 0.2, -0.3, 0.1]),
    ],
)
def test_other_arms_resolve_to_the_reference_motion(name: str, q0: list[float]) -> None:
    robot = load_robot(name)
    q = np.asarray(q0, dtype=float)
    g_to = np.eye(4)
    g_to[2, 3] = 0.03
    R0 = robot.fk(q)[:3, :3] @ g_to[:3, :3]
    profile = TwistProfile.build(np.array([0.1, -0.05, 0.4, 0.3, -0.2, 3.0]), R0, 0.3, 0.1)
    t = np.linspace(0.0, 0.4, 81)
    dough = Dough(mass=0.3, radius=0.12, thickness=0.01)
    _close(*_both(robot, q, g_to, profile, t, dough=dough, gravity=9.81))


def test_motion_torques_match_pinocchio_and_the_rates_constraint() -> None:
    """``qddot`` against the NumPy reference with Pinocchio's ``Jdot``, and the derivative
    of the constraint ``J qdot = V``: ``J qddot + Jdot qdot = Vdot``; ``tau`` against
    Pinocchio's RNEA."""
    robot = load_robot("rodyman")
    rng = np.random.default_rng(5)
    N, n = 30, robot.n
    q = rng.uniform(-1.5, 1.5, (N, n))
    qd, V, Vd = rng.normal(size=(N, n)), rng.normal(size=(N, 6)), rng.normal(size=(N, 6))
    W_inv = _weights(robot)
    qdd, tau = np.empty((N, n)), np.empty((N, n))
    assert motion_torques(*robot.chain.arrays(), W_inv, q, qd, V, Vd, qdd, tau) == N
    J = np.array([robot.body_jacobian(x) for x in q])
    ref = _accelerations(robot, q, qd, J, W_inv, V, Vd)
    np.testing.assert_allclose(qdd, ref, atol=1e-10 * (1.0 + np.abs(ref).max()), rtol=0)
    for i in range(N):
        Jdot = robot.body_jacobian_dot(q[i], qd[i])
        np.testing.assert_allclose(J[i] @ qdd[i] + Jdot @ qd[i], Vd[i], atol=1e-9)
        rnea = pin.rnea(robot.model, robot.model.createData(), q[i], qd[i], qdd[i])
        np.testing.assert_allclose(tau[i], rnea, atol=1e-10 * (1.0 + np.abs(rnea).max()))


def _integrate(chain_arrays, parts: np.ndarray, q0: np.ndarray, t: np.ndarray):  # type: ignore[no-untyped-def]
    N, n = len(t), len(q0)
    out = (np.zeros((N, n)), np.zeros((N, n)), np.zeros((N, 4, 4)), np.zeros((N, 6, n)))
    eye = np.eye(4)
    return integrate_rates(
        *chain_arrays, np.eye(3), adjoint(eye), np.ones(n), parts, False, q0, t, *out
    )


def test_integrate_rates_reports_a_singular_jacobian_and_a_non_finite_motion() -> None:
    robot = load_robot("ur5")
    q0, t = np.array([0.3, -1.2, 1.5, -1.8, -1.5, 0.4]), np.linspace(0.0, 0.1, 11)
    parts = np.full((3 * len(t) - 2, 6), 0.1)
    on_base = dataclasses.replace(robot.chain, support=0)  # J = 0: J W^-1 J^T singular
    assert tuple(_integrate(on_base.arrays(), parts, q0, t)) == (RATES_SINGULAR, 0)
    parts[len(t) + 3, 0] = np.inf  # a twist that is not finite at step 3's midpoint
    assert tuple(_integrate(robot.chain.arrays(), parts, q0, t)) == (RATES_NON_FINITE, 4)
