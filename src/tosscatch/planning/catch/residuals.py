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
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from tosscatch._validate import Array
from tosscatch.planning.catch._kernels.checks import rotation_residuals, translation_residuals
from tosscatch.planning.catch.problem import CatchProblem, FailedCheck
from tosscatch.planning.catch.translation import TranslationSolution

if TYPE_CHECKING:
    from tosscatch.planning.catch.plan import CatchPlan
    from tosscatch.planning.catch.rotation import RotationSolution

__all__ = [
    "BC_TOL",
    "ODE_TOL",
    "STATIONARITY_TOL",
    "EndTarget",
    "end_target",
    "first_failure",
    "plan_residuals",
    "solution_residuals",
]

BC_TOL = 1e-9
"""Boundary-condition tolerance [m, m/s, m/s^2, rad, rad/s, rad/s^2], times max(1, scale)."""
ODE_TOL = 1e-7
"""Relative ODE-residual tolerance on the sampling grid."""
STATIONARITY_TOL = 1e-6
"""Tolerance of |dJ/dt_f| t_f / J at an interior catch time (dimensionless)."""

_TRANSLATION_KEYS = ("bc0_p", "bc0_v", "bc0_a", "bcf_p", "bcf_v", "bcf_a", "ode_translation")
_ROTATION_KEYS = (
    "bc0_R", "bc0_omega", "bc0_omega_dot", "bcf_normal", "bcf_omega", "bcf_omega_dot",
    "natural_yaw", "ode_rotation", "quaternion_norm",
)  # fmt: skip
_DENSE = np.linspace(0.0, 1.0, 8)  # sampling points per integration step


class EndTarget(NamedTuple):
    """What a plan must meet at its catch time T, from the prediction's own methods (not the
    solver's constants), computed once for the residuals and their tolerances.

    Attributes:
        g: the catch point g(T) (3,) [m], world.
        dg, ddg: the tool's required velocity [m/s] and acceleration [m/s^2] at T (3,):
            the catch point's in ``matched`` mode, zero in ``stop`` mode.
        n: the dough's normal at T (3,), world.
        omega_body: the dough's angular velocity at T (3,) [rad/s], body.
        omega_world: the tool's required angular velocity at T (3,) [rad/s], world: the
            dough's in ``matched`` mode, zero in ``stop`` mode.
    """

    g: Array
    dg: Array
    ddg: Array
    n: Array
    omega_body: Array
    omega_world: Array


def end_target(problem: CatchProblem, T: float, n: Array | None = None) -> EndTarget:
    """The :class:`EndTarget` of ``problem`` at the catch time T [s]; ``n``: the dough's normal
    at T when the caller has it (``problem.flight.normal(T)``)."""
    flight = problem.flight
    n = flight.normal(T) if n is None else n
    g = flight.p(T) - problem.l_h * n  # problem.catch_point, sharing n
    omega = flight.omega(T)
    if problem.mode == "matched":
        return EndTarget(
            g, problem.catch_velocity(T), problem.catch_acceleration(T), n, omega,
            flight.R(T) @ omega,
        )  # fmt: skip
    zero = np.zeros(3)
    return EndTarget(g, zero, zero, n, omega, zero)


def plan_residuals(plan: CatchPlan, end: EndTarget | None = None) -> dict[str, float]:
    """Recompute the residuals of a plan from its sampled trajectory (see :func:`plan_catch`).

    ``end``: :func:`end_target` at the plan's t_f when the caller has it. A rotation without
    a trajectory (its integration failed) has nan rotation residuals.
    """
    problem = plan.problem
    e = end_target(problem, plan.t_f) if end is None else end
    return solution_residuals(problem, plan.translation, plan.rotation, e)


def solution_residuals(
    problem: CatchProblem,
    trans: TranslationSolution,
    rot: RotationSolution | None,
    end: EndTarget,
) -> dict[str, float]:
    """:func:`plan_residuals` of the plan of ``problem`` made of ``trans`` and ``rot`` (before
    the plan itself is assembled); ``end``: :func:`end_target` at ``trans.t_f``."""
    tool = problem.tool
    (alpha, beta), T, e = problem.weights, trans.t_f, end
    # -- translation: boundary conditions from the sampled polynomial/exponential form, and
    # the ODE residual -alpha p^(6) + beta p^(4) on 33 points (compiled, from the basis'
    # definition: independent of the solver's end-condition algebra)
    ends = np.concatenate([tool.p, tool.v, tool.a, e.g, e.dg, e.ddg])
    values = translation_residuals(
        trans.coefficients, T, trans.k, trans.regime, alpha, beta, 33, ends
    ).tolist()
    out = dict(zip(_TRANSLATION_KEYS, values, strict=True))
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
    # -- rotation (compiled: :func:`._kernels.checks.rotation_residuals`): the ends from the
    # dense output; the natural condition z(T) . e3 = 0 with z = -y' + alpha/2 a x b; the ODE
    # residual of the dense output on 8 points per step with the written-out right-hand side,
    # per block (w, a, b, y, m, q, J) relative to max(|X'|, |X| / T) of the block; the
    # quaternion norm
    ref = np.concatenate(
        [rot.R0.ravel(), tool.R.ravel(), tool.omega, tool.omega_dot, e.n, e.omega_world, rot.mu]
    )
    values = rotation_residuals(
        rot.coefficients, rot.t_steps, rot.h_steps, _DENSE, T, alpha, beta, ref,
        problem.mode == "matched",
    ).tolist()  # fmt: skip
    out.update(zip(_ROTATION_KEYS, values, strict=True))
    return out


def _norm(x: Array) -> float:
    """Euclidean norm of a vector (np.linalg.norm's overhead is large at this size)."""
    return math.sqrt(float(x @ x))


def scales(problem: CatchProblem, T: float, e: EndTarget) -> tuple[float, float, float]:
    """The problem's sizes of position [m], velocity [m/s] and angular velocity [rad/s] (at
    least 1) that scale the boundary-condition tolerances of :func:`first_failure`."""
    tool = problem.tool
    scale_p = max(1.0, _norm(tool.p), _norm(e.g))
    scale_v = max(1.0, _norm(tool.v), _norm(tool.a) * T)
    scale_w = max(1.0, _norm(tool.omega), _norm(tool.omega_dot) * T)
    if problem.mode == "matched":
        scale_v = max(scale_v, _norm(e.dg), _norm(e.ddg) * T)
        scale_w = max(scale_w, _norm(e.omega_body))
    return scale_p, scale_v, scale_w


def first_failure(
    res: Mapping[str, float],
    problem: CatchProblem,
    trans: TranslationSolution,
    end: EndTarget | None = None,
) -> FailedCheck | None:
    """The first recomputed residual above its tolerance (scaled by the problem's size), or
    None when the plan is verified (the success test of :func:`.plan.plan_catch`); ``end``:
    :func:`end_target` at t_f when the caller has it."""
    T = trans.t_f
    e = end_target(problem, T) if end is None else end
    scale_p, scale_v, scale_w = scales(problem, T, e)
    # (key, tolerance) in the order the checks are reported: the boundary conditions scaled by
    # the problem's size, then the relative residuals
    tp, tv, tw = BC_TOL * scale_p, BC_TOL * scale_v, BC_TOL * scale_w
    ta, tdw = BC_TOL * (scale_v / T), BC_TOL * (scale_w / T)
    tolerances = (
        ("bc0_p", tp), ("bcf_p", tp), ("bc0_v", tv), ("bcf_v", tv), ("bc0_a", ta),
        ("bcf_a", ta), ("bc0_R", BC_TOL), ("bcf_normal", BC_TOL), ("bc0_omega", tw),
        ("bcf_omega", tw), ("bc0_omega_dot", tdw), ("bcf_omega_dot", tdw),
        ("ode_translation", ODE_TOL), ("ode_rotation", ODE_TOL), ("quaternion_norm", ODE_TOL),
        ("natural_yaw", ODE_TOL), ("stationarity", STATIONARITY_TOL),
    )  # fmt: skip
    for key, tol in tolerances:
        value = res.get(key, math.nan)
        if not value <= tol:
            return FailedCheck(
                key, value, tol, f"residual {key} = {value:.3g} above its tolerance {tol:.3g}"
            )
    return None
