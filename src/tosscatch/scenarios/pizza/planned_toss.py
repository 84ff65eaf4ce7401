"""The planned toss phase (issue 13): a plan a real arm could execute, tracked, then braked.

``toss.mode = "planned"`` (the pizza run's default):

1. :func:`~tosscatch.planning.toss.plan_toss` plans the dough's motion from rest to the
   commanded twist (a yaw spin-up, then the launch; durations searched on
   ``PLAN_SEARCH_SAMPLES`` samples per phase, the final plan checked at every control tick);
2. :func:`~tosscatch.planning.toss.track_plan` tracks it on the arm + grasp DAE at the
   control rate with the toss law (Satici eqs. (15)-(16), ``toss.K_d``) and the plan as
   feed-forward; the exact friction requirement and the limits are recomputed from the
   executed ticks;
3. :func:`~tosscatch.scenarios.pizza.brake.execute_brake` executes the brake on the bare arm
   from the tracked release, and the clearance of the hand below the dough (flying from the
   tracked release state) is computed from the executed hand poses.

The result is a :class:`~tosscatch.scenarios.pizza.toss.TossResult` like the paper's toss,
so the flight starts from the tracked release state. Its status is ``ok`` only when the
executed toss keeps friction and limits, the brake keeps the limits and decelerates the hand
below ``-g`` along the dough's normal, and the hand stays below the dough after the release.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable

import numpy as np

from tosscatch._validate import Array
from tosscatch.bodies.dough import Dough
from tosscatch.bodies.projectile import desired_release_twist
from tosscatch.control.toss import TossController
from tosscatch.grasp import Grasp
from tosscatch.grasp.forces import FingerForcesAlong, finger_forces_along
from tosscatch.planning.toss import ExecutedToss, TossPlan, TossProblem, plan_toss, track_plan
from tosscatch.planning.toss.speed_bound import release_speed_usage
from tosscatch.robots import LimitUsage, Robot, limit_usage
from tosscatch.scenarios.pizza.brake import ExecutedBrake, execute_brake
from tosscatch.scenarios.pizza.config import TossSetup
from tosscatch.scenarios.pizza.statuses import TossStatus
from tosscatch.scenarios.pizza.toss import (
    TossReport,
    TossResult,
    commanded_twist,
    friction_bound,
    make_toss_grasp,
    toss_phase,
)

__all__ = ["PLAN_SEARCH_SAMPLES", "PlannedToss", "planned_toss_phase", "toss_problem"]

log = logging.getLogger(__name__)

PLAN_SEARCH_SAMPLES = 24
"""Samples per phase while the durations are searched (the final plan is checked at every
control tick; a coarser search moves the durations by at most the search's tolerance)."""
PLAN_DURATION_RTOL = 0.05
"""Relative width at which the duration search stops [-] (5 %: the durations' precision)."""
PAPER_TARGET = (0.5, 5.0)
"""Satici Sec. VII: h_d [m], n_d [-]."""


@dataclasses.dataclass(frozen=True)
class PlannedToss:
    """The plan, its execution and the brake (kept beside the pipeline's result)."""

    plan: TossPlan
    executed: ExecutedToss
    brake: ExecutedBrake | None


def toss_problem(setup: TossSetup, robot: Robot, dough: Dough, grasp: Grasp) -> TossProblem:
    """The :class:`~tosscatch.planning.toss.TossProblem` of a validated toss setup."""
    _, V_cmd = commanded_twist(setup)
    tp, f = setup.toss, setup.fingers
    return TossProblem(
        robot, dough, grasp, np.asarray(setup.q0, dtype=float), V_cmd, mu=f.mu,
        torsional_friction=f.torsional_friction, min_normal_force=f.min_normal_force,
        gravity=setup.gravity, rate=tp.control_rate, search_samples=PLAN_SEARCH_SAMPLES,
        brake_margin=tp.brake_margin, finger_opening_time=tp.finger_opening_time,
        duration_rtol=PLAN_DURATION_RTOL,
    )  # fmt: skip


def planned_toss_phase(
    setup: TossSetup,
    robot: Robot,
    dough: Dough,
    *,
    t0: float = 0.0,
    progress: Callable[[float], None] | None = None,
) -> tuple[TossResult, PlannedToss | None]:
    """Plan, track and brake the toss of ``setup`` (module docstring; unchecked input);
    ``None`` beside the result when the arm is singular at the start (nothing planned)."""
    grasp = make_toss_grasp(setup, dough)
    problem = toss_problem(setup, robot, dough, grasp)
    J0 = robot.body_jacobian(problem.q0)
    if float(np.linalg.svd(J0, compute_uv=False)[-1]) < problem.sigma_min:
        return _singular_start(setup, robot, dough, t0)
    plan = plan_toss(problem)
    if progress is not None:
        progress(0.0)
    controller = TossController(setup.toss.K_d_matrix, problem.V_release)
    executed = track_plan(problem, plan, controller, substeps=setup.toss.substeps)
    brake = None
    if executed.release_state is not None:
        brake = execute_brake(
            robot, plan, grasp, dough, executed.release_state, executed.q[-1],
            executed.qdot[-1], setup.gravity,
        )  # fmt: skip
    if progress is not None:
        progress(float(executed.t[-1]))
    status = _status(executed, brake, problem)
    log.info("planned toss %s (plan %s) after %.3f s", status, plan.status, executed.t[-1])
    done = PlannedToss(plan, executed, brake)
    return _result(setup, robot, dough, grasp, done, status, t0), done


def _singular_start(
    setup: TossSetup, robot: Robot, dough: Dough, t0: float
) -> tuple[TossResult, None]:
    """A start at which the arm is singular cannot be planned (the weighted rates need a
    full-rank Jacobian): the phase ends at its first tick with status ``arm_singular``, the
    same result as the paper's law's own check at that tick (:func:`.toss.toss_phase`)."""
    result = toss_phase(setup, robot, dough, t0=t0)
    report = dataclasses.replace(result.report, mode="planned")
    return dataclasses.replace(result, report=report), None


def _status(
    executed: ExecutedToss, brake: ExecutedBrake | None, problem: TossProblem
) -> TossStatus:
    if executed.status != "ok" or brake is None:
        return executed.status if executed.status != "ok" else "non_finite"
    if not brake.limit_usage.within:
        return "limits_exceeded"
    g = problem.gravity
    if not (brake.hand_normal_acceleration < -g and brake.min_clearance > 0.0):
        return "separation_failed"
    return "ok"


def _combined_usage(
    robot: Robot, executed: ExecutedToss, brake: ExecutedBrake | None
) -> LimitUsage:
    """Per-joint peak usage over the executed toss and brake ticks (the brake's first tick is
    the release state with the brake's own torque, applied from the release on)."""
    parts = [(executed.t, executed.q, executed.qdot, executed.tau)]
    if brake is not None:
        parts.append((brake.t, brake.q, brake.qdot, brake.tau))
    t, q, qd, tau = (np.concatenate([p[i] for p in parts]) for i in range(4))
    return limit_usage(robot, t, q, qd, tau)


def _peak_acceleration(t: Array, g_so: Array) -> float:
    """Largest ``|d^2 p / dt^2|`` of the dough's centre, world, from the executed poses [m/s^2]."""
    p = g_so[:, :3, 3]
    if len(p) < 3:
        return float("nan")
    dt = np.diff(t)
    v = np.diff(p, axis=0) / dt[:, None]
    a = np.diff(v, axis=0) / (0.5 * (dt[1:] + dt[:-1]))[:, None]
    return float(np.max(np.linalg.norm(a, axis=1)))


def _finger_forces(forces: FingerForcesAlong, k: int, n: int) -> Array:
    """Per tick the distributed finger forces (N, k, 4); zeros at the release."""
    lam = np.zeros((n, k, 4))
    m = min(len(forces), n - 1)
    lam[:m] = forces.lam[:m]
    return lam


def _result(
    setup: TossSetup, robot: Robot, dough: Dough, grasp: Grasp, done: PlannedToss,
    status: TossStatus, t0: float,
) -> TossResult:  # fmt: skip
    ex = done.executed
    n = len(ex.t)
    t = t0 + ex.t
    release = ex.release_state
    if release is not None:
        release = dataclasses.replace(release, t=float(t[-1]))
    fingers = np.einsum("nab,kb->nka", ex.g_so, grasp.g_oc[:, :, 3])[..., :3]
    res = ex.constraint_residual if ex.constraint_residual is not None else np.zeros(0)
    res = np.concatenate((res, np.full(n - len(res), np.nan)))[:n]
    f = setup.fingers
    forces = finger_forces_along(grasp, ex.F_o, f.mu, f.torsional_friction)
    report = _report(setup, robot, dough, grasp, done, status, forces)
    return TossResult(
        status=status, t=t, q=ex.q, qdot=ex.qdot, tau=ex.tau, g_so=ex.g_so, g_st=ex.g_st,
        V_so=ex.V_so, twist_error=np.linalg.norm(ex.V_so - _cmd(setup), axis=1),
        finger_forces=_finger_forces(forces, grasp.k, n), finger_points_world=fingers,
        constraint_residual=res, constraint_drift=np.full(n, np.nan), release=release,
        q_release=ex.q[-1].copy(), qdot_release=ex.qdot[-1].copy(), report=report,
        brake=done.brake,
    )  # fmt: skip


def _cmd(setup: TossSetup) -> Array:
    return commanded_twist(setup)[1]


def paper_target_bound(setup: TossSetup, robot: Robot, grasp: Grasp, q_release: Array) -> dict:
    """The paper's target against the speed limits at this run's release pose (a bound)."""
    h, n = PAPER_TARGET
    V = desired_release_twist(h, n, setup.gravity) + np.asarray(
        setup.toss.twist_perturbation, dtype=float
    )
    usage = release_speed_usage(robot, q_release, grasp.g_to, V)
    return {
        "h_d": h,
        "n_d": n,
        "release_twist": V,
        "min_velocity_usage_at_release_pose": usage,
        "feasible_at_release_pose": bool(usage <= 1.0),
    }


def _report(
    setup: TossSetup, robot: Robot, dough: Dough, grasp: Grasp, done: PlannedToss,
    status: TossStatus, forces: FingerForcesAlong,
) -> TossReport:  # fmt: skip
    plan, ex, brake = done.plan, done.executed, done.brake
    base = _base_report(setup, ex, dough, grasp, status, forces)
    release = {
        "hand_normal_acceleration": brake.hand_normal_acceleration if brake else math.nan,
        "finger_opening_time": setup.toss.finger_opening_time,
        "min_clearance_after_release": brake.min_clearance if brake else math.nan,
        "brake_duration": float(brake.t[-1] - brake.t[0]) if brake else math.nan,
        "margin": setup.toss.brake_margin,
        "planned": plan.release.to_dict(),
    }
    return dataclasses.replace(
        base,
        mode="planned",
        limit_usage=_combined_usage(robot, ex, brake),
        peak_dough_acceleration=_peak_acceleration(ex.t, ex.g_so),
        duration={"planned": plan.duration, "executed": float(ex.t[-1] - ex.t[0])},
        release=release,
        plan=plan.summary(),
        paper_target=paper_target_bound(setup, robot, grasp, ex.q[-1]),
    )


def _peak(values: Array) -> float:
    """The largest of the samples' values, 0 without any."""
    return float(np.max(values)) if values.size else 0.0


def _base_report(
    setup: TossSetup, ex: ExecutedToss, dough: Dough, grasp: Grasp, status: TossStatus,
    forces: FingerForcesAlong,
) -> TossReport:  # fmt: skip
    """The keys the paper's toss reports, from the executed planned toss."""
    tp, f = setup.toss, setup.fingers
    V_d0, V_cmd = commanded_twist(setup)
    peak = np.max(np.abs(ex.tau), axis=0)
    rel = ex.release_state
    duration = float(ex.t[-1] - ex.t[0])
    V_end = ex.V_so[-1]
    mu_ok = math.isfinite(ex.mu_required)
    res = ex.constraint_residual
    return TossReport(
        status=status, desired_twist_unperturbed=V_d0, commanded_twist=V_cmd,
        release_time=duration if rel is not None else None,
        release_twist=V_end if rel is not None else None,
        release_position=rel.p if rel is not None else None,
        release_velocity_world=rel.v if rel is not None else None,
        release_twist_error_norm=float(np.linalg.norm(V_end - V_cmd)),
        release_twist_error_relative=float(np.max(np.abs(V_end - V_cmd)) / np.max(np.abs(V_cmd))),
        max_constraint_residual=float(np.max(res)) if res is not None and len(res) else math.nan,
        max_constraint_drift_per_step=math.nan,
        constraint_stabilisation="post-step projection of the dough onto the hand",
        integrator="RKMK4 on SE(3) x R^20, torques held over each control period",
        hold_compensation=True,
        min_normal_force=float(np.min(forces.normal)) if len(forces) else None,
        friction_ok=bool(mu_ok and ex.mu_required <= f.mu),
        mu=f.mu, torsional_friction=f.torsional_friction,
        max_tangential_to_normal_ratio=_peak(forces.tangential_ratio),
        max_torsion_to_normal_ratio=_peak(forces.torsion_ratio),
        friction_mu_lower_bound=friction_bound(setup, dough, grasp, V_cmd, duration),
        mu_required=ex.mu_required if mu_ok else None, mu_required_time=None,
        min_normal_force_allowed=f.min_normal_force, limit_usage=ex.limit_usage,
        peak_joint_torque=float(np.max(peak)), peak_joint_torques=peak,
        max_torque_residual=math.nan,
        max_wrench_distribution_residual=_peak(forces.wrench_residual),
        K_d=tp.K_d_matrix, release_tolerance=tp.release_tolerance,
        control_rate=tp.control_rate, substeps=tp.substeps, ticks=len(ex.t) - 1,
        l_h=setup.l_h, finger_positions_dough=grasp.g_oc[:, :3, 3],
        constraint_rows=list(grasp.rows),
    )  # fmt: skip
