"""The planned toss executed: the toss law with the plan as feed-forward on the arm + grasp DAE.

A loop at the plan's sample rate (1 kHz by default): at each tick the controller (Satici
eqs. (15)-(16) with feed-forward, :class:`tosscatch.control.toss.TossController`, passed in so
that this room does not import the control room) is evaluated half a period ahead (the state
predicted by one Euler step, as :mod:`tosscatch.scenarios.toss` does, which makes the
zero-order hold second order) with the plan interpolated at that time; its torques are held
over ``substeps`` RKMK4 steps of :class:`~tosscatch.grasp.GraspedSystem`. The reference torque
that fixes the redundant arm's null space is the plan's torque plus a joint-space PD towards
the plan's joint motion (``joint_gains``), scaled by the mass matrix.

A controller with a ``tracking_ticks`` (the toss law's) runs the motion's ticks as one
compiled call (:func:`tosscatch.control._kernels.track_ticks`: each tick the one-tick kernel
:func:`~tosscatch.control._kernels.tracking_tick`, the log written into preallocated arrays,
the constraint residual compiled), which stops at a tick it cannot do (a singular system, a
step not finite); that tick is done by the NumPy loop here and the call resumes after it. The
per-tick call (``fused="tick"``) and the NumPy loop (``fused=False``, the reference) stay.

The dough is released at the plan's release tick. Everything the result reports is
recomputed from the logged states: the wrench the fingers really apply at each tick (the
DAE's multipliers under the applied torques) goes through
:func:`~tosscatch.grasp.min_friction_along`, and the logged ``q, qdot, tau`` through
:func:`~tosscatch.robots.limit_usage`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np

from tosscatch._validate import Array
from tosscatch.bodies.dough import DoughState
from tosscatch.grasp import GraspedSystem, GraspState, SystemTerms
from tosscatch.planning.toss.friction_screen import screened_min_friction
from tosscatch.planning.toss.plan import TossPlan, _friction_order
from tosscatch.planning.toss.problem import TossProblem
from tosscatch.robots import LimitUsage, limit_usage

__all__ = ["ExecutedToss", "PlanController", "track_motion", "track_plan"]


class PlanController(Protocol):
    """What :func:`track_plan` needs of a toss controller (eqs. (15)-(16) with feed-forward)."""

    def command(
        self,
        terms: SystemTerms,
        V_so: Array,
        *,
        V_d: Array | None = None,
        Vdot_d: Array | None = None,
        tau_ref: Array | None = None,
    ) -> Any:
        """An object with the torques ``tau`` (n,) [N m]."""
        ...


@dataclass(frozen=True)
class ExecutedToss:
    """The toss as executed, at the control ticks (release last).

    Attributes:
        status: ``ok`` (friction and limits hold on the executed ticks), ``friction_exceeded``,
            ``pulling_finger``, ``limits_exceeded`` or ``non_finite``.
        t, q, qdot, tau: (N,), (N, n) each [s, rad, rad/s, N m].
        V_so: dough body twists (N, 6). F_o: the fingers' wrench per tick (N - 1, 6).
        g_so: dough poses (N, 4, 4). g_st: tool poses (N, 4, 4).
        release_twist_error: ``|V_so - V_release|`` at the release tick.
        twist_error_to_plan: per tick ``|V_so - V_so,plan|`` (N,).
        mu_required: exact least mu for the executed wrenches [-].
        limit_usage: per-joint peak usage of the executed ticks.
        release_state: the dough's state at the release (toss clock).
        constraint_residual: per tick the DAE's constraint residual (velocity and pose).
    """

    status: Literal["ok", "friction_exceeded", "pulling_finger", "limits_exceeded", "non_finite"]
    t: Array
    q: Array
    qdot: Array
    tau: Array
    V_so: Array
    F_o: Array
    g_so: Array
    g_st: Array
    release_twist_error: float
    twist_error_to_plan: Array
    mu_required: float
    limit_usage: LimitUsage
    release_state: DoughState | None
    constraint_residual: Array | None = None  # (N,) max(|A V|, pose error) per tick


_REFERENCE = ("V_so", "Vdot_so", "tau", "q", "qdot")


def _midpoints(motion: Any) -> dict[str, Array]:
    """Per key of :data:`_REFERENCE`, the motion's samples ``i`` and ``i + 1`` interpolated
    half-way, for every ``i`` at once (N, ...) (the last sample is its own midpoint)."""
    out = {}
    for k in _REFERENCE:
        x = np.asarray(getattr(motion, k))
        nxt = np.concatenate((x[1:], x[-1:]))
        out[k] = 0.5 * x + 0.5 * nxt
    return out


def track_motion(
    system: GraspedSystem,
    motion: Any,
    controller: PlanController,
    state: GraspState,
    *,
    substeps: int = 2,
    joint_gains: tuple[float, float] = (400.0, 40.0),
    residuals: bool = False,
    fused: bool | Literal["tick"] = True,
) -> tuple[dict[str, list[Any]], GraspState, bool]:
    """Track a sampled motion on the grasp DAE (module docstring): the toss's and the absorb's.

    Args:
        system: the arm + grasp dynamics.
        motion: samples at the control period with attributes ``t`` (N,) [s] and ``V_so``,
            ``Vdot_so`` (N, 6), ``tau``, ``q``, ``qdot`` (N, n) (a plan's toss samples, or a
            :class:`~tosscatch.planning.toss.JointMotion`).
        controller: the toss law with feed-forward.
        state: the grasp's state at ``motion.t[0]``.
        substeps: RKMK4 steps per control period.
        joint_gains: ``(K_p [1/s^2], K_v [1/s])`` of the null-space reference.
        residuals: also log the DAE's constraint residual at every tick (``"res"``).
        fused: ``True``: the ticks as the controller's one compiled call for a run of them
            (its ``tracking_ticks``, when it has one and the system is compiled; else as
            ``"tick"``); ``"tick"``: each tick as one compiled call (its ``tracking_tick``);
            ``False``: the NumPy loop, the reference the tests compare them with (the
            compiled ticks fall back to it for a tick they decline).

    Returns:
        ``(log, last state, finite)``: per tick ``q, qdot, V, g_so, g_st`` (up to the last
        finite state: the loop stops at a non-finite one), the applied ``tau`` and finger
        wrenches ``F``.
    """
    dt = float(motion.t[1] - motion.t[0])
    halfway = _midpoints(motion)
    ref_rows = np.ascontiguousarray(
        np.hstack([halfway[k].reshape(len(motion.t), -1) for k in _REFERENCE]), dtype=float
    )
    compiled = bool(fused) and system.compiled
    ticks = getattr(controller, "tracking_ticks", None) if compiled and fused is True else None
    if ticks is not None:
        loop = _Loop(system, controller, halfway, dt, substeps, joint_gains, residuals)
        return loop.run(ticks, state, motion.tau[0], ref_rows)
    keys = ("q", "qdot", "tau", "V", "F", "g_so", "g_st") + (("res",) if residuals else ())
    log: dict[str, list[Any]] = {k: [] for k in keys}
    tau = motion.tau[0]
    fast = getattr(controller, "tracking_tick", None) if compiled else None
    for i in range(len(motion.t)):
        if not _finite(state):
            return log, state, False  # the log ends with the last finite state
        log["q"].append(state.q)
        log["qdot"].append(state.qdot)
        log["V"].append(state.V_so)
        log["g_so"].append(state.g_so)
        if i == len(motion.t) - 1:
            log["g_st"].append(system.robot.fk(state.q))
            log["tau"].append(tau)
            if residuals:
                log["res"].append(max(system.residuals(state)))
            break
        done = fast(system, state, tau, ref_rows[i], dt, substeps, joint_gains) if fast else None
        if done is not None:
            tau, F_o, arm, state_next = done
            g_st = arm.g_st.copy()
            res = max(system.residuals(state, arm)) if residuals else math.nan
        else:
            ref = {k: x[i] for k, x in halfway.items()}
            g_st, res, tau, F_o, state_next = _reference_tick(
                system, controller, state, tau, ref, dt, substeps, joint_gains, residuals
            )
        log["g_st"].append(g_st)
        if residuals:
            log["res"].append(res)
        log["tau"].append(tau)
        log["F"].append(F_o)
        state = state_next
    return log, state, True


def _finite(state: GraspState) -> bool:
    return all(np.isfinite(x).all() for x in (state.q, state.qdot, state.V_so))


def _reference_tick(
    system: GraspedSystem, controller: PlanController, state: GraspState, tau: Array,
    ref: dict[str, Array], dt: float, substeps: int, joint_gains: tuple[float, float],
    residuals: bool,
) -> tuple[Array, float, Array, Array, GraspState]:  # fmt: skip
    """One tick by the NumPy path (module docstring) from ``state`` under the previous
    torques ``tau``, ``ref`` the plan at the tick's midpoint: ``(tool pose, residual (NaN
    unless asked), the torques, the fingers' wrench, the state a tick later)``."""
    kp, kv = joint_gains
    terms = system.terms(state)
    # the tool pose of the terms' chain pass (robots.chain): fk(q) to round-off, one pass less
    g_st = terms.arm.g_st.copy()
    res = max(system.residuals(state, terms.arm)) if residuals else math.nan
    mid = system.predict_euler(state, tau, 0.5 * dt)
    mid_terms = system.terms(mid)
    tau_ref = ref["tau"] + mid_terms.arm.M @ (
        kp * (ref["q"] - mid.q) + kv * (ref["qdot"] - mid.qdot)
    )
    cmd = controller.command(
        mid_terms, mid.V_so, V_d=ref["V_so"], Vdot_d=ref["Vdot_so"], tau_ref=tau_ref
    )
    tau = np.asarray(cmd.tau, dtype=float)
    F_o = system.solve(terms, tau).F_o
    for _ in range(substeps):
        state, _ = system.step(state, tau, dt / substeps, drift=False)
    return g_st, res, tau, F_o, state


class _Loop:
    """:func:`track_motion` by a controller's ``tracking_ticks``: runs of ticks in one
    compiled call each, the log in preallocated arrays, a declined tick by the NumPy path."""

    def __init__(
        self, system: GraspedSystem, controller: PlanController, halfway: dict[str, Array],
        dt: float, substeps: int, joint_gains: tuple[float, float], residuals: bool,
    ) -> None:  # fmt: skip
        self.system, self.controller, self.halfway = system, controller, halfway
        self.dt, self.substeps, self.gains, self.residuals = dt, substeps, joint_gains, residuals
        N, n = len(halfway["q"]), system.n
        self.N = N
        self.log: dict[str, Array] = {
            "q": np.empty((N, n)), "qdot": np.empty((N, n)), "tau": np.empty((N, n)),
            "V": np.empty((N, 6)), "F": np.empty((N - 1, 6)), "g_so": np.empty((N, 4, 4)),
            "g_st": np.empty((N, 4, 4)), "res": np.empty(N),
        }  # fmt: skip

    def run(
        self, ticks: Any, state: GraspState, tau: Array, refs: Array
    ) -> tuple[dict[str, list[Any]], GraspState, bool]:
        system, N = self.system, self.N
        inputs = system.motion_inputs(state.t, N, self.dt, self.substeps)
        i = 0
        while True:
            i, why, tau, state = ticks(
                system, state, tau, refs, inputs, i, self.dt, self.gains, self.log,
                self.residuals,
            )  # fmt: skip
            if why == "not_finite":
                return self._lists(i), state, False
            if why == "done":
                break
            ref = {k: x[i] for k, x in self.halfway.items()}
            self._state_row(i, state)
            g_st, res, tau, F_o, state = _reference_tick(
                system, self.controller, state, tau, ref, self.dt, self.substeps, self.gains,
                self.residuals,
            )  # fmt: skip
            self._tick_row(i, g_st, res, tau, F_o)
            i += 1
            if i == N - 1 or not _finite(state):
                break
        if not _finite(state):
            return self._lists(i), state, False
        self._state_row(N - 1, state)  # the last tick: its state, no step
        res = max(system.residuals(state)) if self.residuals else math.nan
        self._tick_row(N - 1, system.robot.fk(state.q), res, tau, None)
        return self._lists(N), state, True

    def _state_row(self, i: int, state: GraspState) -> None:
        log = self.log
        log["q"][i], log["qdot"][i], log["V"][i] = state.q, state.qdot, state.V_so
        log["g_so"][i] = state.g_so

    def _tick_row(self, i: int, g_st: Array, res: float, tau: Array, F_o: Array | None) -> None:
        log = self.log
        log["g_st"][i], log["res"][i], log["tau"][i] = g_st, res, tau
        if F_o is not None:
            log["F"][i] = F_o

    def _lists(self, rows: int) -> dict[str, list[Any]]:
        """The first ``rows`` ticks' log as :func:`track_motion` returns it."""
        keys = ("q", "qdot", "tau", "V", "F", "g_so", "g_st") + (("res",) if self.residuals else ())
        return {k: list(self.log[k][: min(rows, len(self.log[k]))]) for k in keys}


def track_plan(
    problem: TossProblem,
    plan: TossPlan,
    controller: PlanController,
    *,
    substeps: int = 2,
    joint_gains: tuple[float, float] = (400.0, 40.0),
) -> ExecutedToss:
    """Execute ``plan`` on the arm + grasp DAE (module docstring).

    Args:
        problem: the problem the plan solves (robot, dough, grasp, friction).
        plan: the plan; its sample period is the control period.
        controller: the toss law (e.g. ``TossController(K_d, problem.V_release)``).
        substeps: RKMK4 steps per control period.
        joint_gains: ``(K_p [1/s^2], K_v [1/s])`` of the null-space reference.
    """
    system = GraspedSystem(problem.robot, problem.dough, problem.grasp, problem.gravity)
    T = plan.toss
    state: GraspState = system.initial_state(T.q[0], T.qdot[0], t=float(T.t[0]))
    log, state, finite = track_motion(
        system, T, controller, state, substeps=substeps, joint_gains=joint_gains, residuals=True
    )
    return _result(problem, plan, "ok" if finite else "non_finite", log, state)


def _result(
    problem: TossProblem,
    plan: TossPlan,
    status: str,
    log: dict[str, list[Any]],
    state: GraspState,
) -> ExecutedToss:
    n = len(log["q"])
    t = plan.toss.t[:n]
    q, qdot, V = (np.array(log[k]) for k in ("q", "qdot", "V"))
    tau = np.array(log["tau"][:n]) if log["tau"] else np.zeros_like(q)
    if len(tau) < n:
        tau = np.vstack((tau, np.repeat(tau[-1:], n - len(tau), axis=0)))
    F = np.array(log["F"]) if log["F"] else np.zeros((0, 6))
    usage = limit_usage(problem.robot, t, q, qdot, tau)
    req = screened_min_friction(
        problem.grasp, F, problem.torsional_friction, problem.min_normal_force,
        _friction_order(problem, F) if len(F) else np.zeros(0, dtype=np.intp),
    )  # fmt: skip
    final: str = status
    release: DoughState | None = None
    if status == "ok":
        if req.status == "infeasible":
            final = "pulling_finger"
        elif req.mu > problem.mu:
            final = "friction_exceeded"
        elif not usage.within:
            final = "limits_exceeded"
        R = state.g_so[:3, :3]
        release = DoughState(
            p=state.g_so[:3, 3], v=R @ state.V_so[:3], R=R, omega=state.V_so[3:], t=state.t
        )
    return ExecutedToss(
        status=final,  # type: ignore[arg-type]
        t=t,
        q=q,
        qdot=qdot,
        tau=tau,
        V_so=V,
        F_o=F,
        g_so=np.array(log["g_so"]),
        g_st=np.array(log["g_st"]),
        release_twist_error=float(np.linalg.norm(V[-1] - problem.V_release)),
        twist_error_to_plan=np.linalg.norm(V - plan.toss.V_so[:n], axis=1),
        mu_required=req.mu,
        limit_usage=usage,
        release_state=release,
        constraint_residual=np.array(log["res"], dtype=float),
    )
