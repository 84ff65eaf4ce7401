"""The absorb phase: from contact, the fingers close and the arm brings the dough to rest.

**Contact instant and initial grasp state.** Contact is the catch plan's final time ``t_f``
(the fingertips reach the dough's lower face there by design, :mod:`.catch`). The grasp
state at contact is the dough resting in the hand at the arm's executed state,
:meth:`~tosscatch.grasp.GraspedSystem.initial_state` (``g_so = g_st g_to``, ``V_so = Ad_{g_to}^-1
J qdot``): the dough's true pose and twist relative to that are the residual the rigid grasp
projects away; it is reported (``projected_residual``: position [m], angle [deg], twist
difference ``|V_true - V_grasp|`` [m/s, rad/s]) and the impact of :mod:`.catch` is computed
from it. A matched catch makes it about zero; a ``stop`` catch leaves the whole impact,
which a rigid-contact model cannot resolve (the phase does not run then).

**Deceleration** (the toss in reverse, :mod:`tosscatch.planning.toss`): the dough's world
velocity and body angular velocity follow ``V(tau) = V_c (1 - S((tau - T_c) / T_a))`` with
the quintic smooth step ``S`` of :func:`tosscatch.planning.toss.profile.smooth_step`, held at
the contact twist while the fingers close (``T_c = catch.finger_close_time``), then brought to
zero over ``T_a = catch.absorb_duration``, then held at rest for ``catch.hold_time``. The
joint motion and its torques with the dough's load come from
:func:`~tosscatch.planning.toss.resolve_motion` (weighted resolved rates, RNEA).

**Execution** on the arm + grasp DAE (:class:`~tosscatch.grasp.GraspedSystem`, Satici eq.
(11), RKMK4) at the catch's control rate with the toss law (Satici eqs. (15)-(16),
:class:`~tosscatch.control.toss.TossController`) and the planned motion as feed-forward,
evaluated half a period ahead, as :func:`~tosscatch.planning.toss.track_plan` executes a toss.
Everything reported is recomputed from the executed ticks: the fingers' wrench (the DAE's
multipliers) through the exact :func:`~tosscatch.grasp.min_friction_along`, the limits
through :func:`~tosscatch.robots.limit_usage`, ``at_rest`` from the final twist.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.bodies import Dough, DoughState
from tosscatch.control.catch import z_axis_angle
from tosscatch.control.toss import TossController
from tosscatch.grasp import Grasp, GraspedSystem, GraspState, min_friction_along
from tosscatch.lie import fast
from tosscatch.planning.toss import JointMotion, resolve_motion, track_motion
from tosscatch.planning.toss.joint_motion import TwistFunction
from tosscatch.planning.toss.profile import smooth_step
from tosscatch.robots import LimitUsage, Robot, limit_usage
from tosscatch.scenarios.pizza.config import PizzaConfig

__all__ = ["AbsorbResult", "AbsorbSetup", "absorb_phase"]

_JOINT_GAINS = (400.0, 40.0)  # [1/s^2, 1/s] null-space reference, as track_plan's default


@dataclass(frozen=True)
class AbsorbSetup:
    """What the absorb phase reads of a validated configuration (times [s])."""

    gravity: float  # [m/s^2]
    control_rate: float  # [Hz]
    finger_close_time: float
    absorb_duration: float
    hold_time: float
    rest_speed: float  # [m/s, rad/s]
    mu: float  # [-] the fingers' Coulomb friction
    torsional_friction: float  # [m]
    min_normal_force: float  # [N]
    K_d: Array  # (6, 6) [1/s] the toss law's gain

    @staticmethod
    def of(config: PizzaConfig) -> AbsorbSetup:
        """The absorb's keys of ``config`` (the fingers' friction, the toss law's gain)."""
        c, f = config.catch, config.fingers
        return AbsorbSetup(
            config.gravity, c.control_rate, c.finger_close_time, c.absorb_duration,
            c.hold_time, c.rest_speed, f.mu, f.torsional_friction, f.min_normal_force,
            np.asarray(config.toss.K_d, dtype=float),
        )  # fmt: skip


@dataclass(frozen=True)
class AbsorbResult:
    """Outcome of :func:`absorb_phase` (``summary.json``'s ``catch.absorb``).

    Attributes:
        status: ``"at_rest"``, ``"slip"`` (the executed wrenches need more friction than
            ``mu``, or pull a finger), ``"limits_exceeded"``, ``"not_at_rest"`` or
            ``"non_finite"``.
        duration: closing + deceleration + hold [s]. mu_required: exact least mu of the
            executed wrenches [-] (inf: a pulling finger). slip: ``mu_required > mu``.
        at_rest: ``|V_so|`` at the end below ``rest_speed``; final_speed: that norm.
        limit_usage: the executed ticks' per-joint peak usage.
        projected_residual: the dough's true state against the grasp's at contact
            (``position_m``, ``angle_deg``, ``twist``).
        t, q, qdot, tau, g_so, g_st, V_so: the executed ticks (scenario clock).
        F_o: the fingers' body wrench per tick (N - 1, 6) [N, N m].
    """

    status: str
    duration: float
    mu_required: float
    slip: bool
    at_rest: bool
    final_speed: float
    limit_usage: LimitUsage
    projected_residual: dict[str, float]
    t: Array
    q: Array
    qdot: Array
    tau: Array
    g_so: Array
    g_st: Array
    V_so: Array
    F_o: Array


def _profile(v_w: Array, w_b: Array, t_c: float, close: float, dur: float) -> TwistFunction:
    """The :data:`~tosscatch.planning.toss.joint_motion.TwistFunction` of the deceleration."""

    def twist(t: float, R_so: Array) -> tuple[Array, Array]:
        s, ds, _ = smooth_step((t - t_c - close) / dur)
        v = v_w * (1.0 - s)
        a = -v_w * ds / dur
        w = w_b * (1.0 - s)
        w_dot = -w_b * ds / dur
        v_b = R_so.T @ v
        v_b_dot = R_so.T @ a - fast.cross(w, v_b)  # d(R^T v)/dt with R' = R [w]
        return np.concatenate((v_b, w)), np.concatenate((v_b_dot, w_dot))

    return twist


def _residual(state: GraspState, truth: DoughState) -> dict[str, float]:
    R = state.g_so[:3, :3]
    V_true = np.concatenate((truth.R.T @ truth.v, truth.omega))
    return {
        "position_m": float(np.linalg.norm(state.g_so[:3, 3] - truth.p)),
        "angle_deg": math.degrees(z_axis_angle(R, truth.R)),
        "twist": float(np.linalg.norm(V_true - state.V_so)),
    }


def _start_log(system: GraspedSystem, state: GraspState) -> dict[str, list[Array]]:
    """The log of a run that could not start: the contact state alone."""
    g_st = system.robot.fk(state.q)
    return {
        "q": [state.q], "qdot": [state.qdot], "tau": [], "V": [state.V_so], "F": [],
        "g_so": [state.g_so], "g_st": [g_st],
    }  # fmt: skip


def _execute(
    system: GraspedSystem, plan: JointMotion, setup: AbsorbSetup, state: GraspState
) -> tuple[dict[str, list[Array]], bool]:
    """Track ``plan`` on the DAE (module docstring); ``(log, finite)``, the log without a
    non-finite state."""
    controller = TossController(setup.K_d, np.zeros(6))
    log, _, finite = track_motion(system, plan, controller, state, joint_gains=_JOINT_GAINS)
    return log, finite


def absorb_phase(
    setup: AbsorbSetup,
    robot: Robot,
    dough: Dough,
    grasp: Grasp,
    q: Array,
    qdot: Array,
    t_contact: float,
    truth: DoughState,
) -> AbsorbResult:
    """Close, decelerate and hold the dough from the arm's state at contact (module docstring)."""
    system = GraspedSystem(robot, dough, grasp, setup.gravity)
    state = system.initial_state(q, qdot, t=t_contact)
    residual = _residual(state, truth)
    R_c = state.g_so[:3, :3]
    v_w, w_b = R_c @ state.V_so[:3], state.V_so[3:].copy()
    close, dur = setup.finger_close_time, setup.absorb_duration
    total = close + dur + setup.hold_time
    dt = 1.0 / setup.control_rate
    t = np.asarray(t_contact + dt * np.arange(math.ceil(total / dt - 1e-9) + 1), dtype=np.float64)
    plan = resolve_motion(
        robot, q, grasp.g_to, _profile(v_w, w_b, t_contact, close, dur), t,
        dough=dough, gravity=setup.gravity,
    )  # fmt: skip
    if np.all(np.isfinite(plan.tau)) and np.all(np.isfinite(plan.qdot)):
        try:
            log, finite = _execute(system, plan, setup, state)
        except np.linalg.LinAlgError:  # the DAE's KKT matrix became singular: blown up
            log, finite = _start_log(system, state), False
    else:  # the resolved rates blew up (e.g. through a singularity): nothing to execute
        log, finite = _start_log(system, state), False
    return _result(setup, robot, grasp, log, finite, t, residual)


def _result(
    setup: AbsorbSetup,
    robot: Robot,
    grasp: Grasp,
    log: dict[str, list[Array]],
    finite: bool,
    t_all: Array,
    residual: dict[str, float],
) -> AbsorbResult:
    n = len(log["q"])
    t = t_all[:n]
    q, qdot, V = (np.array(log[k]) for k in ("q", "qdot", "V"))
    tau = np.array(log["tau"][:n]) if log["tau"] else np.zeros_like(q)
    if len(tau) < n:
        tau = np.vstack((tau, np.repeat(tau[-1:], n - len(tau), axis=0)))
    F = np.array(log["F"]) if log["F"] else np.zeros((0, 6))
    bad = ~np.all(np.isfinite(F), axis=1)
    if np.any(bad):  # a tick whose wrench blew up: the run is non-finite from there
        finite, F = False, F[~bad]
    ok = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(qdot), axis=1)
    usage = limit_usage(robot, t[ok], q[ok], qdot[ok], tau[ok])
    req_mu = math.nan
    if len(F):
        req_mu = min_friction_along(grasp, F, setup.torsional_friction, setup.min_normal_force).mu
    speed = float(np.linalg.norm(V[-1])) if finite else math.inf
    at_rest = finite and speed < setup.rest_speed
    slip = not (req_mu <= setup.mu)
    if not finite:
        status = "non_finite"
    elif slip:
        status = "slip"
    elif not usage.within:
        status = "limits_exceeded"
    else:
        status = "at_rest" if at_rest else "not_at_rest"
    return AbsorbResult(
        status=status, duration=float(t[-1] - t[0]), mu_required=float(req_mu), slip=slip,
        at_rest=at_rest, final_speed=speed, limit_usage=usage, projected_residual=residual,
        t=t, q=q, qdot=qdot, tau=tau, g_so=np.array(log["g_so"]), g_st=np.array(log["g_st"]),
        V_so=V, F_o=F,
    )  # fmt: skip
