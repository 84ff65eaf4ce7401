"""The compiled constraint residual (``grasp._kernels.constraint_residuals``, logged at every
tick of the compiled tracking loop) against :meth:`GraspedSystem.residuals` (the Pfaffian
rows of :func:`~tosscatch.grasp.constraint_matrix` and Pinocchio's ``log6``), against the
exact norm of a known twist, and against a finite difference of ``A V`` when the dough is
displaced on the hand."""

from __future__ import annotations

import numpy as np
import pytest
from grasp_support import make_system, random_arm_state

from manifold_support import exp_twist
from tosscatch.grasp import GraspedSystem, GraspState, _kernels, constraint_matrix

AGREE = 1e-12  # [m/s, rad/s | m, rad] against the NumPy residuals
EXACT = 1e-13  # [m, rad] the log's norm against the twist it came from


def _compiled(system: GraspedSystem, state: GraspState) -> tuple[float, float]:
    arm = system.robot.dynamics_terms(state.q, state.qdot)
    return _kernels.constraint_residuals(
        np.array(system.grasp.D), np.array(system.grasp.g_to), state.g_so, arm.g_st,
        arm.J_body, state.V_so, state.qdot,
    )  # fmt: skip


def _displaced(rng: np.random.Generator, size: float) -> tuple[GraspedSystem, GraspState]:
    """An arm state with the dough off the hand by a random twist of about ``size`` and a
    random own twist (the constraints violated in pose and velocity)."""
    system = make_system()
    held = system.initial_state(*random_arm_state(rng, speed=2.0))
    xi = size * rng.normal(size=6)
    g_so = held.g_so @ exp_twist(xi)
    V_so = held.V_so + size * rng.normal(size=6)
    return system, GraspState(g_so=g_so, V_so=V_so, q=held.q, qdot=held.qdot)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("size", [1e-6, 1e-2, 0.7])
def test_the_compiled_residual_equals_the_numpy_one(seed: int, size: float) -> None:
    system, state = _displaced(np.random.default_rng(seed), size)
    vel, pose = _compiled(system, state)
    vel_ref, pose_ref = system.residuals(state)
    assert vel_ref > 0.1 * size and pose_ref > 0.1 * size  # a displaced state on purpose
    assert abs(vel - vel_ref) < AGREE * max(1.0, vel_ref)
    assert abs(pose - pose_ref) < AGREE * max(1.0, pose_ref)


def test_the_residual_vanishes_on_a_held_state() -> None:
    rng = np.random.default_rng(11)
    system = make_system()
    for _ in range(5):
        state = system.initial_state(*random_arm_state(rng, speed=2.0))
        vel, pose = _compiled(system, state)
        assert vel < 1e-13 and pose < 1e-14  # rounding of the attachment's products


def test_the_residual_grows_as_the_finite_difference_predicts() -> None:
    """The dough displaced by ``exp(eps xi)`` on the hand, its twist unchanged: the pose
    error is ``eps |xi|`` and ``|A V|`` grows as ``eps |d(A V)/d eps|`` (a central difference
    of the NumPy Pfaffian rows), both to first order."""
    rng = np.random.default_rng(4)
    system = make_system()
    held = system.initial_state(*random_arm_state(rng, speed=2.0))
    arm = system.robot.dynamics_terms(held.q, held.qdot)
    V = np.concatenate((held.V_so, held.qdot))
    xi = rng.normal(size=6)

    def AV(eps: float) -> np.ndarray:
        return (
            constraint_matrix(system.grasp, held.g_so @ exp_twist(eps * xi), arm.g_st, arm.J_body)
            @ V
        )

    h = 1e-5
    rate = np.linalg.norm((AV(h) - AV(-h)) / (2 * h))
    assert rate > 1.0  # the velocity residual does depend on the pose here
    for eps in (1e-3, 1e-4, 1e-5):
        moved = GraspState(
            g_so=held.g_so @ exp_twist(eps * xi), V_so=held.V_so, q=held.q, qdot=held.qdot
        )
        vel, pose = _compiled(system, moved)
        assert pose == pytest.approx(eps * np.linalg.norm(xi), rel=1e-9)
        assert vel == pytest.approx(eps * rate, rel=10 * eps)  # O(eps^2) left


@pytest.mark.parametrize("seed", range(4))
def test_the_log_norm_is_exact_at_every_angle(seed: int) -> None:
    """``|log(exp(xi))| = |xi|`` for rotation angles from 1e-9 to within 1e-8 of pi (near
    pi, where Pinocchio's ``log6`` itself loses about 1e-11, the symmetric part's branch)."""
    rng = np.random.default_rng(seed)
    for angle in (1e-9, 1e-5, 2e-3, 0.3, 1.5, np.pi / 2, 2.5, 3.1, np.pi - 1e-4, np.pi - 1e-8):
        w = rng.normal(size=3)
        xi = np.concatenate((rng.normal(size=3), angle * w / np.linalg.norm(w)))
        T = exp_twist(xi)
        got = _kernels._log_norm(np.ascontiguousarray(T))
        assert abs(got - np.linalg.norm(xi)) < EXACT * max(1.0, np.linalg.norm(xi)), angle
