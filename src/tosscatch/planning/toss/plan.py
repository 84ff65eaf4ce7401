r"""The planned toss: durations searched under friction and joint limits, then checked densely.

Method. The dough's motion is the three-phase :class:`~.profile.TwistProfile` (yaw spin-up,
launch, brake); its free parameters are the two durations ``T_s`` and ``T_l`` (the brake's
follows from the release, :mod:`.release`). The joint motion comes from the task motion by
weighted resolved rates and its torques by RNEA with the dough's load (:mod:`.joint_motion`),
and every constraint is evaluated at every sample: the exact soft-finger friction requirement
(:func:`~tosscatch.grasp.min_friction_along`, Clarabel SOCPs, with the stated minimum normal
force), joint position, velocity and torque usage (:func:`~tosscatch.robots.limit_usage`) and
the distance from singularity. Why durations and not a spline with many coefficients: at a
fixed shape, the spin-up's accelerations, torques and friction demand fall monotonically as
``T_s`` grows (rates scale as ``1/T``, the holding load is fixed), so the least feasible
``T_s`` is found by bisection to ``duration_rtol``, a global answer where an NLP
(SLSQP/trust-constr on max-over-samples constraints, non-smooth where the active sample
switches, with a conic solve inside every constraint) gives a local one with no certificate.
The launch is searched the same way over ``launch_bounds`` with the brake included (its
displacement grows with ``T_l``, so monotonicity is an assumption there: the final plan is
re-checked and its status says what holds). The velocity at the release is fixed by the
target whatever the durations, so a target beyond the arm's speed is infeasible for every
duration and is recognised with one evaluation at the longest durations.

The returned plan is resampled at ``rate`` and every number in it (``mu_required``,
``limit_usage``, the release's acceleration and clearance) is recomputed from those samples.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from tosscatch._validate import Array
from tosscatch.bodies.dough import DoughState
from tosscatch.grasp import min_friction_along
from tosscatch.planning.toss.friction_screen import screened_min_friction
from tosscatch.planning.toss.joint_motion import JointMotion, _cross_rows, resolve_motion
from tosscatch.planning.toss.problem import TossProblem
from tosscatch.planning.toss.profile import TwistProfile
from tosscatch.planning.toss.release import BrakeProfile, Release, release_clearance
from tosscatch.robots import LimitUsage, limit_usage

__all__ = ["CONSTRAINTS", "STATUSES", "TossPlan", "plan_toss"]

log = logging.getLogger(__name__)

TossStatus = Literal[
    "ok",
    "friction_exceeded",
    "pulling_finger",
    "limits_exceeded",
    "arm_singular",
    "separation_failed",
]
STATUSES: tuple[str, ...] = TossStatus.__args__  # type: ignore[attr-defined]
Constraint = Literal["none", "friction", "position", "velocity", "torque", "singularity"]
CONSTRAINTS: tuple[str, ...] = Constraint.__args__  # type: ignore[attr-defined]


@dataclass(frozen=True)
class Usage:
    """Each constraint's peak use (1 = at its limit) along some samples."""

    ratios: dict[str, float]
    mu_required: float
    limits: LimitUsage

    @property
    def feasible(self) -> bool:
        return max(self.ratios.values()) <= 1.0

    @property
    def limiting(self) -> str:
        """The constraint nearest to (or furthest beyond) its limit."""
        return max(self.ratios, key=lambda k: self.ratios[k])


def _friction_order(problem: TossProblem, F_o: Array) -> NDArray[np.intp]:
    """Samples by a cheap estimate of their friction demand, highest first.

    :func:`~tosscatch.grasp.min_friction_along` bisects only at a sample that the running
    maximum does not cover, so visiting the worst sample first leaves one conic solve for
    each of the others; the order changes the cost, never the result.
    """
    rho = float(np.mean(np.linalg.norm(problem.grasp.g_oc[:, :2, 3], axis=1)))
    demand = (
        np.hypot(F_o[:, 0], F_o[:, 1]) + (np.abs(F_o[:, 5]) + np.hypot(F_o[:, 3], F_o[:, 4])) / rho
    )
    return np.argsort(-demand / np.maximum(F_o[:, 2], 1e-9))


def _usage(
    problem: TossProblem, toss: JointMotion, brake: JointMotion | None, *, early_exit: bool = False
) -> Usage:
    """Usage of every constraint; with ``early_exit`` friction is skipped once a limit fails."""
    parts = [toss] if brake is None else [toss, brake]
    cat = {k: np.concatenate([getattr(p, k) for p in parts]) for k in ("t", "q", "qdot", "tau")}
    limits = limit_usage(problem.robot, cat["t"], cat["q"], cat["qdot"], cat["tau"])
    sigma = min(p.least_sigma() for p in parts)
    ratios = {
        "friction": 0.0,
        **limits.peak(),
        "singularity": problem.sigma_min / max(sigma, 1e-300),
    }
    if early_exit and max(ratios.values()) > 1.0:
        return Usage(ratios=ratios, mu_required=math.nan, limits=limits)
    order = _friction_order(problem, toss.F_o)
    gamma, f_min = problem.torsional_friction, problem.min_normal_force
    head = None
    if early_exit:  # the likeliest worst samples alone can already rule the motion out
        head = min_friction_along(problem.grasp, toss.F_o[order[:3]], gamma, f_min)
        if head.mu > problem.mu:
            ratios["friction"] = head.mu / problem.mu
            return Usage(ratios=ratios, mu_required=head.mu, limits=limits)
    # the screen's exact head scan goes on from the head's (the same result, fewer solves)
    req = screened_min_friction(problem.grasp, toss.F_o, gamma, f_min, order, resume=head)
    ratios["friction"] = req.mu / problem.mu
    return Usage(ratios=ratios, mu_required=req.mu, limits=limits)


def _toss_motion(problem: TossProblem, profile: TwistProfile, t: Array, q0: Array) -> JointMotion:
    return resolve_motion(
        problem.robot, q0, problem.grasp.g_to, profile, t, dough=problem.dough,
        gravity=problem.gravity,
    )  # fmt: skip


def _brake_motion(
    problem: TossProblem, toss: JointMotion, samples: int | None
) -> tuple[BrakeProfile, JointMotion]:
    t_r = float(toss.t[-1])
    brake = BrakeProfile.build(
        _release_state(toss), problem.dough, problem.gravity, problem.brake_margin,
        problem.finger_opening_time,
    )  # fmt: skip
    if samples is None:  # on the plan's ticks, the last at or after the brake's end
        t = t_r + np.arange(math.ceil(brake.duration * problem.rate - 1e-9) + 1) / problem.rate
    else:
        t = t_r + np.linspace(0.0, brake.duration, samples + 1)
    motion = resolve_motion(
        problem.robot, toss.q[-1], problem.grasp.g_to, brake, t, dough=None,
        gravity=problem.gravity,
    )  # fmt: skip
    return brake, motion


def _min_feasible(
    feasible: Callable[[float], bool], lo: float, hi: float, rtol: float, guess: float | None
) -> float | None:
    """Least feasible duration in ``[lo, hi]`` (feasibility assumed monotone), None if none."""
    if guess is not None:  # warm start: bracket the neighbour's answer first
        g_hi, g_lo = min(hi, guess * 1.2), max(lo, guess / 1.2)
        if feasible(g_hi):
            hi = g_hi
            if not feasible(g_lo):
                lo = g_lo
            else:
                hi = g_lo
        elif g_hi >= hi:
            return None
        else:
            lo = g_hi
    if not feasible(hi):
        return None
    if feasible(lo):
        return lo
    return _bisect(feasible, lo, hi, rtol)


def _bisect(feasible: Callable[[float], bool], lo: float, hi: float, rtol: float) -> float:
    """Bisection (geometric) between an infeasible ``lo`` and a feasible ``hi``."""
    while hi - lo > rtol * hi:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi


def _first_feasible(
    feasible: Callable[[float], bool], lo: float, hi: float, rtol: float, points: int = 8
) -> float | None:
    """Least feasible duration on a geometric grid over ``[lo, hi]``, refined by bisection
    below the first feasible grid point (no monotonicity assumed beyond one grid cell)."""
    grid = np.geomspace(lo, hi, points)
    for i, T in enumerate(grid):
        if feasible(float(T)):
            return float(T) if i == 0 else _bisect(feasible, float(grid[i - 1]), float(T), rtol)
    return None


@dataclass(frozen=True)
class TossPlan:
    """A planned toss, sampled at ``problem.rate`` (the release is the last toss sample).

    Attributes:
        status: ``ok`` only when friction, every joint limit, the distance from singularity
            and the separation all hold; otherwise the first that fails, in that order of
            statuses: ``pulling_finger`` (no finger forces at any mu), ``friction_exceeded``,
            ``limits_exceeded``, ``arm_singular``, ``separation_failed``.
        limiting: the constraint with the largest usage ratio (:data:`CONSTRAINTS`).
        usage: per constraint the peak ratio to its limit (friction: mu_required / mu;
            singularity: sigma_min accepted / smallest sigma).
        toss: the joint motion from rest to the release (:class:`~.joint_motion.JointMotion`).
        brake: the hand's motion after the release (no load).
        profile: the dough's twist profile (its durations).
        duration: planned toss duration ``T_s + T_l`` [s] (rest to release).
        spin_duration, launch_duration: [s].
        mu_required: the least mu that realises every toss sample's wrench [-] (inf: none).
        limit_usage: per-joint peak usage over the toss and the brake.
        peak_dough_acceleration: largest ``|dv/dt|`` of the dough's centre, world [m/s^2].
        release: the separation (:class:`~.release.Release`).
        release_state: the dough's free-flight state at the release (toss clock).
        release_twist_error: ``|V_so(T_r) - V_release|`` [m/s, rad/s] (2-norm).
        evaluations: trajectory evaluations the duration search used.
    """

    status: TossStatus
    limiting: str
    usage: dict[str, float]
    toss: JointMotion
    brake: JointMotion
    profile: TwistProfile
    duration: float
    spin_duration: float
    launch_duration: float
    mu_required: float
    limit_usage: LimitUsage
    peak_dough_acceleration: float
    release: Release
    release_state: DoughState
    release_twist_error: float
    evaluations: int

    def summary(self) -> dict[str, Any]:
        """JSON-ready key numbers (the toss summary's planned part)."""
        return {
            "status": self.status,
            "limiting_constraint": self.limiting,
            "usage": dict(self.usage),
            "duration": self.duration,
            "spin_duration": self.spin_duration,
            "launch_duration": self.launch_duration,
            "mu_required": self.mu_required if math.isfinite(self.mu_required) else None,
            "limit_usage": self.limit_usage.to_dict(),
            "peak_dough_acceleration": self.peak_dough_acceleration,
            "release": self.release.to_dict(),
            "release_twist_error": self.release_twist_error,
            "sample_rate": 1.0 / float(self.toss.t[1] - self.toss.t[0]),
        }


def _status(usage: Usage, release: Release) -> TossStatus:
    r = usage.ratios
    if not math.isfinite(usage.mu_required):
        return "pulling_finger"
    if r["friction"] > 1.0:
        return "friction_exceeded"
    if max(r["position"], r["velocity"], r["torque"]) > 1.0:
        return "limits_exceeded"
    if r["singularity"] > 1.0:
        return "arm_singular"
    if not release.min_clearance_after_release > 0.0:
        return "separation_failed"
    return "ok"


def _release(problem: TossProblem, toss: JointMotion, brake: JointMotion, T_b: float) -> Release:
    state = _release_state(toss)
    R = state.R
    after = brake.t > state.t + 1e-12
    clearance = release_clearance(
        problem.grasp, problem.dough, state, brake.t[after], brake.g_st[after], problem.gravity
    )
    # the hand's (dough-frame) world acceleration from the joint samples: R (Vdot_v + w x v),
    # along the release normal n: (R^T n) . (Vdot_v + w x v), all samples at once
    n = R[:, 2]
    V, Vd = brake.V_so[:-1], brake.Vdot_so[:-1]
    a_body = Vd[:, :3] + _cross_rows(V[:, 3:], V[:, :3])
    acc = np.einsum("nij,nj->ni", brake.g_so[:-1, :3, :3], a_body) @ n
    opened = int(np.searchsorted(brake.t[after], state.t + problem.finger_opening_time))
    return Release(
        hand_normal_acceleration=float(np.max(acc)),
        finger_opening_time=problem.finger_opening_time,
        min_clearance_after_release=float(np.min(clearance)),
        clearance_at_fingers_open=float(clearance[min(opened, len(clearance) - 1)]),
        brake_duration=T_b,
        margin=problem.brake_margin,
    )


def _peak_acceleration(toss: JointMotion) -> float:
    R = toss.g_so[:, :3, :3]
    a_body = toss.Vdot_so[:, :3] + np.cross(toss.V_so[:, 3:], toss.V_so[:, :3])
    return float(np.max(np.linalg.norm(np.einsum("nij,nj->ni", R, a_body), axis=1)))


def _build(problem: TossProblem, T_s: float, T_l: float, evaluations: int) -> TossPlan:
    R0 = problem.robot.fk(problem.q0)[:3, :3] @ problem.grasp.g_to[:3, :3]
    # the launch is stretched (by less than a period) to end on a tick of the stated rate
    count = max(2, math.ceil((T_s + T_l) * problem.rate - 1e-9))
    T_l = count / problem.rate - T_s
    profile = TwistProfile.build(problem.V_release, R0, T_s, T_l)
    t = np.arange(count + 1) / problem.rate
    toss = _toss_motion(problem, profile, t, problem.q0)
    brake_profile, brake = _brake_motion(problem, toss, None)
    usage = _usage(problem, toss, brake)
    release = _release(problem, toss, brake, brake_profile.duration)
    return TossPlan(
        status=_status(usage, release),
        limiting=usage.limiting,
        usage=usage.ratios,
        toss=toss,
        brake=brake,
        profile=profile,
        duration=profile.release_time,
        spin_duration=T_s,
        launch_duration=T_l,
        mu_required=usage.mu_required,
        limit_usage=usage.limits,
        peak_dough_acceleration=_peak_acceleration(toss),
        release=release,
        release_state=_release_state(toss),
        release_twist_error=float(np.linalg.norm(toss.V_so[-1] - problem.V_release)),
        evaluations=evaluations,
    )


def _release_state(toss: JointMotion) -> DoughState:
    g = toss.g_so[-1]
    R = g[:3, :3]
    V = toss.V_so[-1]
    return DoughState(p=g[:3, 3], v=R @ V[:3], R=R, omega=V[3:], t=float(toss.t[-1]))


def plan_toss(problem: TossProblem, *, warm_start: TossPlan | None = None) -> TossPlan:
    """Plan the toss of ``problem`` (module docstring).

    Args:
        problem: the toss asked for (validated when it was built).
        warm_start: a plan of a neighbouring target; its durations bracket the search.

    Returns:
        A :class:`TossPlan`; an infeasible target gives a failing ``status`` and its
        ``limiting`` constraint (never an exception): the longest spin-up with a launch of
        the geometric mean of ``launch_bounds`` when no spin-up is feasible, else the
        searched launch whose worst usage is least.
    """
    R0 = problem.robot.fk(problem.q0)[:3, :3] @ problem.grasp.g_to[:3, :3]
    m = problem.search_samples
    count = [0]
    spin_end: dict[float, Array] = {}
    cache: dict[tuple[str, float], bool] = {}
    worst: dict[float, float] = {}  # launch duration -> its largest usage ratio

    def spin_ok(T_s: float) -> bool:
        key = ("spin", T_s)
        if key not in cache:
            count[0] += 1
            # up to T_s the launch has not started: its final velocity (a Magnus integration
            # to the release) multiplies zero, so the spin-up is checked without it
            profile = TwistProfile(problem.V_release, R0, T_s, 1.0, np.zeros(3))
            toss = _toss_motion(problem, profile, np.linspace(0.0, T_s, m + 1), problem.q0)
            spin_end[T_s] = toss.q[-1]
            cache[key] = _usage(problem, toss, None, early_exit=True).feasible
        return cache[key]

    lo, hi = problem.spin_bounds
    guess = warm_start.spin_duration if warm_start is not None else None
    T_s = _min_feasible(spin_ok, lo, hi, problem.duration_rtol, guess)
    if T_s is None:  # report a mid-range launch: the longest would add its own failures
        return _build(problem, hi, math.sqrt(math.prod(problem.launch_bounds)), count[0])
    spin_ok(T_s)
    q_s = spin_end[T_s]

    def launch_ok(T_l: float) -> bool:
        key = ("launch", T_l)
        if key not in cache:
            count[0] += 1
            profile = TwistProfile.build(problem.V_release, R0, T_s, T_l)
            t = np.linspace(T_s, T_s + T_l, m + 1)
            toss = _toss_motion(problem, profile, t, q_s)
            _, brake = _brake_motion(problem, toss, m // 2)
            usage = _usage(problem, toss, brake, early_exit=True)
            worst[T_l] = max(usage.ratios.values())
            cache[key] = usage.feasible
        return cache[key]

    lo, hi = problem.launch_bounds
    T_l = _first_feasible(launch_ok, lo, hi, problem.duration_rtol)
    if T_l is None:  # infeasible: report the launch nearest to feasible
        T_l = min(worst, key=lambda k: worst[k])
    plan = _build(problem, T_s, T_l, count[0])
    log.info("toss plan %s: T_s %.3f s, T_l %.3f s", plan.status, T_s, plan.launch_duration)
    return plan
