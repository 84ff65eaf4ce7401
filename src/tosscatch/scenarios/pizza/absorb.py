"""The absorb phase: from contact, the fingers close and the arm brings the dough to rest.

**Contact instant and initial grasp state.** Contact is the catch plan's final time ``t_f``
(the fingertips reach the dough's lower face there by design, :mod:`.catch`). The grasp
state at contact is the dough resting in the hand where it lands (:func:`landed_grasp`: the
true dough's offset in the hand's plane and its yaw are kept, its height and tilt projected
onto the fingertips; on the default run it lands 1.0 mm off the hand's spin axis, which at
51 rad/s takes a centripetal force of 0.26 of its weight from the fingers) at the arm's
executed state,
:meth:`~tosscatch.grasp.GraspedSystem.initial_state` (``g_so = g_st g_to``, ``V_so = Ad_{g_to}^-1
J qdot``): the dough's true pose and twist relative to that are the residual the rigid grasp
projects away; it is reported (``projected_residual``: position [m], angle [deg], twist
difference ``|V_true - V_grasp|`` [m/s, rad/s], the true motion taken at the grasp's origin
in the grasp's axes) and the impact of :mod:`.catch` is computed
from it. A matched catch makes it about zero; a ``stop`` catch leaves the whole impact,
which a rigid-contact model cannot resolve (the phase does not run then).

**Deceleration**, planned (:mod:`.absorb_plan`, the toss in reverse): the hand holds the
contact twist while the fingers close (``catch.finger_close_time``), then the dough's linear
velocity falls to zero over ``catch.absorb_duration``, its tilt rates stop along the searched
tilt stop (within :data:`~.absorb_plan.SPEED_SHARE` of the speed limits where one is), and
its spin over the least duration (at least that) whose planned wrenches need at most
``mu / catch.absorb_friction_safety`` and whose joints stay within their limits, then it is
held at rest for ``catch.hold_time``. On the hand
the dough keeps its shape at contact (the stretch law describes the spinning free flight; a
held disc is rigid here), so the plan and the DAE carry the same inertia.

**Execution** on the arm + grasp DAE (:class:`~tosscatch.grasp.GraspedSystem`, Satici eq.
(11), RKMK4) at the catch's control rate with the toss law (Satici eqs. (15)-(16),
:class:`~tosscatch.control.toss.TossController`) and the planned motion as feed-forward,
evaluated half a period ahead, as :func:`~tosscatch.planning.toss.track_plan` executes a toss.
Everything reported is recomputed from the executed ticks: the fingers' wrench (the DAE's
multipliers) through the exact requirement (:func:`~tosscatch.grasp.min_friction_along`,
screened first by the distributed forces: the same number, fewer conic solves) against ``mu``
itself, the limits through :func:`~tosscatch.robots.limit_usage` (every tick from contact: a
contact state beyond the limits is reported, with the least speed usage any joint rates
could have at the contact pose, :func:`~tosscatch.planning.toss.speed_bound.release_speed_usage`),
``at_rest`` from finite differences of the logged dough poses over the hold (the DAE's own
twist is not used).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.bodies import Dough, DoughState
from tosscatch.control.catch import z_axis_angle
from tosscatch.control.toss import TossController
from tosscatch.grasp import Grasp, GraspedSystem, GraspState, make_grasp
from tosscatch.lie import log_so3
from tosscatch.planning.toss import JointMotion, track_motion
from tosscatch.planning.toss.friction_screen import screened_min_friction
from tosscatch.planning.toss.speed_bound import release_speed_usage
from tosscatch.robots import LimitUsage, Robot, limit_usage
from tosscatch.scenarios.pizza.absorb_plan import (
    AbsorbPlan,
    AbsorbProfile,
    friction_order,
    motion_of,
    plan_absorb,
)
from tosscatch.scenarios.pizza.config import PizzaConfig

__all__ = [
    "AbsorbResult",
    "AbsorbSetup",
    "absorb_phase",
    "absorb_plan_summary",
    "held_dough",
    "landed_grasp",
    "speeds_by_differences",
]

_JOINT_GAINS = (400.0, 40.0)  # [1/s^2, 1/s] null-space reference, as track_plan's default


@dataclass(frozen=True)
class AbsorbSetup:
    """What the absorb phase reads of a validated configuration (times [s])."""

    gravity: float  # [m/s^2]
    control_rate: float  # [Hz]
    finger_close_time: float
    absorb_duration: float  # the translation's deceleration, and the spin's least
    hold_time: float
    rest_speed: float  # [m/s, rad/s]
    mu: float  # [-] the fingers' Coulomb friction
    torsional_friction: float  # [m]
    min_normal_force: float  # [N]
    K_d: Array  # (6, 6) [1/s] the toss law's gain
    friction_safety: float = 1.25  # [-] the plan needs at most mu / friction_safety

    @staticmethod
    def of(config: PizzaConfig) -> AbsorbSetup:
        """The absorb's keys of ``config`` (the fingers' friction, the toss law's gain)."""
        c, f = config.catch, config.fingers
        return AbsorbSetup(
            config.gravity, c.control_rate, c.finger_close_time, c.absorb_duration,
            c.hold_time, c.rest_speed, f.mu, f.torsional_friction, f.min_normal_force,
            np.asarray(config.toss.K_d, dtype=float), c.absorb_friction_safety,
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
        at_rest: the dough's speed and angular speed by finite differences of the logged
            poses over the hold below ``rest_speed``; final_speed: the larger of the two.
        limit_usage: the executed ticks' per-joint peak usage (from the contact tick).
        limit_usage_at_contact: the contact state's usage (inherited from the catch).
        contact_speed_bound: the least speed-limit usage any joint rates realising the
            contact twist could have at the contact pose (an LP; > 1: no absorb from this
            contact is within the speed limits at its first tick).
        translation_time, spin_time: the planned decelerations [s]; spin_time_bound: the
            closed-form spin-down (:func:`~.absorb_plan.spin_duration_bound`) [s].
        mu_planned, mu_limit: the plan's friction requirement and the coefficient it was
            planned to (``mu / friction_safety``) [-]. plan_status: ``ok`` | ``infeasible``.
        tilt_time, tilt_turn, speed_usage_tilt: the searched tilt stop [s], its turn [-]
            and its window's planned peak speed usage [-] (:func:`~.absorb_plan.search_tilt`).
        projected_residual: the dough's true state against the grasp's at contact
            (``position_m``, ``angle_deg``, ``twist``).
        t, q, qdot, tau, g_so, g_st, V_so: the executed ticks (scenario clock).
        g_st_planned: the plan's tool poses at the same ticks (N, 4, 4).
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
    g_st_planned: Array
    limit_usage_at_contact: LimitUsage
    contact_speed_bound: float
    translation_time: float
    spin_time: float
    spin_time_bound: float
    mu_planned: float
    mu_limit: float
    plan_status: str
    tilt_time: float = math.nan
    tilt_turn: float = 0.0
    speed_usage_tilt: float = math.nan


def absorb_plan_summary(a: AbsorbResult) -> dict[str, float | str]:
    """The planned deceleration's numbers (``summary.json``'s ``catch.absorb.plan``)."""
    return {
        "status": a.plan_status, "translation_time": a.translation_time,
        "spin_time": a.spin_time, "spin_time_bound": a.spin_time_bound,
        "mu_planned": a.mu_planned, "mu_limit": a.mu_limit,
        "contact_speed_bound": a.contact_speed_bound, "tilt_time": a.tilt_time,
        "tilt_turn": a.tilt_turn, "speed_usage_tilt": a.speed_usage_tilt,
    }  # fmt: skip


def held_dough(dough: Dough, t: float) -> Dough:
    """The dough on the hand: rigid, with its shape at ``t`` [s] (module docstring)."""
    if dough.is_rigid:
        return dough
    shape = dough.shape
    assert shape is not None  # a non-rigid dough has a shape law
    r, h = float(shape.radius(t)), float(shape.thickness(t))
    return Dough(mass=dough.mass, radius=r, thickness=h)


def landed_grasp(grasp: Grasp, g_st: Array, truth: DoughState, radius: float) -> Grasp:
    """The grasp of the dough where it lands on the hand (module docstring): the true
    dough's offset in the hand's plane and its yaw about the tool's z-axis at the contact
    pose ``g_st``, at the grasp's height and without tilt; the fingers stay where they are
    on the hand (``grasp.g_tf``)."""
    T_true = np.eye(4)
    T_true[:3, :3], T_true[:3, 3] = truth.R, truth.p
    rel = np.linalg.inv(g_st) @ T_true  # the true dough in the tool frame
    M = grasp.g_to[:3, :3].T @ rel[:3, :3]  # ... against the grasp's axes
    yaw = math.atan2(M[1, 0] - M[0, 1], M[0, 0] + M[1, 1])  # about the grasp's normal
    c, s = math.cos(yaw), math.sin(yaw)
    g_to = np.eye(4)
    g_to[:3, :3] = grasp.g_to[:3, :3] @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    g_to[:3, 3] = (rel[0, 3], rel[1, 3], grasp.g_to[2, 3])
    g_oc = np.einsum("ab,kbc->kac", np.linalg.inv(g_to), grasp.g_tf)
    return make_grasp(g_oc, g_to, dough_radius=radius)


def speeds_by_differences(
    t: Array, g_so: Array, *, batched: bool = True
) -> tuple[Array, Array]:  # fmt: skip
    """Per interval the dough's speed [m/s] and angular speed [rad/s] from its logged poses
    ``g_so`` (N, 4, 4) at ``t`` (N,): ``|dp| / dt`` and ``|log(R_i^T R_{i+1})| / dt``.

    The rotation angle of ``R = R_i^T R_{i+1}`` is ``atan2(|vee(R - R^T)| / 2, (tr R - 1) / 2)``
    for all intervals at once (accurate at small angles and near pi); ``batched=False``:
    :func:`~tosscatch.lie.log_so3` per interval (the reference).
    """
    dt = np.diff(t)
    v = np.linalg.norm(np.diff(g_so[:, :3, 3], axis=0), axis=1) / dt
    R = g_so[:, :3, :3]
    if not batched:
        w = np.array([
            np.linalg.norm(log_so3(R[i].T @ R[i + 1])) for i in range(len(dt))
        ]) / dt  # fmt: skip
        return v, w
    rel = np.matmul(R[:-1].transpose(0, 2, 1), R[1:])  # R_i^T R_{i+1}
    skew = np.stack(
        (rel[:, 2, 1] - rel[:, 1, 2], rel[:, 0, 2] - rel[:, 2, 0], rel[:, 1, 0] - rel[:, 0, 1]),
        axis=1,
    )
    cos = 0.5 * (rel[:, 0, 0] + rel[:, 1, 1] + rel[:, 2, 2] - 1.0)
    return v, np.arctan2(0.5 * np.linalg.norm(skew, axis=1), cos) / dt


def _residual(state: GraspState, truth: DoughState) -> dict[str, float]:
    """The true dough against the grasp's at contact. The twists are compared as one motion
    field: the true dough's velocity at the grasp's origin and its angular velocity, both in
    the grasp's axes (the dough's yaw in the hand is arbitrary: on the default run the two
    frames are 75 degrees apart about the normal, and comparing their body components
    reported a 1.15 residual for a 0.05 m/s, 0.26 rad/s impact)."""
    R = state.g_so[:3, :3]
    w_world = truth.R @ truth.omega
    v_at_grasp = truth.v + np.cross(w_world, state.g_so[:3, 3] - truth.p)
    V_true = np.concatenate((R.T @ v_at_grasp, R.T @ w_world))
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
    if not (np.all(np.isfinite(plan.tau)) and np.all(np.isfinite(plan.qdot))):
        return _start_log(system, state), False  # the resolved rates blew up: nothing to run
    controller = TossController(setup.K_d, np.zeros(6))
    try:
        log, _, finite = track_motion(system, plan, controller, state, joint_gains=_JOINT_GAINS)
    except np.linalg.LinAlgError:  # the DAE's KKT matrix became singular: blown up
        return _start_log(system, state), False
    return log, finite


def _plan(
    setup: AbsorbSetup, robot: Robot, dough: Dough, grasp: Grasp, q: Array, state: GraspState
) -> AbsorbPlan:
    """The planned deceleration from the grasp's contact state (:mod:`.absorb_plan`)."""
    R_c = state.g_so[:3, :3]
    first = AbsorbProfile(
        R_c @ state.V_so[:3], state.V_so[3:].copy(), state.t, setup.finger_close_time,
        setup.absorb_duration, setup.absorb_duration,
    )  # fmt: skip
    return plan_absorb(
        robot, dough, grasp, q, first, gravity=setup.gravity,
        mu_limit=setup.mu / setup.friction_safety, gamma=setup.torsional_friction,
        min_normal=setup.min_normal_force,
    )  # fmt: skip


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
    held = held_dough(dough, t_contact)
    assert held.radius is not None  # set by every Dough's construction
    grasp = landed_grasp(grasp, robot.fk(q), truth, held.radius)
    system = GraspedSystem(robot, held, grasp, setup.gravity)
    state = system.initial_state(q, qdot, t=t_contact)
    residual = _residual(state, truth)
    plan = _plan(setup, robot, held, grasp, q, state)
    total = plan.profile.rest_time + setup.hold_time
    dt = 1.0 / setup.control_rate
    t = np.asarray(t_contact + dt * np.arange(math.ceil(total / dt - 1e-9) + 1), dtype=np.float64)
    motion = motion_of(robot, q, grasp, held, plan.profile, t, setup.gravity)
    log, finite = _execute(system, motion, setup, state)
    contact = (  # the contact state's usage and the least any rates could have there
        limit_usage(robot, t[:1], q[None], qdot[None], motion.tau[:1]),
        release_speed_usage(robot, q, grasp.g_to, state.V_so),
    )
    return _result(setup, robot, grasp, log, finite, (t, motion), residual, plan, contact)


def _judge(
    setup: AbsorbSetup, finite: bool, req_mu: float, usage: LimitUsage, at_rest: bool
) -> str:
    if not finite:
        return "non_finite"
    if not req_mu <= setup.mu:
        return "slip"
    if not usage.within:
        return "limits_exceeded"
    return "at_rest" if at_rest else "not_at_rest"


def _rest_speed(setup: AbsorbSetup, t: Array, g_so: Array, finite: bool) -> float:
    """The larger of the dough's speed and angular speed over the hold, by differences."""
    if not finite or len(t) < 2:
        return math.inf
    hold = max(1, round(setup.hold_time * setup.control_rate))
    v, w = speeds_by_differences(t[-hold - 1 :], g_so[-hold - 1 :])
    return float(max(np.max(v), np.max(w)))


def _result(
    setup: AbsorbSetup,
    robot: Robot,
    grasp: Grasp,
    log: dict[str, list[Array]],
    finite: bool,
    planned: tuple[Array, JointMotion],
    residual: dict[str, float],
    plan: AbsorbPlan,
    contact: tuple[LimitUsage, float],
) -> AbsorbResult:
    t_all, motion = planned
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
        gamma, f_min = setup.torsional_friction, setup.min_normal_force
        req_mu = screened_min_friction(grasp, F, gamma, f_min, friction_order(F, grasp)).mu
    g_so = np.array(log["g_so"])
    speed = _rest_speed(setup, t, g_so, finite)
    at_rest = finite and speed < setup.rest_speed
    p = plan.profile
    return AbsorbResult(
        status=_judge(setup, finite, req_mu, usage, at_rest), duration=float(t[-1] - t[0]),
        mu_required=float(req_mu), slip=not (req_mu <= setup.mu), at_rest=at_rest,
        final_speed=speed, limit_usage=usage, projected_residual=residual, t=t, q=q,
        qdot=qdot, tau=tau, g_so=g_so, g_st=np.array(log["g_st"]), V_so=V, F_o=F,
        g_st_planned=motion.g_st[:n], limit_usage_at_contact=contact[0],
        contact_speed_bound=float(contact[1]),
        translation_time=p.translation_time, spin_time=p.spin_time,
        spin_time_bound=plan.spin_time_bound, mu_planned=plan.mu_planned,
        mu_limit=plan.mu_limit, plan_status=plan.status, tilt_time=p.tilt_time,
        tilt_turn=p.tilt_turn, speed_usage_tilt=plan.speed_usage_tilt,
    )  # fmt: skip
