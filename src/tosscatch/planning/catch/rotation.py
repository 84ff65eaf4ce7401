r"""Optimal catch rotation: the jerk/acceleration functional on SO(3) as a BVP (Satici Sec. V).

Functional. With the bi-invariant metric ``<<R w1^, R w2^>> = w1 . w2`` and the body angular
velocity ``w`` (``R' = R w^``), the Levi-Civita covariant derivative of a vector field
``R x^`` along the curve is ``D/dt (R x^) = R (x' + w x x / 2)^``. Hence (Satici eq. (12))
``DV/dt <-> w'`` (as ``w x w = 0``) and ``D^2V/dt^2 <-> b = w'' + w x w' / 2``, and

    J = int_0^T alpha |w'' + w x w' / 2|^2 + beta |w'|^2 dt.

Note the ``w x w' / 2`` term: it is not ``int alpha |w''|^2 + ...``.

Euler-Lagrange equation (derived here). Vary ``R_s = R exp(s eta^)``; then
``delta w = eta' + w x eta``. Integrating by parts with ``a = w'``, ``D(x) = x' + w x x / 2``,

    y = beta a - alpha D(b),     z = -y' + (alpha / 2) a x b,
    delta J / 2 = [alpha b . delta a + y . delta w + z . eta]_0^T - int (z' + w x z) . eta dt,

so the necessary condition is ``z' + w x z = 0``: ``mu = R z`` is a conserved spatial vector
(Noether's theorem for the left invariance of J). Expanded in ``w`` and its derivatives
``w1..w5`` (``u v`` written for ``u x v``):

    alpha (w5 + 2 w w4 + 5/2 w1 w3 + 5/4 w (w w3) + 1/2 w2 (w w1) + 3/4 w1 (w w2)
           + 7/4 w (w1 w2) + 1/2 w (w1 (w w1)) + 1/4 w (w (w w2))) - beta (w3 + w w2) = 0.

Comparison with Satici's printed fifth-order equation, term by term: the ``w5, w w4,
w1 w3, w (w w3), w (w (w w2))`` terms agree; the paper's ``3/2 w (w1 w2) - (w w2) w1
- 1/4 (w w1) w2`` equals our ``1/2 w2 (w w1) + 3/4 w1 (w w2) + 7/4 w (w1 w2)`` by the Jacobi
identity (both are ``5/2 A - 5/4 B`` with ``A = w1 (w w2)``, ``B = w2 (w w1)``); the paper's
``-3/8 w ((w w1) w1) - 1/8 (w (w w1)) w1`` equals our ``1/2 w (w1 (w w1))`` (Jacobi again).
So the paper's equation is right (with the overall sign ``-alpha (...) + beta (...) = 0``);
both forms are checked on random jets and on the solved BVP in the tests, and the solution is
checked against a direct minimisation of the discretised functional on SO(3).

Boundary conditions. At 0: ``R = R0, w = w0, w' = w0'`` (the tool's state). At T:
``R(T) e3 = n`` (the tool's z-axis along the dough's normal; 2 conditions), ``w = w' = 0``,
and the yaw about the normal is free: the admissible ``eta(T)`` are multiples of ``e3``, so the
boundary term gives the natural condition ``z(T) . e3 = mu . n = 0``. T is the catch time of
the translation (the paper's split, Sec. V-B: translation first, then rotation at that T).

Matched catch (``RotationProblem.omega_end_z = s``, the dough's spin about its normal). The
end angular velocity becomes ``w(T) = s e3`` (body): the tool spins about the normal with the
dough, its tilt rates end at zero, ``w'(T) = 0`` (the dough's spin is constant in torque-free
flight). ``R(T) w(T) = s n`` does not depend on the free yaw, so a yaw variation ``eta(T) =
eps e3`` leaves ``delta w(T) = delta a(T) = 0`` and the boundary term gives the same natural
condition ``z(T) . e3 = 0``: the shooting unknowns and the initial condition ``m(0) . q0 = 0``
stay, only the end residual ``T (w(T) - s e3)`` changes (and the linearised guess of the yaw
rate ends at s). Matching the tilt rates as well (``R(T) w(T) = omega_d(T)`` in full) would
give ``delta w(T) = w(T) x eta(T)``, hence the natural condition ``z(T) . e3 + y(T) . (w(T) x
e3) = 0`` at T, no longer an initial condition: a different shooting problem, left out (the
tilt-rate difference is reported by the plan). The catch time is still the translation's
(the split above).

First-order form and solver ("own fast method"). With ``m = R^T mu`` (so ``m' = -w x m``)
and the quaternion ``q`` of ``R0^T R``, the system in ``X = (w, a, b, y, m, q, J)`` (20 states)
is *quadratic*:

    w' = a,  a' = b - w x a / 2,  b' = (beta a - y) / alpha - w x b / 2,
    y' = (alpha / 2) a x b - m,   m' = -w x m,   q' = q (0, w) / 2,
    J' = alpha |b|^2 + beta |a|^2,

and ``mu . n = 0`` becomes ``m(0) . q0 = 0`` with ``q0 = R0^T n``: an initial condition. The
unknowns are ``b(0)``, ``y(0)`` and ``m(0)`` in the plane normal to ``q0`` (8 numbers); the
end conditions ``w(T) = a(T) = 0`` and the two tangential components of ``R(T) e3 - n`` are 8
equations. We solve them by Newton's method (single shooting) with

- an adaptive-step Taylor series integrator of order 20: for a quadratic ODE the Taylor
  coefficients follow from the recursion ``X_(k+1) = (L X_k + S sum_i X_i[A] * X_(k-i)[B]) /
  (k + 1)`` (a Cauchy product), compiled (:mod:`._kernels.rotation`). Its polynomials are
  also the dense output used for sampling and the ODE-residual check; the cost ``J`` is
  filled in afterwards from ``a`` and ``b`` (it feeds back into nothing);
- the Jacobian from the same integration of the dual state (the solution and its
  derivatives along the eight unknowns: the variational equations, which for a quadratic
  system follow the same recursion with the product rule), its columns truncated at
  Taylor order 12 (:data:`.rotation_system._DUAL_ORDER`: a relative error of 1e-7 to 3e-6,
  which only shapes Newton's steps; the residual is the nominal order-20 solution's);
- the initial guess from the linearised problem (the same functional per axis of the
  rotation vector, solved in closed form by :mod:`.translation`; the yaw about the
  normal with a free end, so that a spinning tool is guessed to spin down), or from a
  previous plan (:func:`shifted_unknowns`, Bellman's principle);
- inexact Newton steps (a looser step tolerance while the residual is large, a residual-only
  integration where the step is expected to converge) and a backtracking line search on the
  scaled end residual. Only full-accuracy evaluations declare convergence; an iteration that
  stalls at the integration's noise floor (the end map amplifies rounding by up to
  ``exp(k T)``) below the plan's tolerance has converged too.

Modules: :mod:`.rotation_system` (the system, as a bilinear table and written out),
:mod:`.rotation_shooting` (the shooting map, the guess, Newton), :mod:`.rotation_continuation`,
:mod:`.rotation_envelope`, :mod:`.rotation_reference` (``solve_bvp``, the Euler-Lagrange
operators); this module holds the problem's solution and the solver's stages.

Robustness (:func:`solve_rotation`). Newton from the linearised guess converges only near the
linear regime: at 49 rad/s of tool spin the body-frame cross terms are of the same order as
the linear ones. When it does not, the solver continues from a problem whose guess is exact
(all rates and the tilt scaled by lambda -> 0, or the tilt at rest, a rotation about a fixed
axis) to the given one: natural continuation with adaptive steps and a secant predictor, and
where a branch folds back before lambda = 1 (long t_f with large initial accelerations),
pseudo-arclength continuation through the fold. On 2,000 seeded problems across
:data:`.rotation_envelope.ENVELOPE` (tool spin to 60 rad/s, tumbling to 10 rad/s, tilt to 45
degrees, initial angular acceleration to 50 rad/s^2, t_f to 1 s, k t_f to 6;
:func:`.rotation_envelope.sample_envelope`) every
one converged: 6 % by Newton alone, 91 % by natural continuation, 2.4 % through a fold.
Outside the envelope a failure is ``"outside_envelope"`` with the offending quantities
(:func:`.rotation_envelope.envelope_violation`).

Single shooting is limited by the ``exp(k t)`` modes (``k = sqrt(beta/alpha)``): beyond k T
~ 6 the continuation's predictor errors are amplified faster than its steps shrink (multiple
shooting would lift this). :func:`.rotation_reference.solve_rotation_bvp` solves the same
problem with ``scipy.integrate.solve_bvp`` (the counterpart of MATLAB's bvp4c used in the
paper) as the
reference of tests and benchmarks.
"""

from __future__ import annotations

import bisect
import logging
import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from tosscatch._validate import Array
from tosscatch.errors import PlanningError
from tosscatch.lie.fast import quat_to_rotation, quat_to_rotation_batch
from tosscatch.planning.catch._kernels.rotation import shift_unknowns
from tosscatch.planning.catch.problem import frozen_record
from tosscatch.planning.catch.rotation_continuation import continuation
from tosscatch.planning.catch.rotation_envelope import envelope_violation
from tosscatch.planning.catch.rotation_problem import RotationProblem
from tosscatch.planning.catch.rotation_shooting import (
    ShootingProblem,
    Trajectory,
    cost_coefficients,
    evaluate,
    initial_guess,
    newton,
    setup_problem,
)
from tosscatch.planning.catch.rotation_system import (
    _EPS,
    _N,
    _ORDER,
    _POWERS,
    _Q,
    _W,
)
from tosscatch.planning.catch.translation import X_SWITCH

__all__ = ["RotationProblem", "RotationSolution", "shifted_unknowns", "solve_rotation"]

logger = logging.getLogger(__name__)

IntArray = npt.NDArray[np.intp]


@dataclass(frozen=True)
class RotationSolution:
    """The optimal catch rotation for one catch time.

    Attributes:
        status: ``"ok"`` (converged, recomputed residuals below tolerance),
            ``"solver_failed"`` (inside :data:`.rotation_envelope.ENVELOPE`: a defect to report) or
            ``"outside_envelope"``.
        T: catch time [s].
        alpha, beta: weights.
        R0: initial rotation tool-to-world (3, 3).
        n: the target normal (3,), world.
        mu: the conserved spatial vector ``R z`` (3,) [rad/s^4 weighted].
        unknowns: (b0, y0, s1, s2) (8,) solved initial data.
        cost: J_rot [rad^2/s^5 weighted].
        iterations: Newton iterations.
        end_residual: max scaled end residual of the last Newton iterate.
        t_steps, h_steps: step starts and lengths [s] (S,); S = 0 when the integration
            failed (no trajectory, see :attr:`has_trajectory`).
        coefficients: Taylor coefficients (S, ORDER + 1, 20) of the states per step.
        envelope_violation: '' inside :data:`.rotation_envelope.ENVELOPE`, else the
            quantities outside it (e.g. ``"tumble = 14.2 rad/s > 10 rad/s"``).
        stage: the solver stage that produced it (:func:`solve_rotation`): ``"newton"``,
            ``"continuation"`` or ``"arclength"`` (for a failure: the last one tried).
        omega_end_z: the end angular velocity about the tool's z-axis [rad/s] (see
            :class:`RotationProblem`).
        omega_end_xy: the end angular velocity across it (2,) [rad/s], body (the same).
    """

    status: str
    T: float
    alpha: float
    beta: float
    R0: Array
    n: Array
    mu: Array
    unknowns: Array
    cost: float
    iterations: int
    end_residual: float
    t_steps: Array
    h_steps: Array
    coefficients: Array
    envelope_violation: str = ""
    stage: str = "newton"
    omega_end_z: float = 0.0
    omega_end_xy: Array = field(default_factory=lambda: np.zeros(2))

    @property
    def has_trajectory(self) -> bool:
        """False when the integration failed (no dense output: nothing to sample)."""
        return len(self.t_steps) > 0

    def _locate(self, t: Array) -> tuple[IntArray, Array]:
        if not self.has_trajectory:
            raise PlanningError("rotation", f"has no trajectory (status {self.status!r})")
        idx = np.clip(np.searchsorted(self.t_steps, t, side="right") - 1, 0, len(self.t_steps) - 1)
        return idx, t - self.t_steps[idx]

    def states(self, t: Array | float, derivative: int = 0) -> Array:
        """d^j X / dt^j (j = derivative) at times t in [0, T], (N, 20) from the dense output.

        Raises:
            PlanningError: the solution has no trajectory (see :attr:`has_trajectory`).
        """
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        idx, tau = self._locate(tt)
        return np.einsum("nk,nkj->nj", _weights(tau, derivative), self.coefficients[idx])

    def states_and_rates(self, t: Array) -> tuple[Array, Array]:
        """(X, X') at times t (each (N, 20)), sharing one step lookup (hot path of checks)."""
        tt = np.asarray(t, dtype=float)
        idx, tau = self._locate(tt)
        Cn = self.coefficients[idx]
        powers = tau[:, None] ** _POWERS[None, :]
        X = np.einsum("nk,nkj->nj", powers, Cn)
        dX = np.einsum("nk,nkj->nj", powers[:, :-1] * _POWERS[None, 1:], Cn[:, 1:])
        return X, dX

    def state_and_rotation(self, t: float) -> tuple[Array, Array]:
        """(X(t) (20,), R(t) (3, 3)) at one time t in [0, T] (the hot path of sampling at the
        control rate: the same dense output as :meth:`states` and :meth:`rotation`)."""
        if not self.has_trajectory:
            raise PlanningError("rotation", f"has no trajectory (status {self.status!r})")
        starts = self.t_steps
        i = min(max(int(np.searchsorted(starts, t, side="right")) - 1, 0), len(starts) - 1)
        X = (t - float(starts[i])) ** _POWERS @ self.coefficients[i]
        return X, self.R0 @ quat_to_rotation(X[15:19])

    def rotation(self, t: Array | float) -> Array:
        """R(t) tool-to-world (N, 3, 3)."""
        X = self.states(t)
        return self.R0[None] @ quat_to_rotation_batch(X[:, _Q].T)

    def omega_derivatives(self, t: float, order: int = 5) -> Array:
        """w^(j)(t) for j = 0..order (order + 1, 3) [rad/s^(j+1)] from the dense output."""
        return np.stack([self.states(t, j)[0, _W] for j in range(order + 1)])


def _weights(tau: Array, derivative: int) -> Array:
    """(N, ORDER + 1) weights of the Taylor coefficients for the j-th derivative at tau."""
    k = np.arange(_ORDER + 1)
    fac = np.ones(_ORDER + 1)
    for i in range(derivative):
        fac = fac * np.maximum(k - i, 0)
    expo = np.maximum(k - derivative, 0)
    return fac[None, :] * tau[:, None] ** expo[None, :]


def solve_rotation(
    problem: RotationProblem,
    warm_unknowns: Array | None = None,
    tol: float = 1e-10,
    max_iter: int = 30,
    setup: ShootingProblem | None = None,
) -> RotationSolution:
    """Solve the rotational BVP for a fixed catch time.

    Stages, each tried only if the one before failed:

    1. Newton from ``warm_unknowns`` (a previous plan) or the linearised guess;
    2. natural continuation (:func:`.rotation_continuation.continuation`): a family whose
       initial rates (and alignment angle) are scaled by lambda in (0, 1], from a problem
       whose linearised
       guess is exact to this one, with adaptive steps and a secant predictor;
    3. pseudo-arclength continuation (same module) along the same kind of family,
       through the folds where natural continuation stops.

    Args:
        problem: the problem (its inputs assumed validated by the caller's checks).
        warm_unknowns: (b0, y0, s1, s2) from a previous plan (8,), else the linear guess.
        tol: Newton tolerance on the scaled end residual (rad); an iteration that stalls at
            the integration's noise floor below ``1e-9 min(1, T)`` is accepted as well (the
            plan's residuals are recomputed independently in any case).
        max_iter: Newton iteration limit of the first stage.
        setup: ``setup_problem(problem)`` when the caller has built it already (a warm
            start's :func:`shifted_unknowns` does).

    Returns:
        A :class:`RotationSolution`; status ``"outside_envelope"`` (with
        :attr:`RotationSolution.envelope_violation`) for a failure outside
        :data:`.rotation_envelope.ENVELOPE`.
    """
    if not isinstance(problem, RotationProblem):
        raise PlanningError("problem", f"must be a RotationProblem, got {type(problem).__name__}")
    P = setup_problem(problem) if setup is None else setup
    u = initial_guess(P) if warm_unknowns is None else np.asarray(warm_unknowns, float).copy()
    warm = warm_unknowns is not None
    u, status, it, res, traj = newton(P, u, tol, max_iter, cold=not warm, chord_first=warm)
    stage = "newton"
    if status != "ok":
        logger.debug("rotation: Newton failed from the initial guess, trying continuation")
        u2, status2, it2, res2, traj2, stage = continuation(P, tol)
        it += it2
        if status2 == "ok":
            u, status, res, traj = u2, status2, res2, traj2
    violation = envelope_violation(problem)
    return finish(P, u, status, it, res, traj, violation, stage)


def shifted_unknowns(
    prev: RotationSolution,
    elapsed: float,
    problem: RotationProblem,
    setup: ShootingProblem | None = None,
) -> Array | None:
    """Warm-start unknowns (8,) for a new problem from a solution planned ``elapsed`` s ago.

    By Bellman's principle the remainder of ``prev`` after ``elapsed`` solves the problem
    that starts from its own state there (same normal, catch time ``prev.T - elapsed``), so its
    state at ``elapsed`` gives that problem's unknowns exactly. The new problem differs (a new
    flight estimate moves the catch time and the normal; the tool state is measured): the
    change is taken from the linearised problem, ``u = u_prev(elapsed) + lin(new) -
    lin(remainder)``, which follows the first-order dependence on T, n and the initial rates.
    None when ``prev`` cannot seed this problem (other weights, no trajectory, elapsed outside
    [0, T)). ``setup``: ``setup_problem(problem)`` if the caller has it (to pass on to
    :func:`solve_rotation`).
    """
    alpha, beta = problem.alpha, problem.beta
    if not prev.has_trajectory or prev.alpha != alpha or not 0.0 <= elapsed < prev.T:
        return None
    new = setup_problem(problem) if setup is None else setup
    starts = prev.t_steps.tolist()
    i = min(max(bisect.bisect_right(starts, elapsed) - 1, 0), len(starts) - 1)
    frames = np.concatenate([prev.R0.ravel(), problem.R0.ravel()])
    u = shift_unknowns(
        prev.coefficients[i], elapsed - starts[i], frames, prev.n, prev.T - elapsed,
        prev.omega_end_z, new.q0, new.w0, new.dw0, new.e1, new.e2, new.T, alpha, beta,
        X_SWITCH, float(new.w_end[2]),
    )  # fmt: skip
    return u if all(map(math.isfinite, u.tolist())) else None


def finish(
    P: ShootingProblem,
    u: Array,
    status: str,
    iterations: int,
    res: float,
    traj: Trajectory | None = None,
    violation: str = "",
    stage: str = "newton",
) -> RotationSolution:
    """The solution of unknowns u; ``traj`` is u's trajectory when the caller has it; a
    failure outside the envelope (``violation``, see :func:`envelope_violation`) is reported
    as ``"outside_envelope"``; ``stage`` the solver stage that produced u."""
    if traj is None:
        E = evaluate(P, u, _EPS, False)
        traj = None if E is None else E.traj
    if traj is None:
        status = "solver_failed"
        t_steps, h_steps, C = np.zeros(0), np.zeros(0), np.zeros((0, _ORDER + 1, _N))
        cost = math.nan
    else:
        t_steps, h_steps, C = traj.t, traj.h, traj.C
        cost = cost_coefficients(P, traj)
        # the z-axis must be aligned, not anti-aligned, with the normal
        if _aligned(P.q0, traj.X_end[_Q, 0]) <= 0.0:
            status = "solver_failed"
    mu = P.R0 @ (u[6] * P.e1 + u[7] * P.e2)
    if status != "ok" and violation:
        status = "outside_envelope"
    return frozen_record(RotationSolution, {
        "status": status, "T": P.T, "alpha": P.alpha, "beta": P.beta, "R0": P.R0, "n": P.n,
        "mu": mu, "unknowns": u, "cost": cost, "iterations": iterations,
        "end_residual": res, "t_steps": t_steps, "h_steps": h_steps, "coefficients": C,
        "envelope_violation": violation, "stage": stage, "omega_end_z": float(P.w_end[2]),
        "omega_end_xy": P.w_end[:2].copy(),
    })  # fmt: skip


def _aligned(q0: Array, q: Array) -> float:
    """``q0 . z`` with z the body z-axis at T of the quaternion q (4,) of any norm > 0: the
    third column of :func:`tosscatch.lie.fast.quat_to_rotation`, on plain floats."""
    w, x, y, z = q.tolist()
    s = 1.0 / (w * w + x * x + y * y + z * z)
    a0, a1, a2 = q0.tolist()
    return (
        a0 * 2.0 * s * (x * z + w * y)
        + a1 * 2.0 * s * (y * z - w * x)
        + a2 * (1.0 - 2.0 * s * (x * x + y * y))
    )
