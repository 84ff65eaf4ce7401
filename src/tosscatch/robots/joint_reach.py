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

The catch window checks some hundred poses per plan, so the whole check (the target, the
descents of :func:`~tosscatch.robots.inverse_kinematics` from the seed and its seeded
restarts, the residuals, the smallest singular value and the weighted velocity) is one
compiled call on the arm's chain (:func:`_reach_chain`); ``compiled=False`` is the reference
on Pinocchio and NumPy around the same descent. The two agree to rounding.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numba import njit

from tosscatch._validate import Array
from tosscatch.errors import RobotError
from tosscatch.robots.chain import tool_kinematics_into, weighted_velocity_into
from tosscatch.robots.ik import _body_error, _dls_chain, _random_start, inverse_kinematics
from tosscatch.robots.robot import Robot

__all__ = [
    "PoseReach",
    "ReachArrays",
    "pose_reach",
    "velocity_limit_weights",
    "weighted_velocity",
]

_E3 = np.array([0.0, 0.0, 1.0])
_STALL_WINDOW = 10
"""A descent that has not halved its excess in 10 iterations stops (``inverse_kinematics``'s
``stall_window``): the catch window's unreachable samples are most of its IK cost, and its
reachable ones converge from the neighbouring sample's solution in at most 4 iterations on
the default run."""
_TOL_P, _TOL_R = 1e-6, 1e-5  # [m], [rad] the IK's tolerances
_MAX_ITERATIONS, _RESTARTS, _SEED = 100, 2, 0  # the IK's budget, restarts and their seed
_DAMPING, _MAX_STEP = 1e-4, 0.5  # [-], [rad] inverse_kinematics' defaults
_PARALLEL = 1e-15  # [-] |z_seed x z| below which the seed's z-axis already is z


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
    R_min = np.eye(3) if s < _PARALLEL else np.asarray(pin.exp3(axis / s * math.atan2(s, c)))
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R_min @ R_seed, p
    return T


@njit(cache=True)
def _target_chain(g_seed: Array, p: Array, z: Array, T: Array) -> None:
    """:func:`_target` from the seed's tool pose ``g_seed`` into ``T`` (4, 4): Rodrigues'
    formula about the unit axis ``z_seed x z / s`` by ``atan2(s, c)``."""
    zs0, zs1, zs2 = g_seed[0, 2], g_seed[1, 2], g_seed[2, 2]
    a0, a1, a2 = zs1 * z[2] - zs2 * z[1], zs2 * z[0] - zs0 * z[2], zs0 * z[1] - zs1 * z[0]
    s = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    c = min(max(zs0 * z[0] + zs1 * z[1] + zs2 * z[2], -1.0), 1.0)
    R = np.eye(3)
    if s >= _PARALLEL:
        k0, k1, k2 = a0 / s, a1 / s, a2 / s
        theta = math.atan2(s, c)
        sn, vs = math.sin(theta), 2.0 * math.sin(0.5 * theta) ** 2  # 1 - cos, no cancellation
        R[0, 0] = 1.0 - vs * (k1 * k1 + k2 * k2)
        R[1, 1] = 1.0 - vs * (k0 * k0 + k2 * k2)
        R[2, 2] = 1.0 - vs * (k0 * k0 + k1 * k1)
        R[0, 1], R[1, 0] = -sn * k2 + vs * k0 * k1, sn * k2 + vs * k0 * k1
        R[0, 2], R[2, 0] = sn * k1 + vs * k0 * k2, -sn * k1 + vs * k0 * k2
        R[1, 2], R[2, 1] = -sn * k0 + vs * k1 * k2, sn * k0 + vs * k1 * k2
    for a in range(3):
        for b in range(3):
            T[a, b] = R[a, 0] * g_seed[0, b] + R[a, 1] * g_seed[1, b] + R[a, 2] * g_seed[2, b]
        T[a, 3], T[3, a] = p[a], 0.0
    T[3, 3] = 1.0


@njit(cache=True)
def _usage_chain(J: Array, V: Array, W_inv: Array, limits: Array) -> float:
    """``max |qd*_i| / qdot_max,i`` of :func:`weighted_velocity` (inf, inadmissible: a zero
    pivot, where NumPy's solve would raise)."""
    X, qd = np.empty((6, 1)), np.empty(J.shape[1])
    for a in range(6):
        X[a, 0] = V[a]
    if not weighted_velocity_into(J, W_inv, X, qd):
        return math.inf
    usage = 0.0
    for k in range(qd.shape[0]):
        usage = max(usage, abs(qd[k]) / limits[k])
    return usage


@njit(cache=True)
def _reach_chain(
    placements: Array, axes: Array, revolute: Array, mass: Array, com: Array,
    inertia: Array, tool: Array, support: int, gravity: Array, lower: Array, upper: Array,
    starts: Array, p: Array, z: Array, V: Array, q_seed: Array, W_inv: Array,
    limits: Array, stall: int,
) -> tuple[Array, bool, float, float]:  # fmt: skip
    """:func:`pose_reach` as one call, the chain's arrays first (``Chain.arrays()``):
    ``(q, converged, sigma_min, usage)`` (the last two nan when the IK did not converge),
    the descents from ``q_seed`` then ``starts`` (k, n), clipped to the limits."""
    n = q_seed.shape[0]
    T, S, E = np.empty((n, 4, 4)), np.empty((n, 6)), np.empty((2, 4, 4))
    g, J, target = np.empty((4, 4)), np.empty((6, n)), np.empty((4, 4))
    tool_kinematics_into(placements, axes, revolute, tool, support, q_seed, T, S, E, g, J)
    _target_chain(g, p, z, target)
    best_q, best_err = q_seed, math.inf
    for attempt in range(starts.shape[0] + 1):
        start = np.minimum(
            np.maximum(q_seed if attempt == 0 else starts[attempt - 1], lower), upper
        )
        q, _, err = _dls_chain(
            placements, axes, revolute, mass, com, inertia, tool, support, gravity, lower,
            upper, target, start, _TOL_P, _TOL_R, _MAX_ITERATIONS, _DAMPING, _MAX_STEP, stall,
        )  # fmt: skip
        if attempt == 0 or err < best_err:
            best_q, best_err = q, err
        if err <= 0.0:
            break
    tool_kinematics_into(placements, axes, revolute, tool, support, best_q, T, S, E, g, J)
    p_err, r_err = _body_error(g, target, np.empty((3, 3)), np.empty(3))
    if not (p_err <= _TOL_P and r_err <= _TOL_R):
        return best_q, False, math.nan, math.nan
    sigma = np.linalg.svd(J)[1][-1]
    return best_q, True, sigma, _usage_chain(J, V, W_inv, limits)


@functools.lru_cache(maxsize=16)
def _restart_starts(lower: bytes, upper: bytes) -> Array:
    """The IK's seeded random restarts (:func:`~tosscatch.robots.inverse_kinematics` with
    ``seed`` :data:`_SEED`), (restarts, n), for the limits ``(lower, upper)`` (their bytes)."""
    lo, hi = np.frombuffer(lower), np.frombuffer(upper)
    rng = np.random.default_rng(_SEED)
    return np.array([_random_start(rng, lo, hi) for _ in range(_RESTARTS)])


def _pose_reach_reference(
    robot: Robot, p: Array, z: Array, V: Array, q0: Array
) -> tuple[Array, bool, float, float]:
    """``(q, converged, sigma_min, usage)`` of :func:`_reach_chain` on Pinocchio and NumPy."""
    ik = inverse_kinematics(
        robot, _target(robot, p, z, q0), q0, tol_position=_TOL_P, tol_rotation=_TOL_R,
        max_iterations=_MAX_ITERATIONS, restarts=_RESTARTS, seed=_SEED,
        stall_window=_STALL_WINDOW,
    )  # fmt: skip
    if not ik.converged:
        return ik.q, False, math.nan, math.nan
    J = robot.body_jacobian(ik.q)
    sigma = float(np.linalg.svd(J, compute_uv=False)[-1])
    lim = robot.velocity_limits
    qd = weighted_velocity(J, V, velocity_limit_weights(lim))
    return ik.q, True, sigma, float(np.max(np.abs(qd) / lim))


@dataclass(frozen=True)
class ReachArrays:
    """The robot's arrays :func:`pose_reach`'s compiled check reads, gathered once
    (:meth:`of`) for a caller that checks many poses of one robot (the catch window).

    Attributes:
        chain: ``Chain.arrays()``. lower, upper: the joint position limits (n,).
        starts: the IK's seeded restarts (k, n). W_inv: ``1 / velocity_limit_weights`` (n,).
        velocity_limits: (n,) [rad/s].
    """

    chain: tuple[Array, Array, Array, Array, Array, Array, Array, int, Array]
    lower: Array
    upper: Array
    starts: Array
    W_inv: Array
    velocity_limits: Array

    @staticmethod
    def of(robot: Robot) -> ReachArrays:
        """The arrays of ``robot`` as they are now."""
        lower, upper = robot.joint_limits
        lim = robot.velocity_limits
        return ReachArrays(
            robot.chain.arrays(), lower, upper, _restart_starts(lower.tobytes(), upper.tobytes()),
            1.0 / velocity_limit_weights(lim), lim,
        )  # fmt: skip


def pose_reach(
    robot: Robot,
    p_world: Any,
    z_world: Any,
    V_body: Any,
    q_seed: Any,
    sigma_min: float,
    *,
    compiled: bool = True,
    arrays: ReachArrays | None = None,
) -> PoseReach:
    """Whether the tool at ``p_world`` (3,) [m] with z-axis ``z_world`` (3,) and body twist
    ``V_body`` (6,) [m/s, rad/s] is admissible (module docstring), IK from ``q_seed`` (n,);
    ``compiled`` False: the Pinocchio reference (module docstring). ``arrays``: the robot's
    :class:`ReachArrays` when the caller holds them (else gathered here).

    Raises:
        RobotError: ``sigma_min`` negative.
    """
    if not sigma_min >= 0.0:
        raise RobotError("sigma_min", f"must be >= 0, got {sigma_min}")
    p = np.array(p_world, dtype=float)  # copies: the kernel reads contiguous arrays
    z = np.asarray(z_world, dtype=float)
    z = z / np.linalg.norm(z)
    q0 = np.array(q_seed, dtype=float)
    V = np.array(V_body, dtype=float)
    if compiled:
        a = ReachArrays.of(robot) if arrays is None else arrays
        q, converged, sigma, usage = _reach_chain(
            *a.chain, a.lower, a.upper, a.starts, p, z, V, q0, a.W_inv, a.velocity_limits,
            _STALL_WINDOW,
        )  # fmt: skip
    else:
        q, converged, sigma, usage = _pose_reach_reference(robot, p, z, V, q0)
    if not converged:
        return PoseReach(False, "joint_limits", q, math.nan, math.nan)
    if sigma < sigma_min:
        return PoseReach(False, "manipulability", q, sigma, usage)
    if usage > 1.0:
        return PoseReach(False, "joint_velocity", q, sigma, usage)
    return PoseReach(True, "", q, sigma, usage)
