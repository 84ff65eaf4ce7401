"""Whether the arm reaches a catch pose and its twist within its joint limits.

A catch pose is given by the tool's position ``p`` and z-axis ``z`` (the dough's normal; the
yaw about it is free: Satici's potential and the matched end ignore it) and the tool's body
twist there ``V``. It is **admissible** when

1. inverse kinematics (:func:`~tosscatch.robots.inverse_kinematics`, damped least squares,
   clipped to the joint limits, a descent that stalls stopped early) reaches it: else
   ``"joint_limits"`` (no configuration inside the position limits places the tool there);
2. the body Jacobian's smallest singular value there is at least ``sigma_min`` (a stated
   distance from singularity; ``sigma`` [m/rad-mixed] of the (6, n) body Jacobian, whose
   columns are unit joint twists): else ``"manipulability"``;
3. the joint velocity of ``V`` with the least sum of squared limit usages,
   ``qd* = W^-1 J^T (J W^-1 J^T)^-1 V`` with ``W = diag(1 / qdot_max^2)``
   (:func:`weighted_velocity`), is within the velocity limits: else ``"joint_velocity"``.

The target rotation keeps the seed's yaw: ``R = R_min(z_seed -> z) R_seed``, the least
rotation taking the seed's z-axis to ``z``; for an arm whose last joint turns about the
tool's z-axis without limit (RoDyMan's wrist roll) the yaw changes nothing above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from tosscatch._validate import Array
from tosscatch.errors import RobotError
from tosscatch.robots.ik import inverse_kinematics
from tosscatch.robots.robot import Robot

__all__ = ["PoseReach", "pose_reach", "velocity_limit_weights", "weighted_velocity"]

_E3 = np.array([0.0, 0.0, 1.0])
_STALL_WINDOW = 10
"""A descent that has not halved its excess in 10 iterations stops (``inverse_kinematics``'s
``stall_window``): the catch window's unreachable samples are most of its IK cost, and its
reachable ones converge from the neighbouring sample's solution in at most 4 iterations on
the default run."""


def weighted_velocity(J_body: Array, V_body: Array, joint_weights: Array) -> Array:
    """``qd* = W^-1 J^T (J W^-1 J^T)^-1 V`` (n,) [rad/s]: the joint velocity of body twist
    ``V`` (6,) with the least ``qd^T W qd``, ``W = diag(joint_weights)`` (n,) > 0."""
    JW = J_body / joint_weights  # J W^-1 (6, n)
    return np.asarray(JW.T @ np.linalg.solve(JW @ J_body.T, V_body))


def velocity_limit_weights(velocity_limits: Any) -> Array:
    """``1 / qdot_max^2`` (n,): ``qd^T W qd`` is the sum of the squared limit usages; a joint
    without a limit (inf) gets 1e-6 of the least finite weight (it takes what the others
    cannot)."""
    lim = np.asarray(velocity_limits, dtype=float)
    if lim.ndim != 1 or not np.all(lim > 0.0):
        raise RobotError("velocity_limits", "must be a vector of positive speeds [rad/s]")
    w = 1.0 / np.square(lim)
    finite = w[w > 0.0]
    floor = 1e-6 * float(np.min(finite)) if len(finite) else 1.0
    return np.where(w > 0.0, w, floor)


@dataclass(frozen=True)
class PoseReach:
    """Outcome of :func:`pose_reach`.

    Attributes:
        ok: admissible (module docstring).
        constraint: ``""`` when ok, else the first check that failed: ``"joint_limits"``,
            ``"manipulability"``, ``"joint_velocity"``.
        q: the IK configuration (n,) (the last iterate when IK failed).
        sigma_min: the body Jacobian's smallest singular value there (nan without IK).
        velocity_usage: ``max |qd*_i| / qdot_max,i`` [-] (nan without IK).
    """

    ok: bool
    constraint: str
    q: Array
    sigma_min: float
    velocity_usage: float


def _target(robot: Robot, p: Array, z: Array, q_seed: Array) -> Array:
    R_seed = robot.fk(q_seed)[:3, :3]
    z_seed = R_seed[:, 2]
    axis = np.cross(z_seed, z)
    s, c = float(np.linalg.norm(axis)), float(np.clip(z_seed @ z, -1.0, 1.0))
    R_min = np.eye(3) if s < 1e-15 else np.asarray(pin.exp3(axis / s * math.atan2(s, c)))
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R_min @ R_seed, p
    return T


def pose_reach(
    robot: Robot,
    p_world: Any,
    z_world: Any,
    V_body: Any,
    q_seed: Any,
    sigma_min: float,
) -> PoseReach:
    """Whether the tool at ``p_world`` (3,) [m] with z-axis ``z_world`` (3,) and body twist
    ``V_body`` (6,) [m/s, rad/s] is admissible (module docstring), IK from ``q_seed`` (n,).

    Raises:
        RobotError: ``sigma_min`` negative.
    """
    if not sigma_min >= 0.0:
        raise RobotError("sigma_min", f"must be >= 0, got {sigma_min}")
    p = np.asarray(p_world, dtype=float)
    z = np.asarray(z_world, dtype=float)
    z = z / np.linalg.norm(z)
    q0 = np.asarray(q_seed, dtype=float)
    ik = inverse_kinematics(
        robot, _target(robot, p, z, q0), q0, tol_position=1e-6, tol_rotation=1e-5,
        max_iterations=100, restarts=2, stall_window=_STALL_WINDOW,
    )  # fmt: skip
    if not ik.converged:
        return PoseReach(False, "joint_limits", ik.q, math.nan, math.nan)
    J = robot.body_jacobian(ik.q)
    sigma = float(np.linalg.svd(J, compute_uv=False)[-1])
    lim = robot.velocity_limits
    qd = weighted_velocity(J, np.asarray(V_body, dtype=float), velocity_limit_weights(lim))
    usage = float(np.max(np.abs(qd) / lim))
    if sigma < sigma_min:
        return PoseReach(False, "manipulability", ik.q, sigma, usage)
    if usage > 1.0:
        return PoseReach(False, "joint_velocity", ik.q, sigma, usage)
    return PoseReach(True, "", ik.q, sigma, usage)
