"""Offline optimisation of the redundancy parameters (Schill eq. (10)).

Problem (Schill eqs. (8)-(10))::

    minimise_c   int_t0^tf sum_i H_i(h_i(x*(t), c)) dt
    subject to   H_i >= 0  for all i and t,

with ``c = [q_a(t0), diag(W), k]`` (``k`` for S3 only). ``H_i >= 0`` is equivalent to
``lower_i <= h_i(t) <= upper_i`` (the barrier is negative exactly outside the range), so we
impose it as discretised constraints: at every sample ``t_j`` (the 1 ms RK4 grid) and for
every bounded component, the normalised distances ``(h - l)/(u - l)`` and ``(u - h)/(u - l)``
must be ``>= 0``. The objective uses the trapezoidal rule on the same grid with the finite
C^2 extension of the barrier (``extended_inverse_distance``), so that the line search of the
SQP solver never sees ``+/-inf``; the exact and extended objectives agree whenever every
sample keeps a normalised distance of at least ``barrier_margin`` from its limits, which is
checked (and reported) on the result.

Parametrisation. ``J_W`` and the null-space projector are invariant to scaling ``W``
(``J_W(sW) = J_W(W)``), so ``diag(W)`` has only two effective degrees of freedom; optimising
all three makes the problem singular along the scale direction. We optimise
``z = [q3(0)/q3_max, ln(W22/W11), ln(W33/W11), k/k_ref]`` with ``k_ref = q3_max^2 / t_f``
(the gain whose null-space velocity moves ``q3`` by about its range in ``t_f``) and report
``c`` with ``W11 = 1``. The solver is SciPy's SLSQP with central finite-difference gradients,
all perturbed parameter sets simulated in one vectorised batch. A coarse grid of start points
(also one batch) picks the starts. Success is decided by re-simulating the result
(:func:`~tosscatch.redundancy.resolution.resolve`) and checking every constraint, not by
the solver flag.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.optimize import minimize

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RedundancyError
from tosscatch.redundancy.resolution import (
    JointTrajectory,
    PaddleTask,
    RedundancyParameters,
    resolve,
    simulate_batch,
)

__all__ = ["OptimisationResult", "OptimiserStatus", "optimise_redundancy"]

#: Outcome of :func:`optimise_redundancy` (see :class:`OptimisationResult`).
OptimiserStatus = Literal["optimal", "feasible", "infeasible"]

log = logging.getLogger(__name__)

_LOG_W_BOUND = 8.0  # |ln(W_ii / W_11)| <= 8: weight ratios within [3e-4, 3e3]
_K_BOUND = 20.0  # |k| <= 20 k_ref


@dataclass(frozen=True)
class OptimisationResult:
    """Outcome of :func:`optimise_redundancy`.

    Attributes:
        method: ``"S2"`` or ``"S3"``.
        params: optimised parameters, weights normalised to ``W11 = 1``.
        c: Schill eq. (8) layout ``[q3(0), W11, W22, W33(, k)]`` with ``W11 = 1``
            [m, -, -, -, m^2/s].
        objective: exact ``int sum H dt`` of the re-simulated result [s].
        trajectory: the independently re-simulated trajectory at ``params``.
        feasible: the re-simulated trajectory satisfies every constraint at every sample.
        min_margin: smallest normalised distance of any bounded component to a limit.
        status: ``"optimal"`` (solver converged and feasible), ``"feasible"`` (feasible, the
            solver did not report convergence) or ``"infeasible"`` (no feasible start was
            improved to feasibility; ``params`` are then the least-infeasible parameters
            found, maximising ``min_margin``).
        solver_message: SLSQP's message for the best start.
        iterations: SLSQP iterations of the best start.
        evaluations: simulated parameter sets in total (grid, line searches and gradients).
        starts: number of SLSQP starts.
    """

    method: str
    params: RedundancyParameters
    c: Array
    objective: float
    trajectory: JointTrajectory
    feasible: bool
    min_margin: float
    status: OptimiserStatus
    solver_message: str
    iterations: int
    evaluations: int
    starts: int


class _Problem:
    """Objective and constraints of Schill eq. (10) in the variables ``z`` (cached)."""

    def __init__(self, task: PaddleTask, method: str, margin: float) -> None:
        self.task = task
        self.method = method
        self.margin = margin
        self.n = 4 if method == "S3" else 3
        self.k_ref = task.q3_max**2 / task.t_f
        self.evaluations = 0
        self._key: bytes | None = None
        self._val: tuple[float, Array, Array, Array] | None = None

    def params(self, z: Array) -> RedundancyParameters:
        k = float(z[3]) * self.k_ref if self.method == "S3" else 0.0
        w = (1.0, math.exp(float(z[1])), math.exp(float(z[2])))
        return RedundancyParameters(float(z[0]) * self.task.q3_max, w, k)

    def batch(self, Z: Array) -> tuple[Array, Array]:
        """Objective (B,) [normalised by t_f] and margins (B, n_c) for a batch of ``z``."""
        Z = np.atleast_2d(Z)
        self.evaluations += Z.shape[0]
        q3_0 = Z[:, 0] * self.task.q3_max
        W = np.column_stack([np.ones(len(Z)), np.exp(Z[:, 1]), np.exp(Z[:, 2])])
        k = Z[:, 3] * self.k_ref if self.method == "S3" else None
        sim = simulate_batch(self.task, self.method, q3_0, W, k)
        f = sim.barrier_integral(self.task.limits, self.margin) / self.task.t_f
        m = sim.margins(self.task.limits)
        f = np.where(np.isfinite(f), f, 1e6)
        return f, m

    def _evaluate(self, z: Array) -> tuple[float, Array, Array, Array]:
        key = np.asarray(z, dtype=float).tobytes()
        if key != self._key or self._val is None:
            step = 1e-6
            Z = np.vstack([z, z + step * np.eye(self.n), z - step * np.eye(self.n)])
            f, m = self.batch(Z)
            grad = (f[1 : self.n + 1] - f[self.n + 1 :]) / (2 * step)
            jac = (m[1 : self.n + 1] - m[self.n + 1 :]).T / (2 * step)
            self._key, self._val = key, (float(f[0]), grad, m[0], jac)
        return self._val

    def fun(self, z: Array) -> float:
        return self._evaluate(z)[0]

    def grad(self, z: Array) -> Array:
        return self._evaluate(z)[1]

    def cons(self, z: Array) -> Array:
        return self._evaluate(z)[2]

    def cons_jac(self, z: Array) -> Array:
        return self._evaluate(z)[3]


def _start_grid(method: str) -> Array:
    s0 = [0.3, 0.6, 0.9]
    r2 = [-0.5, 0.0, 0.5]
    r3 = [-1.0, 0.5, 2.0, 3.5]
    grid = np.array(np.meshgrid(s0, r2, r3, indexing="ij")).reshape(3, -1).T
    if method == "S3":
        grid = np.column_stack([grid, np.zeros(len(grid))])
    return grid


def _least_infeasible(
    prob: _Problem, z0: Array, bounds: list[tuple[float, float]], max_iter: int, tol: float
) -> Array:
    n = prob.n
    y0 = np.append(z0, float(np.min(prob.cons(z0))))
    res = minimize(
        lambda y: -y[-1],
        y0,
        jac=lambda y: np.append(np.zeros(n), -1.0),
        method="SLSQP",
        bounds=[*bounds, (-10.0, 1.0)],
        constraints=[
            {
                "type": "ineq",
                "fun": lambda y: prob.cons(y[:n]) - y[-1],
                "jac": lambda y: np.column_stack(
                    [prob.cons_jac(y[:n]), -np.ones(len(prob.cons(y[:n])))]
                ),
            }
        ],
        options={"maxiter": max_iter, "ftol": tol},
    )
    z = np.clip(res.x[:n], [b[0] for b in bounds], [b[1] for b in bounds])
    # Keep whichever is less infeasible (SLSQP may stop early).
    return z if np.min(prob.cons(z)) >= np.min(prob.cons(z0)) else z0


def optimise_redundancy(
    task: PaddleTask,
    method: str,
    *,
    starts: int = 2,
    max_iter: int = 100,
    tol: float = 1e-8,
    barrier_margin: float = 1e-3,
    initial: RedundancyParameters | None = None,
) -> OptimisationResult:
    """Solve Schill eq. (10) for S2 (eq. (5)) or S3 (eq. (7)) on ``task``.

    Args:
        task: the nominal task (path, ``gamma_rel``, limits, models).
        method: ``"S2"`` or ``"S3"``.
        starts: number of SLSQP runs, started from the best points of a coarse grid
            (``initial`` replaces the grid when given).
        max_iter: SLSQP iteration limit per start.
        tol: SLSQP ``ftol``.
        barrier_margin: normalised distance below which the barrier is extended (see module).
        initial: an explicit start point.

    Returns:
        The best result over the starts (feasible first, then lowest objective).

    Raises:
        RedundancyError: unknown method or invalid settings.
    """
    if method not in ("S2", "S3"):
        raise RedundancyError("method", f"must be 'S2' or 'S3', got {method!r}")
    if not isinstance(starts, int) or starts < 1:
        raise RedundancyError("starts", f"must be an integer >= 1, got {starts!r}")
    barrier_margin = v.in_range(barrier_margin, 1e-9, 0.1, "barrier_margin", RedundancyError)
    prob = _Problem(task, method, barrier_margin)
    if initial is not None:
        w = np.asarray(initial.weights)
        z0 = [initial.q3_0 / task.q3_max, math.log(w[1] / w[0]), math.log(w[2] / w[0])]
        if method == "S3":
            z0.append(initial.k / prob.k_ref)
        start_points = np.array([z0])
    else:
        grid = _start_grid(method)
        f, m = prob.batch(grid)
        feasible = np.all(m >= 0, axis=1)
        order = np.lexsort((f, ~feasible))
        start_points = grid[order[:starts]]
    bounds = [(barrier_margin, 1.0 - barrier_margin)] + [(-_LOG_W_BOUND, _LOG_W_BOUND)] * 2
    if method == "S3":
        bounds.append((-_K_BOUND, _K_BOUND))
    best: tuple[tuple[bool, float], object, Array] | None = None
    for z0 in start_points:
        res = minimize(
            prob.fun,
            z0,
            jac=prob.grad,
            method="SLSQP",
            bounds=bounds,
            constraints=[{"type": "ineq", "fun": prob.cons, "jac": prob.cons_jac}],
            options={"maxiter": max_iter, "ftol": tol},
        )
        z = np.clip(res.x, [b[0] for b in bounds], [b[1] for b in bounds])
        feas = bool(np.all(prob.cons(z) >= 0.0))
        score = (not feas, prob.fun(z))
        log.debug("%s start %s -> %s %s", method, z0, z, res.message)
        if best is None or score < best[0]:
            best = (score, res, z)
    assert best is not None  # at least one start
    _, res, z = best
    if best[0][0]:
        # No feasible point found: return the least-infeasible parameters instead, i.e.
        # maximise the smallest normalised margin t subject to margins(z) >= t.
        z = _least_infeasible(prob, z, bounds, max_iter, tol)
    params = prob.params(z).normalized()
    traj = resolve(task, method, params)
    hb = traj.h[:, task.limits.constrained]
    lo = task.limits.lower[task.limits.constrained]
    hi = task.limits.upper[task.limits.constrained]
    min_margin = float(np.min(np.minimum(hb - lo, hi - hb) / (hi - lo)))
    success = bool(getattr(res, "success", False))
    status: OptimiserStatus = (
        ("optimal" if success else "feasible") if traj.feasible else "infeasible"
    )
    return OptimisationResult(
        method=method,
        params=params,
        c=params.c(method),
        objective=traj.barrier_integral,
        trajectory=traj,
        feasible=traj.feasible,
        min_margin=min_margin,
        status=status,
        solver_message=str(getattr(res, "message", "")),
        iterations=int(getattr(res, "nit", 0)),
        evaluations=prob.evaluations,
        starts=len(start_points),
    )
