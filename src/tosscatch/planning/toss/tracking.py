"""The planned toss executed: the toss law with the plan as feed-forward on the arm + grasp DAE.

A loop at the plan's sample rate (1 kHz by default): at each tick the controller (Satici
eqs. (15)-(16) with feed-forward, :class:`tosscatch.control.toss.TossController`, passed in so
that this room does not import the control room) is evaluated half a period ahead (the state
predicted by one Euler step, as :mod:`tosscatch.scenarios.toss` does, which makes the
zero-order hold second order) with the plan interpolated at that time; its torques are held
over ``substeps`` RKMK4 steps of :class:`~tosscatch.grasp.GraspedSystem`. The reference torque
that fixes the redundant arm's null space is the plan's torque plus a joint-space PD towards
the plan's joint motion (``joint_gains``), scaled by the mass matrix.

A controller with a ``tracking_tick`` (the toss law's) runs each tick as one compiled call
(:func:`tosscatch.control._kernels.tracking_tick`); the NumPy loop here stays as the
reference (``fused=False``) and takes the ticks that call declines (a singular system).

The dough is released at the plan's release tick. Everything the result reports is
recomputed from the logged states: the wrench the fingers really apply at each tick (the
DAE's multipliers under the applied torques) goes through
:func:`~tosscatch.grasp.min_friction_along`, and the logged ``q, qdot, tau`` through
:func:`~tosscatch.robots.limit_usage`.
"""

from __future__ import annotations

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
    fused: bool = True,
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
        fused: each tick as the controller's one compiled call (its ``tracking_tick``,
            when it has one and the system is compiled); ``False``: the NumPy loop, the
            reference the tests compare it with (the fused tick falls back to it where it
            returns ``None``).

    Returns:
        ``(log, last state, finite)``: per tick ``q, qdot, V, g_so, g_st`` (up to the last
        finite state: the loop stops at a non-finite one), the applied ``tau`` and finger
        wrenches ``F``.
    """
    dt = float(motion.t[1] - motion.t[0])
    kp, kv = joint_gains
    keys = ("q", "qdot", "tau", "V", "F", "g_so", "g_st") + (("res",) if residuals else ())
    log: dict[str, list[Any]] = {k: [] for k in keys}
    tau = motion.tau[0]
    halfway = _midpoints(motion)
    fast = getattr(controller, "tracking_tick", None) if fused and system.compiled else None
    ref_rows = np.ascontiguousarray(
        np.hstack([halfway[k].reshape(len(motion.t), -1) for k in _REFERENCE]), dtype=float
    )
    for i in range(len(motion.t)):
        if not all(np.isfinite(x).all() for x in (state.q, state.qdot, state.V_so)):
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
            log["g_st"].append(arm.g_st.copy())
            if residuals:
                log["res"].append(max(system.residuals(state, arm)))
            log["tau"].append(tau)
            log["F"].append(F_o)
            state = state_next
            continue
        terms = system.terms(state)
        # the tool pose of the terms' chain pass (robots.chain): fk(q) to round-off, one pass less
        log["g_st"].append(terms.arm.g_st.copy())
        if residuals:
            log["res"].append(max(system.residuals(state, terms.arm)))
        mid = system.predict_euler(state, tau, 0.5 * dt)
        mid_terms = system.terms(mid)
        ref = {k: x[i] for k, x in halfway.items()}
        tau_ref = ref["tau"] + mid_terms.arm.M @ (
            kp * (ref["q"] - mid.q) + kv * (ref["qdot"] - mid.qdot)
        )
        cmd = controller.command(
            mid_terms, mid.V_so, V_d=ref["V_so"], Vdot_d=ref["Vdot_so"], tau_ref=tau_ref
        )
        tau = np.asarray(cmd.tau, dtype=float)
        log["tau"].append(tau)
        log["F"].append(system.solve(terms, tau).F_o)
        for _ in range(substeps):
            state, _ = system.step(state, tau, dt / substeps, drift=False)
    return log, state, True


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
