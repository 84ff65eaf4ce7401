"""References for the rotational catch plan: the Euler-Lagrange operator in w (ours and Satici's
printed one) and the same BVP solved by ``scipy.integrate.solve_bvp`` (tests, benchmarks)."""

from __future__ import annotations

import math

import numpy as np

from tosscatch._validate import Array
from tosscatch.lie.fast import quat_to_rotation, quat_z_axis
from tosscatch.planning.catch.rotation import finish
from tosscatch.planning.catch.rotation_problem import RotationProblem
from tosscatch.planning.catch.rotation_shooting import initial_guess, setup_problem
from tosscatch.planning.catch.rotation_system import rotation_rhs

__all__ = ["el_residual", "el_residual_paper", "solve_rotation_bvp"]


def el_residual(jet: Array, alpha: float, beta: float) -> Array:
    """Our Euler-Lagrange operator z' + w x z at a jet (w, w1, ..., w5) (6, 3) (expanded)."""
    w, w1, w2, w3, w4, w5 = jet
    x = np.cross
    return alpha * (
        w5
        + 2 * x(w, w4)
        + 2.5 * x(w1, w3)
        + 1.25 * x(w, x(w, w3))
        + 0.5 * x(w2, x(w, w1))
        + 0.75 * x(w1, x(w, w2))
        + 1.75 * x(w, x(w1, w2))
        + 0.5 * x(w, x(w1, x(w, w1)))
        + 0.25 * x(w, x(w, x(w, w2)))
    ) - beta * (w3 + x(w, w2))


def el_residual_paper(jet: Array, alpha: float, beta: float) -> Array:
    """Satici's printed fifth-order equation in w (left-hand side) at a jet (6, 3)."""
    w, w1, w2, w3, w4, w5 = jet
    x = np.cross
    return -alpha * (
        w5
        + 2 * x(w, w4)
        + 1.25 * x(w, x(w, w3))
        + 2.5 * x(w1, w3)
        + 0.25 * x(w, x(w, x(w, w2)))
        + 1.5 * x(w, x(w1, w2))
        - x(x(w, w2), w1)
        - 0.25 * x(x(w, w1), w2)
        - 0.375 * x(w, x(x(w, w1), w1))
        - 0.125 * x(x(w, x(w, w1)), w1)
    ) + beta * (w3 + x(w, w2))


def solve_rotation_bvp(
    problem: RotationProblem, nodes: int = 21, tol: float = 1e-8, guess: object = None
) -> tuple[bool, object]:
    """The same BVP with ``scipy.integrate.solve_bvp`` (reference for tests and benchmarks).

    The initial guess is the trajectory of the linearised initial data (the same
    information our solver starts from), or the dense output of ``guess`` (a
    :class:`.RotationSolution`: ``solve_bvp`` then checks and refines it on its own mesh,
    where its linear guess does not converge, at tens of rad/s). Returns ``(success,
    scipy_result)``; the scipy result's ``sol(t)`` gives the 19 states (w, a, b, y, m, q).
    """
    from scipy.integrate import solve_bvp

    P = setup_problem(problem)
    T, alpha, beta = problem.T, problem.alpha, problem.beta
    omega0, omega_dot0 = problem.omega0, problem.omega_dot0
    u = initial_guess(P)
    t_mesh = np.linspace(0.0, T, nodes)
    if guess is None:
        guess = finish(P, u, "ok", 0, math.nan)
    ok = guess.has_trajectory  # type: ignore[attr-defined]
    Y0 = guess.states(t_mesh).T[:19].copy() if ok else np.full((19, 1), np.nan)  # type: ignore[attr-defined]
    if not np.all(np.isfinite(Y0)):
        Y0 = np.zeros((19, nodes))
        Y0[15] = 1.0

    def fun(_t: Array, Y: Array) -> Array:
        Z = np.vstack([Y, np.zeros((1, Y.shape[1]))])
        return rotation_rhs(Z, alpha, beta)[:19]

    def bc(ya: Array, yb: Array) -> Array:
        z = quat_z_axis(yb[15:19])
        return np.concatenate(
            [
                ya[0:3] - omega0,
                ya[3:6] - omega_dot0,
                ya[15:19] - np.array([1.0, 0.0, 0.0, 0.0]),
                [ya[12:15] @ P.q0],
                yb[0:3] - P.w_end,
                yb[3:6],
                [P.e1 @ z, P.e2 @ z],
            ]
        )

    result = solve_bvp(fun, bc, t_mesh, Y0, tol=tol, max_nodes=20000)
    return bool(result.success), result


def solve_rotation_bvp_matched(
    problem: RotationProblem, omega_world: Array, guess: object, tol: float = 1e-8
) -> tuple[bool, object]:
    """The free-yaw matched rotation with the end rate tied to the yaw, ``R(T) w(T) =
    omega_world``, with ``solve_bvp`` (the exact problem :mod:`.rotation_matched` approximates).

    The yaw variation ``eta(T) = eps e3`` now moves the end rate (``delta w(T) = w(T) x
    eta(T)``), so ``m(0) . q0 = 0`` is replaced by the natural condition at T, ``m(T) . e3 +
    y(T) . (w(T) x e3) = 0``; ``guess`` is a :class:`.RotationSolution` (its dense output is
    the initial mesh). Returns ``(success, scipy_result)``.
    """
    from scipy.integrate import solve_bvp

    T, alpha, beta = problem.T, problem.alpha, problem.beta
    P = setup_problem(problem)
    t_mesh = np.linspace(0.0, T, 41)
    Y0 = guess.states(t_mesh).T[:19].copy()  # type: ignore[attr-defined]
    R0 = problem.R0

    def fun(_t: Array, Y: Array) -> Array:
        Z = np.vstack([Y, np.zeros((1, Y.shape[1]))])
        return rotation_rhs(Z, alpha, beta)[:19]

    def bc(ya: Array, yb: Array) -> Array:
        q = yb[15:19] / np.linalg.norm(yb[15:19])
        R_T = R0 @ quat_to_rotation(q)
        z = quat_z_axis(q)
        w, y, m = yb[0:3], yb[9:12], yb[12:15]
        return np.concatenate(
            [
                ya[0:3] - problem.omega0,
                ya[3:6] - problem.omega_dot0,
                ya[15:19] - np.array([1.0, 0.0, 0.0, 0.0]),
                w - R_T.T @ omega_world,
                yb[3:6],
                [P.e1 @ z, P.e2 @ z],
                [m[2] + y @ np.cross(w, [0.0, 0.0, 1.0])],
            ]
        )

    result = solve_bvp(fun, bc, t_mesh, Y0, tol=tol, max_nodes=20000)
    return bool(result.success), result
