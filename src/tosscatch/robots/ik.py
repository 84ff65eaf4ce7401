"""Damped least-squares inverse kinematics on SE(3).

Iteration (Levenberg-Marquardt on the body error, Murray-Li-Sastry conventions)::

    e   = log(g_st(q)^-1 T_target)^vee          body twist to the target, [v; w]
    dq  = J_b^T (J_b J_b^T + lambda^2 I)^-1 e     J_b the body Jacobian at q
    q  <- q + dq (step scaled down to at most ``max_step`` rad), clipped to the joint limits

Clipping can stall a descent against a limit far from any solution; then up to ``restarts``
more descents start from seeded random configurations inside the limits. With
``stall_window = w > 0`` a descent also stops once, in each of its last ``w`` iterations, the
limits clipped its step and its excess over the tolerances has not halved over them (one
pressed against a limit creeps along it; a descent that wanders far from the target without
touching a limit is left alone, it may still converge): it is reported as not converged, as
it would be after ``max_iterations``, at a fraction of the cost. Nothing assumes a
number of joints (6-DoF arms have one solution branch per start, redundant ones a family).

To first order ``g_st(q + dq) = g_st(q) exp(J_b dq)``, so a full-rank step with
``lambda -> 0`` removes the error ``e``. Success is decided from the position and rotation
residuals recomputed with a fresh forward kinematics call after the loop, not from the loop
exit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RobotError
from tosscatch.robots.robot import Robot

__all__ = ["IKResult", "inverse_kinematics"]


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`inverse_kinematics`.

    Attributes:
        q: final joint positions, shape (n,) [rad or m].
        status: ``"converged"`` when both residuals are within tolerance, else
            ``"max_iterations"`` (the budget spent, or every descent stalled).
        position_error: ``|p(q) - p_target|`` [m], recomputed after the loop.
        rotation_error: ``|log(R(q)^T R_target)|`` [rad], recomputed after the loop.
        iterations: iterations used, over every descent.
        restarts_used: random restarts made before the returned solution (0: from ``q0``).
    """

    q: Array
    status: Literal["converged", "max_iterations"]
    position_error: float
    rotation_error: float
    iterations: int
    restarts_used: int = 0

    @property
    def converged(self) -> bool:
        """Whether the residuals are within the requested tolerances."""
        return self.status == "converged"


_EYE6 = np.eye(6)
_UNBOUNDED_START = math.pi  # [rad] random restarts of unlimited joints: in [-pi, pi]


def _random_start(rng: np.random.Generator, lower: Array, upper: Array) -> Array:
    lo = np.where(np.isfinite(lower), lower, -_UNBOUNDED_START)
    hi = np.where(np.isfinite(upper), upper, _UNBOUNDED_START)
    return rng.uniform(lo, hi)


def _dls(
    robot: Robot, target: pin.SE3, q: Array,
    settings: tuple[int, float, float, int, float, float, int],
) -> tuple[Array, int, float]:  # fmt: skip
    """One damped least-squares descent (module docstring) from ``q``, inside the limits.

    Returns ``(q, iterations, excess)`` with ``excess`` the largest residual over its
    tolerance, relative (0 when both are within).
    """
    fid, tol_p, tol_r, max_iterations, lam, step_max, stall = settings
    lower, upper = robot.joint_limits
    model, data = robot.model, robot.data
    iterations = 0
    excess = math.inf
    history: list[float] = []  # the excess at every iteration (for the stall test)
    clipped = 0  # consecutive iterations whose step the limits clipped
    for iterations in range(1, max_iterations + 1):  # noqa: B007 - the count is reported
        pin.forwardKinematics(model, data, q)
        current = pin.updateFramePlacement(model, data, fid)
        p_err = float(np.linalg.norm(current.translation - target.translation))
        r_err = float(np.linalg.norm(pin.log3(current.rotation.T @ target.rotation)))
        excess = max(p_err / tol_p - 1.0, r_err / tol_r - 1.0, 0.0)
        if excess <= 0.0:
            break
        if stall > 0:
            history.append(excess)
            if clipped >= stall and excess > 0.5 * history[-1 - stall]:
                break  # pressed against a limit, not halved in ``stall`` iterations
        # Pinocchio's log6 is the fast path; tosscatch.lie.log_se3 validates and is slower.
        err = pin.log6(current.actInv(target)).vector  # body twist to the target, [v; w]
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL)
        dq = J.T @ np.linalg.solve(J @ J.T + lam**2 * _EYE6, err)
        largest = float(np.max(np.abs(dq)))
        if largest > step_max:
            dq *= step_max / largest
        q_free = q + dq
        q = np.clip(q_free, lower, upper)
        clipped = clipped + 1 if stall > 0 and not np.array_equal(q, q_free) else 0
    return q, iterations, excess


def inverse_kinematics(
    robot: Robot,
    T_target: Any,
    q0: Any,
    *,
    frame: str = "tool",
    tol_position: float = 1e-9,
    tol_rotation: float = 1e-9,
    max_iterations: int = 200,
    damping: float = 1e-4,
    max_step: float = 0.5,
    restarts: int = 16,
    seed: int = 0,
    stall_window: int = 0,
) -> IKResult:
    """Find ``q`` with ``fk(q, frame) = T_target`` by damped least squares from ``q0``.

    Args:
        robot: the robot.
        T_target: target pose of ``frame`` in the base frame, shape (4, 4).
        q0: initial guess, shape (n,); for a redundant arm the solution stays near it.
        frame: frame to place.
        tol_position: position tolerance [m], > 0.
        tol_rotation: rotation tolerance [rad], > 0.
        max_iterations: iteration budget, >= 1.
        damping: ``lambda`` [-], >= 0 (small: near-Newton steps; larger: robust near
            singularities).
        max_step: largest joint step per iteration (infinity norm) [rad], > 0.
        restarts: further descents, each from a seeded random configuration inside the
            limits (unlimited joints in [-pi, pi]), tried only while no earlier one converged;
            the best is returned.
        seed: seed of those starts (same inputs, same result).
        stall_window: iterations, each clipped by the limits, over which a descent must
            halve its excess over the tolerances or stop (module docstring), >= 0; 0 never
            stops early.

    Returns:
        An :class:`IKResult` (an unreachable target is ``"max_iterations"``, not an error).

    Raises:
        RobotError: naming the offending argument.
    """
    T_t = v.transform(T_target, "T_target", RobotError)
    q = v.vector(q0, robot.n, "q0", RobotError)
    fid = robot.frame_id(frame)
    tol_p = v.positive(tol_position, "tol_position", RobotError)
    tol_r = v.positive(tol_rotation, "tol_rotation", RobotError)
    lam = v.nonnegative(damping, "damping", RobotError)
    step_max = v.positive(max_step, "max_step", RobotError)
    if (
        isinstance(max_iterations, bool)
        or not isinstance(max_iterations, int)
        or max_iterations < 1
    ):
        raise RobotError("max_iterations", f"must be an integer >= 1, got {max_iterations!r}")
    lower, upper = robot.joint_limits
    if isinstance(restarts, bool) or not isinstance(restarts, int) or restarts < 0:
        raise RobotError("restarts", f"must be an integer >= 0, got {restarts!r}")
    if isinstance(stall_window, bool) or not isinstance(stall_window, int) or stall_window < 0:
        raise RobotError("stall_window", f"must be an integer >= 0, got {stall_window!r}")
    target = pin.SE3(T_t[:3, :3], T_t[:3, 3])
    settings = (fid, tol_p, tol_r, max_iterations, lam, step_max, stall_window)
    rng = np.random.default_rng(seed)
    best: tuple[float, Array, int] | None = None
    iterations = 0
    for attempt in range(restarts + 1):
        start = q if attempt == 0 else _random_start(rng, lower, upper)
        q_try, used, err = _dls(robot, target, np.clip(start, lower, upper), settings)
        iterations += used
        if best is None or err < best[0]:
            best = (err, q_try, attempt)
        if err <= 0.0:  # both residuals within tolerance
            break
    assert best is not None  # at least one attempt
    q = best[1]
    T_final = robot.fk(q, frame)
    p_err = float(np.linalg.norm(T_final[:3, 3] - T_t[:3, 3]))
    r_err = float(np.linalg.norm(pin.log3(T_final[:3, :3].T @ T_t[:3, :3])))
    ok = p_err <= tol_p and r_err <= tol_r
    return IKResult(
        q=q,
        status="converged" if ok else "max_iterations",
        position_error=p_err,
        rotation_error=r_err,
        iterations=iterations,
        restarts_used=best[2],
    )
