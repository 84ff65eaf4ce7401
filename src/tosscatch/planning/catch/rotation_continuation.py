r"""Continuation for the rotational catch plan, where Newton from the linearised guess fails.

Natural continuation in lambda along a family of problems whose lambda -> 0 member has an
exact guess (:data:`FAMILIES`), and pseudo-arclength continuation through the folds where the
natural one stops (see :mod:`.rotation`, "Robustness").
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable

import numpy as np

from tosscatch._validate import Array
from tosscatch.lie.fast import cross
from tosscatch.planning.catch.rotation_problem import RotationProblem
from tosscatch.planning.catch.rotation_shooting import (
    ShootingProblem,
    Trajectory,
    evaluate,
    initial_guess,
    newton,
    rebase,
    setup_problem,
)
from tosscatch.planning.catch.rotation_system import _EPS

__all__ = ["FAMILIES", "continuation"]

logger = logging.getLogger(__name__)

_E3 = np.array([0.0, 0.0, 1.0])


_LAMBDA_STEP = 0.25  # first continuation step
_LAMBDA_MIN_STEP = 1.0 / 1024.0  # smallest step before the continuation gives up
_CONTINUATION_ITER = 12  # Newton iterations per continuation step


def continuation(
    P: ShootingProblem, tol: float
) -> tuple[Array, str, int, float, Trajectory | None, str]:
    """Solve P by natural continuation along :data:`FAMILIES` in turn until one reaches P,
    and by pseudo-arclength continuation (:func:`_arclength`) on the same families where
    they all meet a fold.
    Returns ``(u, status, iterations, residual, trajectory, stage)``, stage
    ``"continuation"`` or ``"arclength"``."""
    total = 0
    for family in FAMILIES:
        u, status, it, res, traj = _continue(P, tol, family)
        total += it
        if status == "ok":
            return u, status, total, res, traj, "continuation"
    logger.debug("rotation: natural continuation met a fold, following the branch")
    for family in FAMILIES:
        u, status, it, res, traj = _arclength(P, tol, family)
        total += it
        if status == "ok":
            break
    return u, status, total, res, traj, "arclength"


FAMILIES = ("rates_and_tilt", "rates")
"""Continuation paths, tried in turn (a path can meet a fold, where its branch of solutions
turns back before lambda = 1: another path usually avoids it). At lambda -> 0:
``"rates_and_tilt"`` the trivial problem (rates and alignment angle scaled by lambda);
``"rates"`` the full tilt at rest, a rotation about one fixed axis whose linearised guess
is exact (w stays parallel to it, every cross product vanishes), then the rates scaled by
lambda."""


def _family(P: ShootingProblem, family: str) -> Callable[[float], ShootingProblem]:
    """The members ``lambda -> problem`` of a continuation family of P (:data:`FAMILIES`),
    with a plane basis that is smooth in lambda (for ``"rates_and_tilt"`` e1 is the fixed
    axis about which the target normal turns; for ``"rates"`` the normal is fixed)."""
    c = float(np.clip(P.q0[2], -1.0, 1.0))
    axis = cross(_E3, P.q0)
    s = math.sqrt(float(axis @ axis))
    axis = axis / s if s > 1e-12 else np.array([1.0, 0.0, 0.0])
    angle = math.atan2(s, c)

    def member(lam: float) -> ShootingProblem:
        if family == "rates":
            w_end = lam * float(P.w_end[2])
            rates = RotationProblem(
                P.R0, lam * P.w0, lam * P.dw0, P.n, P.T, P.alpha, P.beta, w_end, lam * P.w_end[:2]
            )  # fmt: skip
            return setup_problem(rates, P.e1)
        n_lam = P.R0 @ _rodrigues(axis, lam * angle, _E3)
        w_end = lam * float(P.w_end[2])
        tilt = RotationProblem(
            P.R0, lam * P.w0, lam * P.dw0, n_lam, P.T, P.alpha, P.beta, w_end, lam * P.w_end[:2]
        )  # fmt: skip
        return setup_problem(tilt, axis)

    return member


def _continue(
    P: ShootingProblem, tol: float, family: str
) -> tuple[Array, str, int, float, Trajectory | None]:
    """Solve P by continuation on a family lambda in (0, 1] (see :data:`FAMILIES`).

    Steps adapt: a step whose Newton iteration fails is halved (down to
    ``_LAMBDA_MIN_STEP``), one that converges in a few iterations doubles the next. Each step
    starts from the secant through the last two solutions (in the new problem's plane basis
    of ``m``), so a step costs two or three Newton iterations along a smooth branch.
    Returns the last iterate of P itself (status ``"ok"``) or of the last failed step.
    """
    family_member = _family(P, family)

    def member(lam: float) -> ShootingProblem:
        return P if lam >= 1.0 else family_member(lam)

    lam, step = 0.0, _LAMBDA_STEP
    solved: list[tuple[float, Array, ShootingProblem]] = []  # (lambda, unknowns, problem)
    total = 0
    u, res, traj = initial_guess(P), math.inf, None
    while lam < 1.0:
        target = min(1.0, lam + step)
        Q = member(target)
        if not solved:
            guess = initial_guess(Q)
        elif len(solved) == 1:
            guess = rebase(solved[-1][1], solved[-1][2], Q)
        else:
            (l1, u1, Q1), (l2, u2, Q2) = solved[-2], solved[-1]
            g1, g2 = rebase(u1, Q1, Q), rebase(u2, Q2, Q)
            guess = g2 + (g2 - g1) * ((target - l2) / (l2 - l1))
        u, status, it, res, traj = newton(Q, guess, tol, _CONTINUATION_ITER, cold=False)
        total += it
        if status == "ok":
            solved.append((target, u, Q))
            lam = target
            if it <= 4:
                step *= 2.0
        else:
            step *= 0.5
            if step < _LAMBDA_MIN_STEP:  # (the iterate solves another problem: no trajectory)
                return rebase(u, Q, P), "solver_failed", total, res, None
    return u, "ok", total, res, traj


_ARC_STEP = 0.1  # first pseudo-arclength step (in the scaled (u / sigma, lambda) space)
_ARC_MIN_STEP = 1e-5  # smallest step before the arclength continuation gives up
_ARC_MAX_STEPS = 300  # predictor-corrector steps
_ARC_CORRECTOR_ITER = 8  # Newton iterations of one corrector
_ARC_TOL = 1e-7  # corrector tolerance on the scaled end residual (the end is polished)
_ARC_DLAMBDA = 1e-6  # finite-difference step of dF/dlambda


def _arclength(
    P: ShootingProblem, tol: float, family: str
) -> tuple[Array, str, int, float, Trajectory | None]:
    """Solve P by pseudo-arclength continuation on a family (:func:`_family`), through folds.

    Natural continuation in lambda stops at a fold, where the branch of solutions turns
    back (seen beyond t_f ~ 0.7 s with large initial accelerations). Here the branch is
    followed in ``x = (u / sigma, lambda)`` (sigma scales the unknowns to order one): the
    tangent is the null vector of ``[dF/du sigma, dF/dlambda]`` (8 x 9, ``dF/dlambda`` by a
    forward difference), oriented along the previous one; the predictor steps along it and
    the corrector solves ``F = 0`` with ``t . (x - x_pred) = 0`` by Newton on the bordered
    9 x 9 system. Where the branch crosses lambda = 1 the unknowns are interpolated there and
    polished by :func:`newton` on P itself. The family's plane basis of ``m`` is smooth in
    lambda. Several solutions can exist where a branch folds; the one reached is verified
    like any other, a minimum only locally.
    """
    member = _family(P, family)

    def bordered(x: Array) -> tuple[Array, Array] | None:
        """(F, [dF/du sigma, dF/dlambda]) at x, None when an integration fails."""
        Q = member(float(x[8]))
        E = evaluate(Q, x[:8] * sigma, _EPS, True)
        Ed = evaluate(member(float(x[8]) + _ARC_DLAMBDA), x[:8] * sigma, _EPS, False)
        if E is None or Ed is None or E.jacobian is None:
            return None
        return E.F, np.hstack([E.jacobian * sigma, ((Ed.F - E.F) / _ARC_DLAMBDA)[:, None]])

    Q0 = member(0.0)
    u, status, total, res, _ = newton(Q0, initial_guess(Q0), tol, _CONTINUATION_ITER, False)
    if status != "ok":
        return u, "solver_failed", total, res, None
    sigma = max(1.0, float(np.max(np.abs(initial_guess(P)))))
    x = np.concatenate([u / sigma, [0.0]])
    tangent_prev: Array | None = None
    ds = _ARC_STEP
    for _ in range(_ARC_MAX_STEPS):
        here = bordered(x)
        total += 1
        if here is None:
            break
        tangent = np.linalg.svd(here[1])[2][-1]
        ahead = tangent[8] if tangent_prev is None else float(tangent @ tangent_prev)
        tangent = tangent if ahead > 0.0 else -tangent
        y, iterations = _corrector(bordered, x, tangent, ds)
        total += iterations
        while y is None and ds >= _ARC_MIN_STEP:
            ds *= 0.5
            y, iterations = _corrector(bordered, x, tangent, ds)
            total += iterations
        if y is None:
            break
        if y[8] >= 1.0:  # crossed lambda = 1: interpolate there and polish on P
            w = (1.0 - x[8]) / (y[8] - x[8])
            u = rebase((x[:8] + w * (y[:8] - x[:8])) * sigma, member(1.0), P)
            u, status, it, res, traj = newton(P, u, tol, _CONTINUATION_ITER, cold=False)
            return u, status, total + it, res, traj
        if y[8] < -1.0:  # the branch went back past the start
            break
        tangent_prev, x = tangent, y
        if iterations <= 4:
            ds = min(2.0 * ds, 5.0 * _ARC_STEP)
    return x[:8] * sigma, "solver_failed", total, math.inf, None


def _corrector(
    bordered: Callable[[Array], tuple[Array, Array] | None], x: Array, tangent: Array, ds: float
) -> tuple[Array | None, int]:
    """Newton on ``F(y) = 0, tangent . (y - x - ds tangent) = 0`` from the predictor."""
    predicted = x + ds * tangent
    y = predicted.copy()
    for it in range(1, _ARC_CORRECTOR_ITER + 1):
        at = bordered(y)
        if at is None:
            return None, it
        F, A = at
        if float(np.max(np.abs(F))) <= _ARC_TOL:
            return y, it
        M = np.vstack([A, tangent[None]])
        rhs = -np.concatenate([F, [float(tangent @ (y - predicted))]])
        try:
            y = y + np.linalg.solve(M, rhs)
        except np.linalg.LinAlgError:
            return None, it
    return None, _ARC_CORRECTOR_ITER


def _rodrigues(axis: Array, angle: float, v: Array) -> Array:
    return (
        v * math.cos(angle)
        + np.cross(axis, v) * math.sin(angle)
        + axis * (axis @ v) * (1.0 - math.cos(angle))
    )
