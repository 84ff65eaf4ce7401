"""Residuals of a catch plan, recomputed from its sampled trajectory, and its success test.

Success is decided by residuals recomputed from the sampled plan, never by a solver flag:
boundary conditions at both ends, the ODE residuals of both parts on a fine grid, the
stationarity of J(t_f) (or the sign of dJ/dt_f at an active window end) and the natural
(free-yaw) boundary condition of the rotation. The ODE residuals are compiled
(:func:`._kernels.checks.translation_check`, :func:`._kernels.checks.rotation_check`) from
code that shares nothing with the solvers: the translation's basis from its definition, the
rotation's right-hand side written out with cross products (not the solver's bilinear table).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from tosscatch._validate import Array
from tosscatch.lie.fast import cross, quat_to_rotation
from tosscatch.planning.catch._kernels.checks import (
    dense_rotation,
    rotation_check,
    translation_check,
)
from tosscatch.planning.catch.problem import CatchProblem, FailedCheck
from tosscatch.planning.catch.translation import TranslationSolution

if TYPE_CHECKING:
    from tosscatch.planning.catch.plan import CatchPlan

__all__ = ["BC_TOL", "ODE_TOL", "STATIONARITY_TOL", "first_failure", "plan_residuals"]

BC_TOL = 1e-9
"""Boundary-condition tolerance [m, m/s, m/s^2, rad, rad/s, rad/s^2], times max(1, scale)."""
ODE_TOL = 1e-7
"""Relative ODE-residual tolerance on the sampling grid."""
STATIONARITY_TOL = 1e-6
"""Tolerance of |dJ/dt_f| t_f / J at an interior catch time (dimensionless)."""

_ROTATION_KEYS = (
    "bc0_R", "bc0_omega", "bc0_omega_dot", "bcf_normal", "bcf_omega", "bcf_omega_dot",
    "natural_yaw", "ode_rotation", "quaternion_norm",
)  # fmt: skip
_DENSE = np.linspace(0.0, 1.0, 8)  # sampling points per integration step


def plan_residuals(plan: CatchPlan) -> dict[str, float]:
    """Recompute the residuals of a plan from its sampled trajectory (see :func:`plan_catch`).

    A rotation without a trajectory (its integration failed) has nan rotation residuals.
    """
    problem, trans, rot = plan.problem, plan.translation, plan.rotation
    tool = problem.tool
    (alpha, beta), T = problem.weights, plan.t_f
    out: dict[str, float] = {}
    # -- translation: boundary conditions from the sampled polynomial/exponential form, and
    # the ODE residual -alpha p^(6) + beta p^(4) on 33 points (compiled, from the basis'
    # definition: independent of the solver's end-condition algebra)
    D0, DT, ode_translation = translation_check(
        trans.coefficients, T, trans.k, trans.regime, alpha, beta, 33
    )
    g = problem.catch_point(T)  # from the prediction's own methods, not the solver's constants
    out["bc0_p"] = _norm(D0[0] - tool.p)
    out["bc0_v"] = _norm(D0[1] - tool.v)
    out["bc0_a"] = _norm(D0[2] - tool.a)
    out["bcf_p"] = _norm(DT[0] - g)
    if problem.mode == "matched":  # the dough's point's velocity and acceleration
        out["bcf_v"] = _norm(DT[1] - problem.catch_velocity(T))
        out["bcf_a"] = _norm(DT[2] - problem.catch_acceleration(T))
    else:
        out["bcf_v"] = _norm(DT[1])
        out["bcf_a"] = _norm(DT[2])
    out["ode_translation"] = float(ode_translation)
    # -- free final time: dJ/dT by its closed form, and the window end conditions
    slope, cost = trans.slope, trans.cost
    if trans.active_bound == "fixed":  # a committed time: no free-time condition to meet
        out["stationarity"] = 0.0
    elif trans.active_bound == "":
        out["stationarity"] = abs(slope) * T / max(abs(cost), 1e-300)
    elif trans.active_bound == "lower":
        out["stationarity"] = 0.0 if slope >= 0.0 else abs(slope) * T / max(abs(cost), 1e-300)
    else:
        out["stationarity"] = 0.0 if slope <= 0.0 else abs(slope) * T / max(abs(cost), 1e-300)
    if rot is None:
        return out
    if not rot.has_trajectory:
        out.update(dict.fromkeys(_ROTATION_KEYS, math.nan))
        return out
    # -- rotation: the ends, then 8 points per step of the dense output
    C, t_steps = rot.coefficients, rot.t_steps
    X0, _ = dense_rotation(C, t_steps, 0.0)
    XT, dXT = dense_rotation(C, t_steps, T)
    R = (rot.R0 @ quat_to_rotation(X0[15:19]), rot.R0 @ quat_to_rotation(XT[15:19]))
    dR = (R[0] - tool.R).ravel()
    out["bc0_R"] = _norm(dR)  # Frobenius
    out["bc0_omega"] = _norm(X0[0:3] - tool.omega)
    out["bc0_omega_dot"] = _norm(X0[3:6] - tool.omega_dot)
    n = problem.flight.normal(T)
    z_tool = R[1][:, 2]
    out["bcf_normal"] = math.atan2(_norm(cross(z_tool, n)), float(z_tool @ n))
    if problem.mode == "matched":  # the dough's angular velocity (world), from the prediction
        flight = problem.flight
        out["bcf_omega"] = _norm(R[1] @ XT[0:3] - flight.R(T) @ flight.omega(T))
    else:
        out["bcf_omega"] = _norm(XT[0:3])
    out["bcf_omega_dot"] = _norm(XT[3:6])
    # natural condition: z(T) . e3 = 0 with z = -y' + alpha/2 a x b (y' from the dense output)
    a, b = XT[3:6], XT[6:9]
    z = -dXT[9:12] + 0.5 * alpha * cross(a, b)
    zs = max(_norm(z), _norm(rot.mu), _norm(dXT[9:12]))
    out["natural_yaw"] = abs(float(z[2])) / max(zs, 1e-300) if zs > 0.0 else 0.0
    # ODE residual of the dense output with the written-out right-hand side, per block
    # (w, a, b, y, m, q, J) relative to max(|X'|, |X| / T) of the block, and the quaternion
    # norm (compiled: :func:`._kernels.checks.rotation_check`)
    ode_rotation, quaternion_norm = rotation_check(C, t_steps, rot.h_steps, _DENSE, T, alpha, beta)
    out["ode_rotation"] = float(ode_rotation)
    out["quaternion_norm"] = float(quaternion_norm)
    return out


def _norm(x: Array) -> float:
    """Euclidean norm of a vector (np.linalg.norm's overhead is large at this size)."""
    return math.sqrt(float(x @ x))


def first_failure(
    res: Mapping[str, float], problem: CatchProblem, trans: TranslationSolution
) -> FailedCheck | None:
    """The first recomputed residual above its tolerance (scaled by the problem's size), or
    None when the plan is verified (the success test of :func:`.plan.plan_catch`)."""
    tool = problem.tool
    scale_p = max(1.0, _norm(tool.p), _norm(problem.catch_point(trans.t_f)))
    scale_v = max(1.0, _norm(tool.v), _norm(tool.a) * trans.t_f)
    scale_w = max(1.0, _norm(tool.omega), _norm(tool.omega_dot) * trans.t_f)
    if problem.mode == "matched":
        T = trans.t_f
        g1, g2 = problem.catch_velocity(T), problem.catch_acceleration(T)
        scale_v = max(scale_v, _norm(g1), _norm(g2) * T)
        scale_w = max(scale_w, _norm(problem.flight.omega(T)))
    limits = {
        "bc0_p": scale_p, "bcf_p": scale_p, "bc0_v": scale_v, "bcf_v": scale_v,
        "bc0_a": scale_v / trans.t_f, "bcf_a": scale_v / trans.t_f,
        "bc0_R": 1.0, "bcf_normal": 1.0, "bc0_omega": scale_w, "bcf_omega": scale_w,
        "bc0_omega_dot": scale_w / trans.t_f, "bcf_omega_dot": scale_w / trans.t_f,
    }  # fmt: skip
    tolerances = {key: BC_TOL * s for key, s in limits.items()}
    for key in ("ode_translation", "ode_rotation", "quaternion_norm", "natural_yaw"):
        tolerances[key] = ODE_TOL
    tolerances["stationarity"] = STATIONARITY_TOL
    for key, tol in tolerances.items():
        value = res.get(key, math.nan)
        if not value <= tol:
            return FailedCheck(
                key, value, tol, f"residual {key} = {value:.3g} above its tolerance {tol:.3g}"
            )
    return None
