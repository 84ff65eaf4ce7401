r"""The matched catch rotation: the tool ends with the dough's full angular velocity.

End state. At T the tool's z-axis is on the dough's normal, ``R(T) e3 = n``, and its angular
velocity is the dough's, ``R(T) w(T) = omega_d`` (world), with ``w'(T) = 0``. The tilt rates
across the normal are what a torque-free spinning disc has while its normal precesses (about
1 rad/s on the default run, against 49 rad/s of spin); ending them at zero leaves the palm's
rim sliding against the dough by ``|omega_perp| l_h`` and the tool's z-axis lagging the normal.

The yaw about the normal stays free, and the body end rate ``w(T) = R(T)^T omega_d`` depends
on it: with the end frame ``R(T) = R_n Rz(psi)`` (``R_n e3 = n``, fixed) the body end rate is
``w_psi = Rz(-psi) R_n^T omega_d``: the spin ``s = omega_d . n`` about e3 and the tilt rates
``c = (R_n^T omega_d)_xy`` turned by ``-psi``.

Which condition fixes psi. For a body end rate ``w_e`` held fixed, a yaw variation ``eta(T) =
eps e3`` leaves ``delta w(T) = delta a(T) = 0``, so the boundary term gives the natural
condition ``z(T) . e3 = mu . n = 0`` of :mod:`.rotation` and the 8-unknown shooting problem of
:func:`.solve_rotation` solves it (``RotationProblem.omega_end_xy``): its end yaw ``psi_out``
is a function of ``w_e``. The matched plan is the fixed point ``psi_out(w_psi) = psi``, solved
by the secant method on the wrapped angle difference (each solve warm from the last): the end
state is met exactly, and the plan is the optimum among plans that end with that body rate.

It is not the optimum of the free-yaw problem with the end rate tied to the yaw
(``w(T) = R(T)^T omega_d``): there ``delta w(T) = w(T) x eta(T)`` and the natural condition
becomes ``z(T) . e3 + y(T) . (w(T) x e3) = 0``, no longer an initial condition (9 shooting
unknowns, not the 8 of the compiled dual state). The second term is of order ``|y| |omega_perp|``;
the tests measure the cost gap against :func:`.rotation_reference.solve_rotation_bvp_matched`
(``solve_bvp`` with that exact condition): 3e-8 to 2e-3 of the cost on seeded catch-like
problems (bounded there by 1 %).

First plan and replans. The catch time comes from the translation (free t_f there, the
split of :mod:`.rotation`) and is committed at replans (``catch.replan_t_f = "fixed"``):
every rotation here is a fixed-T solve. The first plan starts the yaw iteration from the
spin-only plan's end yaw (``omega_end_xy = 0``); a replan from the previous plan's body end
rate (``warm_end_xy``), with its Bellman-shifted unknowns.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from tosscatch._validate import Array
from tosscatch.planning.catch.rotation import RotationSolution, solve_rotation
from tosscatch.planning.catch.rotation_problem import RotationProblem

__all__ = ["end_frame", "solve_rotation_matched"]

_E1 = np.array([1.0, 0.0, 0.0])
_E3 = np.array([0.0, 0.0, 1.0])
_YAW_TOL = 1e-10  # [rad] end-yaw consistency of the fixed point (x |omega_perp|: rad/s)
_MAX_YAW_ITER = 12


def end_frame(n: Array) -> Array:
    """A fixed rotation R_n (3, 3) with ``R_n e3 = n`` (the zero of the end yaw psi)."""
    helper = _E1 if abs(float(n[0])) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = helper - (helper @ n) * n
    x = x / math.sqrt(float(x @ x))
    return np.column_stack([x, np.cross(n, x), n])


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def solve_rotation_matched(
    problem: RotationProblem,
    omega_world: Array,
    warm_unknowns: Array | None = None,
    warm_end_xy: Array | None = None,
    tol: float = 1e-10,
) -> RotationSolution:
    """The rotation that ends with the tool's angular velocity equal to ``omega_world``.

    Args:
        problem: the problem (its ``omega_end_z``/``omega_end_xy`` are replaced).
        omega_world: the dough's angular velocity at T (3,) [rad/s], world.
        warm_unknowns: shooting unknowns of a previous plan (8,), see :func:`.shifted_unknowns`.
        warm_end_xy: that plan's body tilt rates at T (2,): the first yaw guess.
        tol: Newton tolerance of each solve (see :func:`.solve_rotation`).

    Returns:
        The solution of the last solve; its status is ``"solver_failed"`` when the yaw fixed
        point did not converge within the iteration limit.
    """
    n = problem.n / float(np.linalg.norm(problem.n))
    R_n = end_frame(n)
    w_n = R_n.T @ np.asarray(omega_world, dtype=float)
    c = w_n[:2]
    c_norm = math.hypot(float(c[0]), float(c[1]))
    spin = float(w_n[2])
    if c_norm == 0.0:  # no tilt rates: the yaw does not enter the end state
        warm_end_xy = None

    def solve(psi: float, u: Array | None) -> tuple[RotationSolution, float]:
        cs, sn = math.cos(psi), math.sin(psi)
        xy = np.array([cs * c[0] + sn * c[1], -sn * c[0] + cs * c[1]])
        rp = replace(problem, omega_end_z=spin, omega_end_xy=xy)
        sol = solve_rotation(rp, warm_unknowns=u, tol=tol)
        if sol.status != "ok" and u is not None:
            sol = solve_rotation(rp, tol=tol)
        if sol.status != "ok":
            return sol, math.nan
        x_end = R_n.T @ sol.rotation(sol.T)[0] @ _E1
        return sol, _wrap(math.atan2(float(x_end[1]), float(x_end[0])) - psi)

    if warm_end_xy is None:
        first = replace(problem, omega_end_z=spin, omega_end_xy=np.zeros(2))
        sol0 = solve_rotation(first, warm_unknowns=warm_unknowns, tol=tol)
        if sol0.status != "ok" or c_norm == 0.0:
            return sol0
        x_end = R_n.T @ sol0.rotation(sol0.T)[0] @ _E1
        psi = math.atan2(float(x_end[1]), float(x_end[0]))
        warm_unknowns = sol0.unknowns
    else:
        p = np.asarray(warm_end_xy, dtype=float)
        psi = math.atan2(float(c[1]), float(c[0])) - math.atan2(float(p[1]), float(p[0]))
    sol, g = solve(psi, warm_unknowns)
    psi_prev, g_prev = math.nan, math.nan
    for _ in range(_MAX_YAW_ITER):
        if not math.isfinite(g) or abs(g) * max(c_norm, 1.0) <= _YAW_TOL:
            break
        if math.isfinite(g_prev) and g != g_prev:  # secant on g(psi) = psi_out - psi
            step = -g * (psi - psi_prev) / (g - g_prev)
        else:
            step = g  # a fixed-point step first (psi_out depends on psi only weakly)
        psi_prev, g_prev = psi, g
        psi = psi + step
        sol, g = solve(psi, sol.unknowns)
    if sol.status == "ok" and not abs(g) * max(c_norm, 1.0) <= _YAW_TOL:
        sol = replace(sol, status="solver_failed")
    return sol
