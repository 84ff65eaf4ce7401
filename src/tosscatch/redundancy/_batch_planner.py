"""The task planner of a batch of S2/S3 simulations, at every RK4 stage (Schill eq. (14)).

The planner state ``xi`` does not depend on the joints, so :func:`planned_stages` integrates it
alone, vectorised over the distinct paths and inputs of a batch, and keeps the task velocity
``xdot`` of each of the four RK4 stages of every step: the joint integration
(:func:`~tosscatch.redundancy._kernels.integrate_joints`) takes those, which makes the
coupled ODE of :func:`~tosscatch.redundancy.resolution.simulate_batch` exactly the RK4 of
``[xi, q]`` together (the stages of ``xi`` are those of the coupled system).

A batch whose elements share one path and one constant input (every objective evaluation of
the optimiser) needs one plan: :func:`planned_stages` computes it once per path, input, step
and duration and reuses it afterwards (the arrays it returns are read-only).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RedundancyError
from tosscatch.redundancy.ballistic_path import BallisticPath, GammaInput, ballistic_ds_rhs

__all__ = ["planned_stages"]


def _gamma_batch(gammas: Sequence[GammaInput], B: int) -> Callable[[float], Array]:
    """``gamma_rel(t)`` of every element (B,) [m/s^2]."""
    if len(gammas) not in (1, B):
        raise RedundancyError("gamma_rel", f"must give 1 or {B} inputs, got {len(gammas)}")
    if all(not callable(g) for g in gammas):
        const = np.broadcast_to(
            np.array([v.scalar(g, "gamma_rel", RedundancyError) for g in gammas]), (B,)
        ).copy()
        return lambda _t: const
    fns = [g if callable(g) else (lambda _t, c=float(g): c) for g in gammas]
    if len(fns) == 1:
        f0 = fns[0]
        return lambda t: np.full(B, float(f0(t)))
    return lambda t: np.array([float(f(t)) for f in fns])


def _integrate(
    paths: Sequence[BallisticPath], gamma_fn: Callable[[float], Array], dt: float, n: int
) -> tuple[Array, Array, Array]:
    """RK4 of Schill eq. (14) for P paths: ``xi`` (P, n + 1, 3), the stage velocities
    ``xdot`` (P, n + 1, 4, 2) (the last row: stage 0 only) and ``gamma_rel`` (P, n + 1)."""
    P = len(paths)
    x1_0 = np.array([p.x0[0] for p in paths])
    u = np.array([p.horizontal_speed for p in paths])
    w0 = np.array([p.initial_vertical_speed for p in paths])
    g = paths[0].g
    xi = np.empty((P, n + 1, 3))
    xdot = np.zeros((P, n + 1, 4, 2))
    gam = np.empty((P, n + 1))
    xi[:, 0] = np.stack([-np.array([p.v0 for p in paths]), x1_0, [p.x0[1] for p in paths]], -1)
    with np.errstate(invalid="ignore", over="ignore"):
        for i in range(n):
            t = i * dt
            gam[:, i] = gamma_fn(t)
            a1 = ballistic_ds_rhs(xi[:, i], gam[:, i], x1_0, u, w0, g)
            a2 = ballistic_ds_rhs(xi[:, i] + 0.5 * dt * a1, gamma_fn(t + 0.5 * dt), x1_0, u, w0, g)
            a3 = ballistic_ds_rhs(xi[:, i] + 0.5 * dt * a2, gamma_fn(t + 0.5 * dt), x1_0, u, w0, g)
            a4 = ballistic_ds_rhs(xi[:, i] + dt * a3, gamma_fn(t + dt), x1_0, u, w0, g)
            xi[:, i + 1] = xi[:, i] + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
            for s, a in enumerate((a1, a2, a3, a4)):
                xdot[:, i, s] = a[:, 1:]
        gam[:, n] = gamma_fn(n * dt)
        xdot[:, n, 0] = ballistic_ds_rhs(xi[:, n], gam[:, n], x1_0, u, w0, g)[:, 1:]
    return xi, xdot, gam


@functools.lru_cache(maxsize=32)
def _shared_plan(path: BallisticPath, gamma_hex: str, dt: float, n: int) -> tuple[Array, ...]:
    gamma = float.fromhex(gamma_hex)
    out = _integrate([path], lambda _t: np.array([gamma]), dt, n)
    for a in out:
        a.setflags(write=False)
    return out


def planned_stages(
    paths: Sequence[BallisticPath], gammas: Sequence[GammaInput], B: int, dt: float, n: int
) -> tuple[Array, Array, Array, npt.NDArray[np.int64]]:
    """The planner of each of ``B`` elements (``paths`` and ``gammas``: 1 or B each).

    Returns:
        ``xi`` (P, n + 1, 3), the stage task velocities ``xdot`` (P, n + 1, 4, 2) [m/s],
        ``gamma_rel`` at the samples (P, n + 1) [m/s^2] of the P distinct plans, and the
        index (B,) of each element's plan.

    Raises:
        RedundancyError: a number of paths or inputs other than 1 or B, a non-finite
            constant input.
    """
    if len(paths) not in (1, B):
        raise RedundancyError("paths", f"must give 1 or {B} paths, got {len(paths)}")
    if len(paths) == 1 and len(gammas) == 1 and not callable(gammas[0]):
        gamma = v.scalar(gammas[0], "gamma_rel", RedundancyError)
        xi, xdot, gam = _shared_plan(paths[0], gamma.hex(), dt, n)
        return xi, xdot, gam, np.zeros(B, dtype=np.int64)
    gamma_fn = _gamma_batch(gammas, B)
    xi, xdot, gam = _integrate(list(paths) * (B // len(paths)), gamma_fn, dt, n)
    return xi, xdot, gam, np.arange(B, dtype=np.int64)
