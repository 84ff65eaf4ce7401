r"""Single shooting for the rotational catch plan: the shooting map, its initial guess, Newton.

The unknowns are ``b(0)``, ``y(0)`` and ``m(0)`` in the plane normal to ``q0 = R0^T n`` (8
numbers); the end conditions ``w(T) = a(T) = 0`` and the two tangential components of
``R(T) e3 - n`` are 8 equations (see :mod:`.rotation`). One evaluation of the map is one
compiled integration of the dual state (:func:`._kernels.rotation.shoot_rotation`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.lie.fast import cross
from tosscatch.planning.catch._kernels.rotation import (
    fill_cost_row,
    linear_guess,
    newton_rotation,
    shoot_rotation,
)
from tosscatch.planning.catch.problem import frozen_record
from tosscatch.planning.catch.rotation_problem import RotationProblem
from tosscatch.planning.catch.rotation_system import (
    _DUAL_ORDER,
    _EPS,
    _J,
    _MAX_STEPS,
    _ORDER,
    Recursion,
    recursion_table,
)
from tosscatch.planning.catch.translation import X_SWITCH

__all__ = [
    "Evaluation",
    "ShootingProblem",
    "Trajectory",
    "cost_coefficients",
    "evaluate",
    "initial_guess",
    "newton",
    "rebase",
    "setup_problem",
    "shooting_problem",
]

_E3 = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class ShootingProblem:
    R0: Array
    w0: Array
    dw0: Array
    n: Array  # target normal, world
    T: float
    alpha: float
    beta: float
    q0: Array  # R0^T n
    e1: Array  # orthonormal basis of the plane normal to q0 (body frame at t = 0)
    e2: Array
    rec: Recursion
    w_end: Array  # end angular velocity (omega_end_xy, omega_end_z), body


@dataclass(frozen=True)
class Trajectory:
    t: Array  # step starts (S,)
    h: Array  # step lengths (S,)
    C: Array  # Taylor coefficients (S, ORDER + 1, 20) of the nominal (real) solution
    X_end: Array  # (20, K)


def cost_coefficients(P: ShootingProblem, traj: Trajectory) -> float:
    """Fill the cost row ``J' = alpha |b|^2 + beta |a|^2`` of the kept coefficients; J(T).

    The same truncated Cauchy product the recursion would form (so the dense output of J is
    unchanged), compiled (:func:`._kernels.fill_cost_row`).
    """
    return float(fill_cost_row(traj.C, traj.h, float(P.alpha), float(P.beta), 3, 6, _J))


@dataclass(frozen=True)
class Evaluation:
    F: Array  # scaled end residual (8,)
    jacobian: Array | None  # dF/du (8, 8), None for a residual-only evaluation
    traj: Trajectory  # u's trajectory (its dense output)
    eps: float  # step tolerance used
    residual: float  # max |F|


def evaluate(P: ShootingProblem, u: Array, eps: float, jacobian: bool) -> Evaluation | None:
    """F(u) and, if asked, dF/du from one integration of the dual state (the derivatives along
    the 8 unknowns, at Taylor order ``_DUAL_ORDER``); None when the integration fails.

    F are the scaled end conditions ``T w(T), T^2 a(T)`` and the tangential parts of ``R(T) e3
    - n`` in the stereographic chart from ``-q0`` (zero only at ``z = q0``: the tangential
    components alone also vanish at the anti-aligned ``z = -q0``, a spurious root). The end map
    is analytic: its derivative is taken in forward mode (exact to rounding; checked against
    the complex step in the tests). Initial state, integration and end map are one compiled
    call (:func:`._kernels.rotation.shoot_rotation`).
    """
    rec = P.rec
    steps, ts, hs, Cs, X, F, J = shoot_rotation(
        np.ascontiguousarray(u, dtype=float), P.w0, P.dw0, P.q0, P.e1, P.e2, P.w_end,
        float(P.T), float(eps),
        jacobian, _ORDER, _MAX_STEPS, rec.quad, rec.quad_coef, rec.lin, rec.lin_coef,
        _DUAL_ORDER,
    )  # fmt: skip
    if steps == 0:
        return None
    residual = float(np.max(np.abs(F)))
    return Evaluation(F, J if jacobian else None, Trajectory(ts, hs, Cs, X), eps, residual)


def initial_guess(P: ShootingProblem) -> Array:
    """Unknowns from the linearised problem (the translation's closed form per axis of the
    rotation vector), compiled (:func:`._kernels.rotation.linear_guess`)."""
    return linear_guess(
        P.q0, P.w0, P.dw0, P.e1, P.e2, float(P.T), float(P.alpha), float(P.beta), X_SWITCH,
        float(P.w_end[2]),
    )  # fmt: skip


def setup_problem(problem: RotationProblem, e1: Array | None = None) -> ShootingProblem:
    """The problem with its plane basis (e1, e2) normal to ``q0 = R0^T n``; ``e1`` may be
    given (a unit vector normal to q0), so that a family of problems keeps a smooth basis."""
    w_end = np.array([problem.omega_end_xy[0], problem.omega_end_xy[1], problem.omega_end_z])
    return shooting_problem(
        problem.R0, problem.omega0, problem.omega_dot0, problem.n, problem.T, problem.alpha,
        problem.beta, w_end, e1,
    )  # fmt: skip


def shooting_problem(
    R0: Array, w0: Array, dw0: Array, n: Array, T: float, alpha: float, beta: float,
    w_end: Array, e1: Array | None = None,
) -> ShootingProblem:  # fmt: skip
    """:func:`setup_problem` from the fields of a :class:`RotationProblem` (float arrays of
    its shapes, ``w_end = (omega_end_xy, omega_end_z)``), unchecked: for a problem the planner
    derives itself (the remainder of a plan, :func:`.rotation.shifted_unknowns`)."""
    q0 = R0.T @ n
    q0 = q0 / math.sqrt(float(q0 @ q0))
    if e1 is None:
        helper = _E3 if abs(q0[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        e1 = cross(q0, helper)
        e1 /= math.sqrt(float(e1 @ e1))
    e2 = cross(q0, e1)
    rec = recursion_table(float(alpha), float(beta))
    # fresh contiguous float arrays: the compiled kernels take one array type (no read-only
    # or strided variants to compile)
    w0 = np.array(w0, dtype=float)
    dw0 = np.array(dw0, dtype=float)
    return frozen_record(ShootingProblem, {
        "R0": R0, "w0": w0, "dw0": dw0, "n": n, "T": T, "alpha": alpha, "beta": beta,
        "q0": q0, "e1": e1, "e2": e2, "rec": rec, "w_end": w_end,
    })  # fmt: skip


def rebase(u: Array, P: ShootingProblem, Q: ShootingProblem) -> Array:
    """Unknowns of problem P expressed in the (e1, e2) plane basis of problem Q."""
    m = u[6] * P.e1 + u[7] * P.e2
    return np.concatenate([u[:6], [Q.e1 @ m, Q.e2 @ m]])


# step tolerance where the residual is expected above 1e-3 (inexact Newton): it leaves an
# error of about 1e-8 in F (7e-9 from the benchmark plan's linearised guess, 3 steps where 1e-9
# takes 4 and 1e-12 takes 5, the same Newton step to 2e-5)
_EPS_LOOSE = 1e-8
_LOOSE_FLOOR = 1e-6  # a loose evaluation's residual below this is evaluated again in full
_STALL_TOL = 1e-9  # a Newton iteration stalled below this x min(1, T) has converged
_STAGNATION = 5  # iterations that must together halve the residual, else Newton gives up


def newton(
    P: ShootingProblem, u: Array, tol: float, max_iter: int, cold: bool = True,
    chord_first: bool = False,
) -> tuple[Array, str, int, float, Trajectory | None]:  # fmt: skip
    """Damped Newton on the end residual; (u, status, iterations, residual, trajectory of u).

    Inexact Newton, to integrate less:

    - an evaluation whose residual is expected above 1e-3 (the first from the linearised
      guess, ``cold``; then from the observed quadratic rate ``res_new ~ c res^2``) uses a
      looser step tolerance: its error only has to be small against that residual;
    - where a Newton step is expected to land below 1e-6, the trials are residual-only (real)
      integrations, under half the cost of the dual one, and the next steps are chord steps
      with that Jacobian while each contracts the residual at least a hundredfold (at that
      distance a Jacobian from a point 1e-6 away is accurate to about 1e-6);
    - otherwise (a chord step that contracts less, a residual-only point after backtracking)
      the Jacobian is evaluated afresh.

    Convergence is declared only on a full-accuracy evaluation. The backtracking trials after
    a rejected full step are residual-only.

    ``chord_first`` (a warm start from a previous plan's solution): the first step's trial is
    residual-only, as a step expected to land below 1e-6 is, and a trial that contracts the
    residual a hundredfold keeps that Jacobian for chord steps: a warm start is meant to be
    that close. A start farther out costs one real integration more than without it (the
    Jacobian is then evaluated afresh at the accepted point, as above). Its first evaluation
    is in full: an exact warm start (the remainder of the previous plan) converges on it.

    A loose evaluation whose residual lands below ``_LOOSE_FLOOR`` (within reach of its
    error) is evaluated again in full before it steps or converges.

    The iteration is one compiled call (:func:`._kernels.rotation.newton_rotation`; its
    Newton step by Gaussian elimination with partial pivoting, LAPACK's dgesv algorithm).
    """
    rec = P.rec
    u, ok, it, res, steps, ts, hs, Cs, X, _ = newton_rotation(
        np.ascontiguousarray(u, dtype=float), P.w0, P.dw0, P.q0, P.e1, P.e2, P.w_end,
        float(P.T), float(tol), int(max_iter), bool(cold), bool(chord_first), _EPS,
        _EPS_LOOSE, _LOOSE_FLOOR, _STALL_TOL, _STAGNATION, _ORDER, _MAX_STEPS, rec.quad,
        rec.quad_coef, rec.lin, rec.lin_coef, _DUAL_ORDER,
    )  # fmt: skip
    traj = Trajectory(ts, hs, Cs, X) if steps > 0 else None
    return u, "ok" if ok else "solver_failed", it, res, traj
