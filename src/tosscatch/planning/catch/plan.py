"""The catch plan: build a :class:`CatchProblem`, solve it with :func:`plan_catch`.

The plan follows Satici Sec. V-B: the translation with free final time first (closed form,
:mod:`.translation`), then the rotation at that catch time (a BVP on SO(3), :mod:`.rotation`).
A :class:`CatchPlan` can be sampled at any time, reports its costs, its residuals
(:mod:`.residuals`: success is decided by residuals recomputed from the sampled plan, never
by a solver flag), why it failed (:attr:`CatchPlan.reason`) and which constraint holds its
catch time (:attr:`CatchPlan.t_f_bound`), and replans warm-started from a new flight
prediction and tool state.

End conditions (``stop`` mode, Satici's): at t_f the tool is at the catch point ``g(t_f) =
p_d(t_f) - l_h n(t_f)``, at rest (``p' = p'' = 0``, ``omega = omega' = 0``), its z-axis along
the dough's normal, its yaw about it free. The dough arrives moving: the plan reports the
relative velocity and spin at t_f (:attr:`CatchPlan.end_relative_velocity`,
:attr:`CatchPlan.end_relative_spin`). In ``matched`` mode the tool moves with the dough's point
at t_f instead (``p' = g', p'' = g''``, the angular velocity the dough's, tilt rates too, and
``omega'`` zero; derivations in :mod:`.translation`, :mod:`.rotation` and
:mod:`.rotation_matched`): the relative velocity and angular velocity are zero to the plan's
tolerance. With an ``approach`` the plan also reports
its hand's clearance below the dough before contact (:mod:`.approach`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any, cast

import numpy as np

from tosscatch._validate import Array, nonnegative, scalar
from tosscatch.errors import PlanningError
from tosscatch.lie.fast import cross, quat_to_rotation_batch
from tosscatch.planning.catch.approach import Approach, ApproachClearance, approach_clearance
from tosscatch.planning.catch.flight import CatchTarget, FlightPrediction, ToolState
from tosscatch.planning.catch.problem import (
    STATUSES,
    CatchProblem,
    FailedCheck,
    PlanStatus,
    TfBound,
    frozen_record,
)
from tosscatch.planning.catch.residuals import end_target, first_failure, solution_residuals
from tosscatch.planning.catch.rotation import (
    RotationProblem,
    RotationSolution,
    shifted_unknowns,
    solve_rotation,
)
from tosscatch.planning.catch.rotation_matched import solve_rotation_matched
from tosscatch.planning.catch.rotation_shooting import setup_problem
from tosscatch.planning.catch.translation import (
    TranslationSolution,
    admissible_window,
    intersect_intervals,
    solve_translation,
    stationary_t_f,
)

__all__ = [
    "STATUSES",
    "CatchPlan",
    "CatchProblem",
    "PlanSample",
    "PlanSamples",
    "plan_catch",
    "replan_committed",
]

_ROTATION_TOL = 1e-10  # Newton tolerance of the rotation (scaled end residual, rad)


@dataclass(frozen=True)
class PlanSample:
    """The planned tool motion at one time.

    Attributes:
        t: time [s] on the plan's clock.
        T_world_tool: tool pose g_st (4, 4).
        V_body: body twist of the tool [R^T p'; omega] (6,) [m/s, rad/s].
        dV_body: its time derivative [R^T p'' - omega x R^T p'; omega'] (6,) [m/s^2, rad/s^2].
    """

    t: float
    T_world_tool: Array
    V_body: Array
    dV_body: Array


@dataclass(frozen=True)
class PlanSamples:
    """The planned tool motion at N times, as arrays (:meth:`CatchPlan.sample_many`).

    Attributes:
        t: times [s] (N,) on the plan's clock.
        p_world: tool origin (N, 3) [m], world.
        R_world_tool: tool rotation (N, 3, 3), tool-to-world.
        v_world: tool origin velocity (N, 3) [m/s], world.
        a_world: its acceleration (N, 3) [m/s^2], world.
        omega_body: body angular velocity (N, 3) [rad/s].
        omega_dot_body: its derivative (N, 3) [rad/s^2].
        V_body: body twists ``[R^T p'; omega]`` (N, 6), as :attr:`PlanSample.V_body`.
        dV_body: their derivatives (N, 6), as :attr:`PlanSample.dV_body`.
    """

    t: Array
    p_world: Array
    R_world_tool: Array
    v_world: Array
    a_world: Array
    omega_body: Array
    omega_dot_body: Array
    V_body: Array
    dV_body: Array

    @property
    def T_world_tool(self) -> Array:
        """Tool poses (N, 4, 4)."""
        T = np.zeros((len(self.t), 4, 4))
        T[:, :3, :3] = self.R_world_tool
        T[:, :3, 3] = self.p_world
        T[:, 3, 3] = 1.0
        return T


@dataclass(frozen=True)
class CatchPlan:
    """An optimal catch trajectory (or the reason why there is none).

    Attributes:
        status: one of :data:`STATUSES`.
        t_f: catch time [s] (nan without a plan).
        problem: the problem that was solved.
        translation: the translational solution.
        rotation: the rotational solution (None when there is no catch time).
        cost_translation: J_trans [m^2/s^5 weighted] (nan without a plan).
        cost_rotation: J_rot [rad^2/s^5 weighted] (nan without a plan).
        residuals: recomputed residuals (see :func:`plan_catch`).
        iterations: ``translation_evaluations`` (J(T) evaluations) and ``rotation_newton``.
        reason: why the plan failed (None when ``ok``): the check, its value and tolerance.
        clearance: the approach's clearance (None when the problem has no ``approach``).
        t_f_constraint: ``"clearance"`` when the approach check moved t_f off J's minimiser
            over the window, else ``""`` (see :attr:`t_f_bound`).
        committed_bound: the bound of the plan that committed this plan's catch time
            (:func:`replan_committed`; None when t_f was chosen here).
    """

    status: PlanStatus
    t_f: float
    problem: CatchProblem
    translation: TranslationSolution
    rotation: RotationSolution | None
    cost_translation: float
    cost_rotation: float
    residuals: Mapping[str, float] = field(default_factory=dict)
    iterations: Mapping[str, int] = field(default_factory=dict)
    reason: FailedCheck | None = None
    clearance: ApproachClearance | None = None
    t_f_constraint: str = ""
    committed_bound: TfBound | None = None

    @property
    def ok(self) -> bool:
        """True when the plan is a verified success."""
        return self.status == "ok"

    def _require_trajectory(self) -> RotationSolution:
        if not self.ok:
            raise PlanningError(
                "plan", f"failed (status {self.status!r}: {self.reason}); it cannot be sampled"
            )
        assert self.rotation is not None
        return self.rotation

    def sample(self, t: float) -> PlanSample:
        """The planned tool pose, body twist and its derivative at time t [s] >= 0.

        After t_f the tool rests at the catch pose in ``stop`` mode; a ``matched`` plan ends at
        t_f (contact: what follows is another phase's).

        Raises:
            PlanningError: t negative or non-finite, after t_f in ``matched`` mode, or the plan
                failed (its status and :attr:`reason` in the message).
        """
        tt = scalar(t, "t", PlanningError)
        if tt < 0.0:
            raise PlanningError("t", f"must be >= 0 [s], got {tt}")
        rotation = self._require_trajectory()
        self._check_end(tt)
        return self._sample(rotation, tt)

    def _check_end(self, t_last: float) -> None:
        # (a rounding's worth beyond t_f is t_f: times summed up to t_f land there)
        if self.problem.mode == "matched" and t_last > self.t_f + 1e-12 * max(1.0, self.t_f):
            raise PlanningError(
                "t", f"must be <= t_f = {self.t_f:.6g} s in matched mode (the plan ends at contact)"
            )

    def _sample(self, rotation: RotationSolution, tt: float) -> PlanSample:
        rest = tt >= self.t_f and self.problem.mode == "stop"
        tc = min(tt, self.t_f)
        D = self.translation.jet(tc)  # (3, 3): p, p', p''
        X, R = rotation.state_and_rotation(tc)
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = D[0]
        if rest:
            return PlanSample(tt, T, np.zeros(6), np.zeros(6))
        V = np.empty(6)
        dV = np.empty(6)
        v_body = D[1] @ R  # R^T p'
        V[:3] = v_body
        V[3:] = X[0:3]
        dV[:3] = D[2] @ R - cross(X[0:3], v_body)
        dV[3:] = X[3:6]
        return PlanSample(tt, T, V, dV)

    def sample_many(self, times: Array) -> PlanSamples:
        """:meth:`sample` at many times (N,) [s] >= 0, as arrays (vectorised).

        Raises:
            PlanningError: a time negative or non-finite, or the plan failed.
        """
        tt = np.asarray(times, dtype=float).reshape(-1)
        if not np.all(np.isfinite(tt)) or np.any(tt < 0.0):
            raise PlanningError("times", "must be finite and >= 0 [s]")
        rotation = self._require_trajectory()
        if len(tt):
            self._check_end(float(np.max(tt)))
        tc = np.minimum(tt, self.t_f)
        moving = ((tt < self.t_f) | (self.problem.mode == "matched"))[:, None]
        D = self.translation.derivatives(tc, 2)  # (3, N, 3): p, p', p''
        X, _ = rotation.states_and_rates(tc)
        R = rotation.R0[None] @ quat_to_rotation_batch(X[:, 15:19].T)
        v, a = D[1] * moving, D[2] * moving
        w, dw = X[:, 0:3] * moving, X[:, 3:6] * moving
        v_body = np.einsum("nji,nj->ni", R, v)
        a_body = np.einsum("nji,nj->ni", R, a)
        V = np.concatenate([v_body, w], axis=1)
        dV = np.concatenate([a_body - np.cross(w, v_body), dw], axis=1)
        return PlanSamples(tt, D[0], R, v, a, w, dw, V, dV)

    @property
    def tool_pose_f(self) -> Array:
        """Tool pose at the catch (4, 4) (nan without a trajectory)."""
        if self.rotation is None or not self.rotation.has_trajectory:
            return np.full((4, 4), math.nan)
        return self._sample(self.rotation, self.t_f).T_world_tool

    @property
    def dough_pose_f(self) -> Array:
        """Predicted dough pose at the catch (4, 4) (nan without a catch time)."""
        if not math.isfinite(self.t_f):
            return np.full((4, 4), math.nan)
        T = np.eye(4)
        T[:3, :3] = self.problem.flight.R(self.t_f)
        T[:3, 3] = self.problem.flight.p(self.t_f)
        return T

    @property
    def end_relative_velocity(self) -> Array:
        """Tool velocity minus the velocity of the dough's point at the tool, at t_f (3,)
        [m/s], world (nan without a catch time). In ``stop`` mode that is ``-g'(t_f)``."""
        if not math.isfinite(self.t_f):
            return np.full(3, math.nan)
        v_tool = np.zeros(3) if self.rotation is None else self.translation.jet(self.t_f)[1]
        return v_tool - self.problem.catch_velocity(self.t_f)

    @property
    def end_relative_angular_velocity(self) -> Array:
        """Tool angular velocity minus the dough's at t_f (3,) [rad/s], world (nan without a
        trajectory): about the normal the relative spin, across it the tilt-rate difference."""
        if self.rotation is None or not self.rotation.has_trajectory:
            return np.full(3, math.nan)
        X, R = self.rotation.state_and_rotation(self.t_f)
        flight = self.problem.flight
        return np.asarray(R @ X[0:3] - flight.R(self.t_f) @ flight.omega(self.t_f))

    @property
    def end_relative_spin(self) -> float:
        """Tool angular velocity about the dough's normal minus the dough's, at t_f [rad/s]
        (nan without a trajectory)."""
        if self.rotation is None or not self.rotation.has_trajectory:
            return math.nan
        X, R = self.rotation.state_and_rotation(self.t_f)
        flight = self.problem.flight
        n = flight.normal(self.t_f)
        spin_dough = float(flight.R(self.t_f) @ flight.omega(self.t_f) @ n)
        return float((R @ X[0:3]) @ n) - spin_dough

    @functools.cached_property
    def t_f_bound(self) -> TfBound:
        """Which constraint holds t_f at a window edge (computed on first access; a committed
        catch time reports the bound of the plan that chose it)."""
        if self.committed_bound is not None:
            return self.committed_bound
        return _tf_bound(self)

    def replan(
        self,
        prediction: FlightPrediction,
        tool_state: ToolState,
        elapsed: float = 0.0,
        t_f_mode: str = "free",
    ) -> CatchPlan:
        """Plan again from a new prediction and tool state, warm-started from this plan.

        Args:
            prediction: the new flight prediction (t = 0 is now).
            tool_state: the tool state now.
            elapsed: time [s] >= 0 since this plan's t = 0 (shifts the warm start).
            t_f_mode: ``"free"``: optimise the catch time again; ``"fixed"``: keep this plan's
                catch time (:func:`replan_committed`).
        """
        if t_f_mode not in ("free", "fixed"):
            raise PlanningError("t_f_mode", f"must be 'free' or 'fixed', got {t_f_mode!r}")
        reach = self.problem.reach
        shifted = None if reach is None else reach.shifted(elapsed)
        if (
            type(self.problem) is CatchProblem
            and isinstance(prediction, FlightPrediction)
            and isinstance(tool_state, ToolState)
        ):  # the other fields were checked when this plan's problem was built
            new = {"flight": prediction, "tool": tool_state, "reach": shifted}
            problem = frozen_record(CatchProblem, {**vars(self.problem), **new})
        else:  # (raises the field's error)
            problem = replace(self.problem, flight=prediction, tool=tool_state, reach=shifted)
        if t_f_mode == "fixed":
            return replan_committed(self, problem, elapsed)
        return plan_catch(problem, warm_start=self, elapsed=elapsed)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (see docs/plan_format.md)."""
        return _plan_dict(self)


def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _plan_dict(plan: CatchPlan) -> dict[str, Any]:
    def pose(T: Array) -> dict[str, Any] | None:
        if not np.all(np.isfinite(T)):
            return None
        return {"p": T[:3, 3].tolist(), "R": T[:3, :3].tolist()}

    rel_v = plan.end_relative_velocity
    rel_w = plan.end_relative_angular_velocity
    reason = plan.reason
    return {
        "status": plan.status,
        "mode": plan.problem.mode,
        "reason": None
        if reason is None
        else {
            "check": reason.check,
            "value": _num(reason.value),
            "tolerance": _num(reason.tolerance),
            "detail": reason.detail,
        },
        "envelope_violation": (
            plan.rotation.envelope_violation if plan.rotation is not None else ""
        ),
        "t_f": _num(plan.t_f),
        "cost_translation": _num(plan.cost_translation),
        "cost_rotation": _num(plan.cost_rotation),
        "tool_pose_f": pose(plan.tool_pose_f),
        "dough_pose_f": pose(plan.dough_pose_f),
        "end_relative_velocity": None if not np.all(np.isfinite(rel_v)) else rel_v.tolist(),
        "end_relative_spin": _num(plan.end_relative_spin),
        "end_relative_angular_velocity": (
            None if not np.all(np.isfinite(rel_w)) else rel_w.tolist()
        ),
        "clearance": None if plan.clearance is None else plan.clearance.to_dict(),
        "active_bound": plan.translation.active_bound or None,
        "t_f_bound": plan.t_f_bound.to_dict() if math.isfinite(plan.t_f) else None,
        "window": [list(w) for w in plan.translation.window],
        "residuals": {k: _num(v) for k, v in plan.residuals.items()},
        "iterations": dict(plan.iterations),
        "alpha": plan.problem.alpha,
        "beta": plan.problem.weights[1],
        "l_h": plan.problem.l_h,
    }


def plan_catch(
    problem: CatchProblem, warm_start: CatchPlan | None = None, elapsed: float = 0.0
) -> CatchPlan:
    """Solve a catch problem (Satici Sec. V-B: translation, then rotation at its t_f).

    Args:
        problem: the problem.
        warm_start: a previous plan of the same catch; its catch time (shifted by
            ``elapsed``) seeds the translation and its rotational state at ``elapsed``
            seeds the rotational Newton iteration.
        elapsed: time [s] since ``warm_start`` was planned.

    Returns:
        A :class:`CatchPlan`. Residual keys: ``bc0_p, bc0_v, bc0_a, bcf_p, bcf_v, bcf_a``
        (translation), ``ode_translation``, ``stationarity`` (|dJ/dt_f| t_f / J at an interior
        t_f, 0 at a window end where the sign is right), ``bc0_R, bc0_omega, bc0_omega_dot,
        bcf_normal`` (angle [rad] between the tool z-axis and the dough normal),
        ``bcf_omega, bcf_omega_dot, natural_yaw`` (free-yaw condition, relative),
        ``ode_rotation`` (relative), ``quaternion_norm``.

    Raises:
        PlanningError: ``problem`` is not a CatchProblem, or ``elapsed`` is negative.
    """
    if not isinstance(problem, CatchProblem):
        raise PlanningError("problem", f"must be a CatchProblem, got {type(problem).__name__}")
    el = nonnegative(elapsed, "elapsed", PlanningError)
    if warm_start is not None and not isinstance(warm_start, CatchPlan):
        raise PlanningError("warm_start", "must be a CatchPlan or None")
    warm = warm_start if warm_start is not None and warm_start.ok else None
    target = problem.flight.catch_target(problem.l_h)
    plan = _solve(problem, target, warm, el)
    if plan.ok and problem.approach is not None:
        return _keep_clear(plan, problem.approach, target)
    return plan


def replan_committed(plan: CatchPlan, problem: CatchProblem, elapsed: float) -> CatchPlan:
    """The fixed-final-time re-solve of ``problem`` at ``plan``'s absolute catch time.

    Why not re-optimise t_f at every replan. On an exact model a free-time re-solve from a
    state on the optimal path returns the same absolute t_f (Bellman's principle); the
    planner satisfies that: on the default run (seed 0) a free replan from the plan's own
    state with the plan's own prediction (rebased) reproduces t_f to 1e-5 s at every frame,
    so neither the slope nor the rotation (solved after the translation, at its t_f) nor the
    osculation (at the current t_f) moves it. The drift comes from the estimate's changes,
    amplified by the shape of J(T): in ``matched`` mode the end conditions follow the dough's
    point ``g = p_d - l_h n``, whose normal precesses (``g'' = -gamma e3 - l_h n''``), so J(T)
    is rippled with local minima one precession period ``2 pi / |Omega|`` apart (0.064 s: a
    flat disc spinning at 49 rad/s precesses at about twice that) that differ by about 1 %.
    A change of the estimated fall speed of 0.05 m/s (the first camera-based replan) moved the
    global minimiser from 0.215 s to 0.340 s after the release; later replans hop between
    ripples until the catch time sits on the reach ball's upper edge (0.374 s).

    Keeping the committed time is therefore the re-solve of the same end conditions, only
    from the new estimate; a time no longer admissible (outside the new window, or no longer
    positive) falls back to the free re-solve warm-started from ``plan``.

    The approach is checked again on the re-solve: a new estimate moves the dough's path
    against the hand (on the UR5's default run, seed 0, 20 fixed-time replans lowered the
    planned clearance from the first plan's 5.00 mm to 4.47 mm). When the committed time no
    longer keeps the margin, the catch time moves to the nearest admissible time that does
    (:func:`_nearest_clear`), inside the committed time's window interval, so the catch stays
    on the same ripple of J(T); when none does, the re-solve is returned as
    ``approach_collides`` (the caller keeps its previous plan).
    """
    target = problem.flight.catch_target(problem.l_h)
    T = plan.t_f - elapsed
    _, window = _window_of(problem, target)
    interval = next(((lo, hi) for lo, hi in window if lo <= T <= hi), None)
    if interval is None:
        return plan_catch(problem, warm_start=plan, elapsed=elapsed)
    fixed = _solve(problem, target, plan, elapsed, (T, "fixed"))
    fixed = replace(fixed, committed_bound=plan.t_f_bound)
    if not fixed.ok or problem.approach is None:
        return fixed
    clear = approach_clearance(fixed, problem.approach)
    if clear.ok:
        return replace(fixed, clearance=clear)
    return _nearest_clear(replace(fixed, clearance=clear), problem.approach, target, interval)


def _window_of(problem: CatchProblem, target: CatchTarget) -> tuple[str, list[tuple[float, float]]]:
    """The status and admissible catch-time intervals [s] of ``problem``."""
    ws = None
    if problem.workspace is not None:
        ws = (tuple(float(x) for x in problem.workspace.center), problem.workspace.radius)
    status, window = admissible_window(target, problem.t_min, problem.t_max, ws)
    if status == "ok" and problem.reach is not None:
        window = intersect_intervals(window, problem.reach.intervals)
    return status, window


def _solve(
    problem: CatchProblem,
    target: CatchTarget,
    warm: CatchPlan | None,
    elapsed: float,
    fixed_t_f: tuple[float, str] | None = None,
) -> CatchPlan:
    """The verified plan: translation (free t_f, or ``fixed_t_f`` = (t_f, bound)), rotation."""
    warm_t = None if warm is None else warm.t_f - elapsed
    trans = _translation(problem, target, warm_t, fixed_t_f)
    iterations = {"translation_evaluations": trans.evaluations, "rotation_newton": 0}
    if trans.status != "ok":
        return CatchPlan(
            cast(PlanStatus, trans.status), math.nan, problem, trans, None, math.nan, math.nan,
            MappingProxyType({}), MappingProxyType(iterations),
            _translation_failure(problem, target, trans),
        )  # fmt: skip
    n = problem.flight.normal(trans.t_f)  # (shared by the rotation and the end target)
    rot = _rotation(problem, trans.t_f, n, None if warm is None else warm.rotation, elapsed)
    iterations["rotation_newton"] = rot.iterations
    end = end_target(problem, trans.t_f, n)  # shared by the residuals and their tolerances
    residuals = solution_residuals(problem, trans, rot, end)
    if rot.status != "ok":
        reason: FailedCheck | None = _rotation_failure(rot)
    else:
        reason = first_failure(residuals, problem, trans, end)
    status = rot.status if reason is None or rot.status != "ok" else "solver_failed"
    return frozen_record(CatchPlan, {
        "status": status, "t_f": trans.t_f, "problem": problem, "translation": trans,
        "rotation": rot, "cost_translation": trans.cost, "cost_rotation": rot.cost,
        "residuals": MappingProxyType(residuals), "iterations": MappingProxyType(iterations),
        "reason": reason, "clearance": None, "t_f_constraint": "", "committed_bound": None,
    })  # fmt: skip


_CLEARANCE_GRID = 24  # candidate catch times per window interval when the approach collides
_CLEARANCE_BISECTIONS = 24  # bisection steps on the edge of the clearance (about 1e-8 t_f)


def _keep_clear(plan: CatchPlan, approach: Approach, target: CatchTarget) -> CatchPlan:
    """The plan if its approach keeps the margin, else the admissible t_f of least J_trans
    whose approach does (on a grid per window interval, then bisected to the edge of the
    clearance towards the unconstrained choice), else status ``"approach_collides"``."""
    clear = approach_clearance(plan, approach)
    if clear.ok:
        return replace(plan, clearance=clear)
    problem = plan.problem
    t_0 = plan.t_f

    def fixed(T: float) -> tuple[CatchPlan, ApproachClearance | None]:
        side = "lower" if t_0 < T else "upper"
        p = _solve(problem, target, None, 0.0, (T, side))
        return p, (approach_clearance(p, approach) if p.ok else None)

    grid = [
        float(T) for lo, hi in plan.translation.window for T in np.linspace(lo, hi, _CLEARANCE_GRID)
    ]
    tried = [(T, *fixed(T)) for T in grid]
    good = [(T, p, c) for T, p, c in tried if c is not None and c.ok]
    ok_at = {T for T, _, _ in good}
    if not good:
        best = max((c.minimum for _, _, c in tried if c is not None), default=clear.minimum)
        return replace(
            plan, status="approach_collides", clearance=clear,
            reason=FailedCheck(
                "clearance", best, approach.margin,
                f"the hand comes within {clear.minimum:.4g} m of the dough's lower face before "
                f"contact at t_f = {t_0:.4g} s, and at best {best:.4g} m at the other "
                f"admissible catch times (margin {approach.margin:.4g} m)",
            ),
        )  # fmt: skip
    T_ok, p_ok, c_ok = min(good, key=lambda g: g[1].cost_translation)
    assert c_ok is not None
    i = grid.index(T_ok)
    j = i - 1 if T_ok > t_0 else i + 1  # the neighbour towards the unconstrained choice
    if 0 <= j < len(grid) and grid[j] not in ok_at:
        T_bad = grid[j]
        for _ in range(_CLEARANCE_BISECTIONS):
            T_mid = 0.5 * (T_ok + T_bad)
            p_mid, c_mid = fixed(T_mid)
            if c_mid is not None and c_mid.ok:
                T_ok, p_ok, c_ok = T_mid, p_mid, c_mid
            else:
                T_bad = T_mid
    return replace(p_ok, clearance=c_ok, t_f_constraint="clearance")


_SHIFT_STEPS = 16  # trial shifts of a committed catch time, each way, across its interval
_EDGE_ITERATIONS = 12  # regula falsi (Illinois) steps on the edge of the clearance
_EDGE_TOL = 1e-5  # [m] the shifted plan's clearance at most this much above the margin


def _nearest_clear(
    plan: CatchPlan, approach: Approach, target: CatchTarget, interval: tuple[float, float]
) -> CatchPlan:
    """The fixed-time plan at the admissible time nearest to ``plan.t_f`` (in ``interval``)
    whose approach keeps the margin, else ``plan`` with status ``"approach_collides"``.

    Trial times step away from t_f on both sides in increments of 1/16 of the distance to
    the interval's ends (the nearer side first), and the first good one is moved to the
    clearance's edge against its bad neighbour (:func:`_clear_edge`), so the shift is the
    least the margin needs.
    """
    assert plan.clearance is not None
    problem, t_0, margin = plan.problem, plan.t_f, approach.margin

    def fixed(T: float) -> tuple[CatchPlan, float]:
        """The plan at T and its clearance above the margin [m] (-inf: no plan)."""
        p = _solve(problem, target, plan, 0.0, (T, "lower" if t_0 < T else "upper"))
        if not p.ok:
            return p, -math.inf
        c = approach_clearance(p, approach)
        return replace(p, clearance=c), c.minimum - margin

    lo, hi = interval
    last = {lo: (t_0, plan.clearance.minimum - margin), hi: (t_0, plan.clearance.minimum - margin)}
    for i in range(1, _SHIFT_STEPS + 1):
        for end in sorted((lo, hi), key=lambda e: abs(e - t_0)):
            T_try = t_0 + (end - t_0) * i / _SHIFT_STEPS
            p_try, g_try = fixed(T_try)
            if g_try >= 0.0:
                edge = _clear_edge(fixed, (T_try, p_try, g_try), last[end])
                return replace(edge, t_f_constraint="clearance")
            last[end] = (T_try, g_try)
    return replace(
        plan, status="approach_collides",
        reason=FailedCheck(
            "clearance", plan.clearance.minimum, margin,
            f"the hand comes within {plan.clearance.minimum:.4g} m of the dough's lower face "
            f"before contact at the committed t_f = {t_0:.4g} s, and no admissible time in "
            f"[{lo:.4g}, {hi:.4g}] s keeps the margin {margin:.4g} m",
        ),
    )  # fmt: skip


def _clear_edge(
    fixed: Callable[[float], tuple[CatchPlan, float]],
    good: tuple[float, CatchPlan, float],
    bad: tuple[float, float],
) -> CatchPlan:
    """The plan between a good time (clearance excess >= 0) and a bad one (< 0) whose excess
    is within ``_EDGE_TOL`` of 0: regula falsi with the Illinois halving (a failed solve,
    excess -inf, bisects instead)."""
    (T_g, p_g, g_g), (T_b, g_b) = good, bad
    f_g, f_b, kept = g_g, g_b, ""  # the secant's values (Illinois-halved) and the side kept
    for _ in range(_EDGE_ITERATIONS):
        if g_g <= _EDGE_TOL or abs(T_g - T_b) <= 1e-9 * max(1.0, abs(T_g)):
            break
        T = T_g - f_g * (T_g - T_b) / (f_g - f_b) if math.isfinite(f_b) else 0.5 * (T_g + T_b)
        p, g = fixed(T)
        if g >= 0.0:
            T_g, p_g, g_g, f_g = T, p, g, g
            f_b = 0.5 * f_b if kept == "bad" else f_b
            kept = "bad"
        else:
            T_b, f_b = T, g
            f_g = 0.5 * f_g if kept == "good" else f_g
            kept = "good"
    return p_g


def _translation(
    problem: CatchProblem,
    target: CatchTarget,
    warm_t_f: float | None,
    fixed_t_f: tuple[float, str] | None = None,
) -> TranslationSolution:
    tool = problem.tool
    ws = None
    if problem.workspace is not None:
        ws = (tuple(problem.workspace.center.tolist()), problem.workspace.radius)
    alpha, beta = problem.weights
    return solve_translation(
        alpha, beta, tool.p, tool.v, tool.a, target, problem.t_min, problem.t_max, ws,
        warm_t_f=warm_t_f, matched=problem.mode == "matched", fixed_t_f=fixed_t_f,
        reach=None if problem.reach is None else problem.reach.intervals,
    )  # fmt: skip


def _rotation_problem(problem: CatchProblem, t_f: float, n: Array) -> RotationProblem:
    """The :class:`RotationProblem` at the catch time t_f [s] > 0 (a time of the window) to
    the normal n (3,), from the problem's checked tool state and weights
    (:func:`.problem.frozen_record`: its own checks, shapes and weights, hold already)."""
    tool = problem.tool
    alpha, beta = problem.weights
    spin = problem.end_spin(t_f) if problem.mode == "matched" else 0.0
    return frozen_record(RotationProblem, {
        "R0": tool.R, "omega0": tool.omega, "omega_dot0": tool.omega_dot, "n": n,
        "T": float(t_f), "alpha": alpha, "beta": beta, "omega_end_z": spin,
        "omega_end_xy": np.zeros(2),
    })  # fmt: skip


def _rotation(
    problem: CatchProblem, t_f: float, n: Array, warm: RotationSolution | None, elapsed: float
) -> RotationSolution:
    """The rotation at the catch time t_f [s] to the dough's normal n (3,) there."""
    rp = _rotation_problem(problem, t_f, n)
    P = setup_problem(rp)  # shared by the warm start and the solve
    warm_u = None if warm is None else shifted_unknowns(warm, elapsed, rp, P)
    if problem.mode == "matched":  # the dough's full angular velocity (tilt rates too)
        omega_world = problem.flight.R(t_f) @ problem.flight.omega(t_f)
        warm_xy = None if warm_u is None or warm is None else warm.omega_end_xy
        return solve_rotation_matched(rp, omega_world, warm_u, warm_xy, tol=_ROTATION_TOL)
    rot = solve_rotation(rp, warm_unknowns=warm_u, tol=_ROTATION_TOL, setup=P)
    if rot.status != "ok" and warm_u is not None:
        rot = solve_rotation(rp, tol=_ROTATION_TOL, setup=P)
    return rot


def _translation_failure(
    problem: CatchProblem, target: CatchTarget, trans: TranslationSolution
) -> FailedCheck:
    """The check behind a translation status other than ``ok``."""
    if trans.status == "no_admissible_time":
        vz, gam = target.v0[2], target.gravity
        t_desc = vz / gam if gam > 0.0 else (math.inf if vz > 0.0 else 0.0)
        return FailedCheck(
            "descends", t_desc, problem.t_max,
            f"the dough descends only from t = {t_desc:.4g} s, after t_max = "
            f"{problem.t_max:.4g} s",
        )  # fmt: skip
    if trans.status == "unreachable" and problem.workspace is not None:
        ws = problem.workspace
        vz, gam = target.v0[2], target.gravity
        lo = max(problem.t_min, vz / gam) if gam > 0.0 else problem.t_min
        times = np.linspace(lo, problem.t_max, 257)
        dist = min(float(np.linalg.norm(problem.catch_point(t) - ws.center)) for t in times)
        return FailedCheck(
            "workspace", dist, ws.radius,
            f"the catch point comes no closer than {dist:.4g} m to the workspace centre "
            f"while the dough descends (radius {ws.radius:.4g} m)",
        )  # fmt: skip
    if trans.status == "unreachable" and problem.reach is not None:
        return FailedCheck(
            "reach", math.nan, math.nan,
            "the arm reaches no catch pose from its joints while the dough descends (joint "
            f"reach intervals {[tuple(round(x, 4) for x in w) for w in problem.reach.intervals]}"
            " s)",
        )  # fmt: skip
    return FailedCheck(
        "translation_finite", math.nan, math.nan,
        "the translation's closed form is not finite at the catch time",
    )  # fmt: skip


def _rotation_failure(rot: RotationSolution) -> FailedCheck:
    detail = (
        f"the rotation's Newton iteration ended at a scaled end residual of "
        f"{rot.end_residual:.3g} rad (tolerance {_ROTATION_TOL:g}) after {rot.iterations} "
        f"iterations (stage {rot.stage})"
    )
    if rot.envelope_violation:
        detail += f"; outside the solver's envelope: {rot.envelope_violation}"
    return FailedCheck("rotation_end_residual", rot.end_residual, _ROTATION_TOL, detail)


def _tf_bound(plan: CatchPlan) -> TfBound:
    """The active edge of t_f, the constraint that sets it and J's stationary point."""
    trans, problem = plan.translation, plan.problem
    if not math.isfinite(plan.t_f):
        return TfBound("none", "", math.nan)
    side = trans.active_bound
    if side == "":
        return TfBound("none", "", plan.t_f)
    target = problem.flight.catch_target(problem.l_h)
    vz, gam = target.v0[2], target.gravity
    t_f = plan.t_f
    reach_edge = "" if problem.reach is None else problem.reach.edge(t_f, side)
    if plan.t_f_constraint:
        constraint = plan.t_f_constraint
    elif reach_edge:
        constraint = reach_edge
    elif side == "lower":
        if t_f == problem.t_min:
            constraint = "t_min"
        elif gam > 0.0 and t_f == max(problem.t_min, vz / gam):
            constraint = "descends"
        else:
            constraint = "workspace"
    else:
        constraint = "t_max" if t_f == problem.t_max else "workspace"
    tool = problem.tool
    alpha, beta = problem.weights
    t_star = stationary_t_f(
        alpha, beta, tool.p, tool.v, tool.a, target, problem.t_min, problem.t_max,
        matched=problem.mode == "matched",
    )  # fmt: skip
    return TfBound("lower" if side == "lower" else "upper", constraint, t_star)
