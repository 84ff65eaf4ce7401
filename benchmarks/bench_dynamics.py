"""Benchmark ``dynamics_terms``: g_st, J_body, Jdot_body, M, C, N of the 7-DoF RoDyMan arm.

Ours: :meth:`tosscatch.robots.Robot.dynamics_terms` (Pinocchio, three passes, with the input
checks, the symmetric mass matrix and fresh arrays).

Baseline: the raw Pinocchio calls for the same terms (``crba``, ``computeGeneralizedGravity``,
``computeCoriolisMatrix``, ``updateFramePlacement``, ``getFrameJacobian``,
``getFrameJacobianTimeVariation``), so ``ratio`` is our wrapper's overhead (issue 18: at most
2; ours and the baseline are timed in alternate rounds, ``paired_ratio`` the median of the
rounds' ratios). Extra keys: ``poe_median_s`` for :func:`poe_dynamics_terms`, a plain NumPy
product-of-exponentials implementation of the same quantities (Murray, Li and Sastry, *A
Mathematical Introduction to Robotic Manipulation*, ch. 3-4), written without Pinocchio:

- forward kinematics ``g_st = e^{xi_1 q_1} ... e^{xi_n q_n} g_st(0)`` with Rodrigues'
  formula for each exponential (MLS eq. (2.36));
- spatial Jacobian columns ``xi_k' = Ad_{e^{xi_1 q_1} ... e^{xi_{k-1} q_{k-1}}} xi_k`` and
  body Jacobians ``J_f = Ad_{g_f^-1} J^s`` of the tool and of every link's centre-of-mass frame;
- ``Jdot``: for a body Jacobian, ``dJ_j/dq_k = ad(J_j) J_k`` for ``k > j`` and 0 otherwise,
  so ``Jdot_j = ad(J_j) sum_{k > j} J_k qdot_k``;
- ``M = sum_i J_i^T G_i J_i`` with the link body Jacobians ``J_i`` at the centres of mass and
  the generalised inertias ``G_i = diag(m_i I, I_i)`` (MLS eq. (4.19));
- ``C`` from the Christoffel symbols of ``M`` (MLS eq. (4.23)), with ``dM/dq_k`` from the
  bracket rule above;
- ``N = -sum_i m_i (J_i^v)^T R_i^T g`` (gradient of the potential energy).

The benchmark also reports the largest difference between ours and the NumPy implementation.

``chain_terms``: the same six terms by the compiled chain
(:func:`tosscatch.robots.chain.dynamics_terms_unchecked`, one numba call from Python, fresh
arrays) against the same raw Pinocchio calls, in alternate rounds.

``grasp_step``: one RKMK4 step of the grasp DAE (:meth:`tosscatch.grasp.GraspedSystem.step`,
the compiled kernel) against the NumPy step on Pinocchio's terms it replaced (the reference,
``_compiled = False``), from the same states, in alternate rounds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from benchmarks._timing import median_time, paired_median_times
from tosscatch.bodies import Dough
from tosscatch.grasp import GraspedSystem, contact_frames_under_disc, make_grasp
from tosscatch.robots import Robot, rodyman_home_configuration, rodyman_right_arm
from tosscatch.robots.chain import dynamics_terms_unchecked


def _hat(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _adjoint(T: np.ndarray) -> np.ndarray:
    R, p = T[:3, :3], T[:3, 3]
    A = np.zeros((6, 6))
    A[:3, :3] = R
    A[:3, 3:] = _hat(p) @ R
    A[3:, 3:] = R
    return A


def _inverse(T: np.ndarray) -> np.ndarray:
    R, p = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ p
    return out


def _ad_apply(xi: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """``ad(xi) eta`` for twists ``[v; w]``: ``[w x u + v x z; w x z]``, ``eta = [u; z]``."""
    v, w, u, z = xi[:3], xi[3:], eta[:3], eta[3:]
    return np.concatenate((np.cross(w, u) + np.cross(v, z), np.cross(w, z)))


def _exp_twist(xi: np.ndarray, theta: float) -> np.ndarray:
    """MLS eq. (2.36) for a unit revolute twist, (2.32) for a prismatic one."""
    v, w = xi[:3], xi[3:]
    T = np.eye(4)
    if np.dot(w, w) < 1e-24:
        T[:3, 3] = v * theta
        return T
    W = _hat(w)
    R = np.eye(3) + np.sin(theta) * W + (1.0 - np.cos(theta)) * (W @ W)
    T[:3, :3] = R
    T[:3, 3] = (np.eye(3) - R) @ np.cross(w, v) + w * np.dot(w, v) * theta
    return T


@dataclass(frozen=True)
class PoeArm:
    """A serial arm in product-of-exponentials form.

    Attributes:
        screws: spatial screws at q = 0, shape (n, 6).
        home: tool pose g_st(0), shape (4, 4).
        com_home: pose of each link's centre-of-mass frame at q = 0 (base axes), (n, 4, 4).
        G: generalised inertia of each link in its centre-of-mass frame, (n, 6, 6).
        gravity: gravity in the base frame, (3,) [m/s^2].
    """

    screws: np.ndarray
    home: np.ndarray
    com_home: np.ndarray
    G: np.ndarray
    gravity: np.ndarray


def poe_arm_from_robot(robot: Robot) -> PoeArm:
    """Read the screws, home pose and base-frame mass properties at q = 0 off a robot."""
    n = robot.n
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, np.zeros(n))
    com_home = np.zeros((n, 4, 4))
    G = np.zeros((n, 6, 6))
    for i in range(n):
        inertia_world = data.oMi[i + 1].act(model.inertias[i + 1])  # base axes at q = 0
        com_home[i] = np.eye(4)
        com_home[i][:3, 3] = inertia_world.lever
        G[i][:3, :3] = inertia_world.mass * np.eye(3)
        G[i][3:, 3:] = inertia_world.inertia  # about the centre of mass, base axes
    return PoeArm(robot.screws, robot.home_pose, com_home, G, robot.gravity_vector)


def poe_dynamics_terms(
    arm: PoeArm, q: np.ndarray, qdot: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(g_st, J_body, Jdot_body, M, C, N)`` by plain NumPy PoE (see the module docstring)."""
    n = len(q)
    prefix = np.eye(4)
    Js = np.zeros((6, n))  # spatial Jacobian
    link_poses = []
    for k in range(n):
        Js[:, k] = _adjoint(prefix) @ arm.screws[k]
        prefix = prefix @ _exp_twist(arm.screws[k], q[k])
        link_poses.append(prefix @ arm.com_home[k])
    g_st = prefix @ arm.home
    J = _adjoint(_inverse(g_st)) @ Js
    # Jdot_j = ad(J_j) sum_{k>j} J_k qdot_k
    Jdot = np.zeros((6, n))
    tail = np.zeros(6)
    for j in range(n - 1, -1, -1):
        Jdot[:, j] = _ad_apply(J[:, j], tail)
        tail = tail + J[:, j] * qdot[j]
    M = np.zeros((n, n))
    dM = np.zeros((n, n, n))  # dM[k] = dM/dq_k
    N = np.zeros(n)
    for i in range(n):
        Ji = np.zeros((6, n))
        Ji[:, : i + 1] = _adjoint(_inverse(link_poses[i])) @ Js[:, : i + 1]
        Gi = arm.G[i]
        GJ = Gi @ Ji
        M += Ji.T @ GJ
        for k in range(1, i + 1):
            # columns j < k: ad(J_j) J_k, vectorised over j
            v, w = Ji[:3, :k], Ji[3:, :k]
            u, z = Ji[:3, k : k + 1], Ji[3:, k : k + 1]
            dJ = np.zeros((6, n))
            dJ[:3, :k] = np.cross(w, u, axis=0) + np.cross(v, z, axis=0)
            dJ[3:, :k] = np.cross(w, z, axis=0)
            X = dJ.T @ GJ
            dM[k] += X + X.T
        R_i = link_poses[i][:3, :3]
        N -= Gi[0, 0] * Ji[:3].T @ (R_i.T @ arm.gravity)
    # Christoffel symbols: C_ij = 1/2 sum_k (dM_ij/dq_k + dM_ik/dq_j - dM_kj/dq_i) qdot_k
    A = np.einsum("kij,k->ij", dM, qdot)
    B = np.einsum("jik,k->ij", dM, qdot)
    D = np.einsum("ikj,k->ij", dM, qdot)
    C = 0.5 * (A + B - D)
    return g_st, J, Jdot, M, C, N


def _states(n: int, count: int = 64, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-np.pi, np.pi, n), rng.normal(size=n)) for _ in range(count)]


def bench_dynamics_terms() -> dict[str, Any]:
    robot = rodyman_right_arm()
    arm = poe_arm_from_robot(robot)
    states = _states(robot.n)
    worst = 0.0
    for q, qd in states:
        ours = robot.dynamics_terms(q, qd)
        base = poe_dynamics_terms(arm, q, qd)
        for a, b in zip(
            (ours.g_st, ours.J_body, ours.Jdot_body, ours.M, ours.C, ours.N), base, strict=True
        ):
            worst = max(worst, float(np.abs(a - b).max()))
    it = iter(states * 1000)

    def ours_call() -> None:
        q, qd = next(it)
        robot.dynamics_terms(q, qd)

    def base_call() -> None:
        q, qd = next(it)
        poe_dynamics_terms(arm, q, qd)

    raw = _raw_pinocchio(robot)

    def raw_call() -> None:
        raw(*next(it))

    (median, raw), paired = paired_median_times((ours_call, raw_call), repeat=9, number=500)
    poe = median_time(base_call, repeat=5, number=20)
    return {
        "median_s": median,
        "baseline": "the raw Pinocchio calls for the same terms (crba, gravity, Coriolis "
        "matrix, frame placement, Jacobian and its time variation), timed in alternate rounds",
        "baseline_median_s": raw,
        "paired_ratio": paired,
        "target_ratio": 2.0,
        "poe_median_s": poe,
        "poe": "plain NumPy product of exponentials (FK, adjoint Jacobians, Jdot, "
        "M by link Jacobians, C by Christoffel symbols, N)",
        "max_abs_difference": worst,
        "dof": robot.n,
    }


def _raw_pinocchio(robot: Robot) -> Any:
    """The raw Pinocchio calls for the six terms (the baseline of both entries)."""
    model, data, fid = robot.model, robot.data, robot.tool_frame_id
    local = pin.ReferenceFrame.LOCAL

    def raw(q: np.ndarray, qd: np.ndarray) -> None:
        pin.crba(model, data, q, pin.Convention.WORLD)
        pin.computeGeneralizedGravity(model, data, q)
        pin.computeCoriolisMatrix(model, data, q, qd)
        pin.updateFramePlacement(model, data, fid)
        pin.getFrameJacobian(model, data, fid, local)
        pin.getFrameJacobianTimeVariation(model, data, fid, local)

    return raw


def bench_chain_terms() -> dict[str, Any]:
    robot = rodyman_right_arm()
    chain = robot.chain.arrays()
    states = _states(robot.n)
    worst = 0.0
    for q, qd in states:
        ref = robot.dynamics_terms(q, qd)
        for a, b in zip(
            dynamics_terms_unchecked(*chain, q, qd),
            (ref.g_st, ref.J_body, ref.Jdot_body, ref.M, ref.C, ref.N),
            strict=True,
        ):
            worst = max(worst, float(np.abs(a - b).max()))
    it = iter(states * 1000)
    raw = _raw_pinocchio(robot)
    result = _paired(lambda: dynamics_terms_unchecked(*chain, *next(it)), lambda: raw(*next(it)))
    return {
        **result,
        "baseline": "the raw Pinocchio calls for the same terms, timed in alternate rounds",
        "max_abs_difference": worst,
        "dof": robot.n,
    }


def _paired(ours: Any, base: Any, number: int = 500) -> dict[str, float]:
    """Medians of ``ours`` and ``base`` timed in alternate rounds, and their paired ratio."""
    (median, base_median), paired = paired_median_times((ours, base), repeat=9, number=number)
    return {"median_s": median, "baseline_median_s": base_median, "paired_ratio": paired}


class _Reference(GraspedSystem):
    _compiled = False


def bench_grasp_step() -> dict[str, Any]:
    robot = rodyman_right_arm()
    radius = 0.15  # [m] the default dough's (scenarios.pizza)
    dough = Dough(mass=0.4, radius=radius, thickness=0.01)
    g_to = np.eye(4)
    g_to[2, 3] = 0.025  # [m] l_h
    grasp = make_grasp(contact_frames_under_disc(radius, 0.01), g_to, dough_radius=radius)
    ours = GraspedSystem(robot, dough, grasp)
    ref = _Reference(robot, dough, grasp)
    rng = np.random.default_rng(0)
    q0 = rodyman_home_configuration()
    cases = [
        (ours.initial_state(q0 + rng.uniform(-0.3, 0.3, 7), rng.normal(size=7)), rng.normal(size=7))
        for _ in range(32)
    ]
    it = iter(cases * 1000)
    h = 5e-4  # [s] the default substep (1 kHz control, two substeps)

    def call(system: GraspedSystem) -> None:
        state, tau = next(it)
        system.step(state, tau, h, drift=False)

    return {
        **_paired(lambda: call(ours), lambda: call(ref), number=100),
        "baseline": "the NumPy step on Pinocchio's terms (the reference), alternate rounds",
    }


BENCHMARKS = {
    "dynamics_terms": bench_dynamics_terms,
    "chain_terms": bench_chain_terms,
    "grasp_step": bench_grasp_step,
}
