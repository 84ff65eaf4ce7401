r"""The planned absorb: the dough's twist at contact brought to rest within friction and limits.

**Profile** (the toss in reverse, :mod:`tosscatch.planning.toss`). On the absorb's clock
``tau = t - t_c`` the hand holds the contact twist while the fingers close (``T_c``), then the
dough's world linear velocity and its body angular velocity fall to zero,

    v(tau) = v_c (1 - P((tau - T_c) / T_v)),      w(tau) = w_c (1 - P((tau - T_c) / T_w)),

with their own durations: the translation's ``T_v`` moves the hand ``v_c T_v / 2`` further, so
it is kept short, while the spin's ``T_w`` is bounded below by the friction torque the
fingers can apply. ``P`` is a smooth trapezoid: its rate rises along the quintic smooth step
``S`` over the first ``r = 1/4`` of the interval, stays flat, and falls symmetrically,

    P'(x) = S(x / r) / (1 - r)  (x < r),  1 / (1 - r)  (r <= x <= 1 - r),  P'(1 - x) (x > 1 - r),

so the deceleration peaks at ``4/3`` of its mean where the quintic peaks at ``15/8`` (a 29 %
shorter spin-down at the same friction) and the torques stay continuous (``P'`` continuous,
``P''`` too). The joint motion is :func:`~tosscatch.planning.toss.resolve_motion` (rates
weighted by the speed limits: at a pose where the wrist roll's axis is the palm's normal it
carries the spin, the continuous joint with the 60 rad/s limit).

**The spin's duration in closed form.** The fingers decelerate the spin with the torque
``tau_z = I_z |w_z'|`` about the dough's normal (a disc: no gyroscopic torque about it); its peak
is ``I_z |w_z,c| / ((1 - r) T_w)``. ``k`` soft fingers at radii ``rho_i`` with normal forces
``f_i`` (sum ``N``) can apply at most ``sum_i (mu rho_i + gamma) f_i >= (mu rho_min + gamma) N``
(each tangential force within ``mu f_i``, each torsion within ``gamma f_i``), and the normal
force is at least the weight's share ``N_min = m g n_z`` once the fall is stopped (less a
downward deceleration along the normal, when the dough moved up at contact). Planning to
``mu / s`` (the safety factor ``s = catch.absorb_friction_safety``) gives

    T_w >= I_z |w_z,c| / ((1 - r) (mu rho_min / s + gamma) N_min),

a closed form (:func:`spin_duration_bound`: enough when the spin alone needs friction and
the normal force is at its least) that the search starts from; the search then
checks every sample of the resolved motion: the exact friction requirement of the planned
wrenches (:func:`~tosscatch.planning.toss.friction_screen.screened_min_friction`) within
``mu / s`` and the joint torques within their limits, and takes the least such ``T_w`` by
bisection (both demands fall as ``1 / T_w``). A longer spin-down lowers no joint speed (the
spin runs on the wrist roll, a continuous joint); the speeds are checked on the executed ticks.

**The tilt stop** (:func:`search_tilt`, before the spin-down). A matched catch hands over the
dough's tilt rates; held in the body frame they turn with the spin in the world and swing the
wrist at the spin's frequency (on seeds 5 and 6 a quarter-period stop peaked at 1.008 and
1.011 of joint 6's speed limit 15 ms after contact, in the resolved plan itself: the tracked
ticks follow it within 0.001). A shorter stop needs a larger tilting torque from the fingers'
normal forces, turning the rates back in the body lowers the swing but adds gyroscopic torque:
the search walks a grid of durations, turns and a flat ramp (:data:`TILT_RAMP`) on a fine
window from contact and keeps the first within :data:`SPEED_SHARE` of the speed limits, else
the least peak, among those whose friction stays within ``mu / s`` with every finger's normal
force at least :data:`TILT_NORMAL_SHARE` of its share of the weight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from tosscatch._validate import Array
from tosscatch.bodies import Dough
from tosscatch.grasp import Grasp
from tosscatch.planning.toss import JointMotion, resolve_motion
from tosscatch.planning.toss.friction_screen import screened_min_friction
from tosscatch.planning.toss.joint_motion import TwistSamples
from tosscatch.planning.toss.profile import smooth_step, smooth_steps
from tosscatch.robots import Robot, limit_usage

__all__ = [
    "MAX_DECELERATION_TIME",
    "SPEED_SHARE",
    "AbsorbPlan",
    "AbsorbProfile",
    "friction_order",
    "motion_of",
    "plan_absorb",
    "spin_duration_bound",
    "trapezoid_step",
    "trapezoid_steps",
]

RAMP = 0.25  # [-] share of the interval over which the trapezoid's rate rises (and falls)
MAX_DECELERATION_TIME = 5.0  # [s] the longest spin-down searched (as catch.absorb_duration's range)
SEARCH_SAMPLES = 40  # samples of a candidate's deceleration (and of its closing) checked
_RTOL = 0.05  # [-] relative tolerance of the duration search
_GROW = 1.25  # [-] factor by which an infeasible candidate grows
SPEED_SHARE = 0.95  # [-] share of the speed limits the plan aims at (room for tracking)
TILT_SHARES = (0.2, 0.225, 0.25, 0.275, 0.3, 0.35, 0.4, 0.5)  # [-] tilt stops, spin periods
TILT_TURNS = (0.0, 0.1, 0.2, 0.3, 0.4)  # [-] the tilt's turn back in the body, spin shares
TILT_SAMPLES = 60  # samples of a tilt candidate's window (from contact)
TILT_RAMP = 0.1  # [-] the tilt stop's ramp: a flatter rate, a lower peak torque per duration
TILT_NORMAL_SHARE = 0.05  # [-] each finger's least planned normal force over the tilt stop, in
# shares of the weight per finger (room for the tracking transient: without it seed 5's
# least-speed stop planned feasible pulled a finger on execution)


def trapezoid_step(x: float, r: float = RAMP) -> tuple[float, float]:
    """``P(x), P'(x)`` of the smooth trapezoid (module docstring), clamped to ``[0, 1]``."""
    if x <= 0.0:
        return 0.0, 0.0
    if x >= 1.0:
        return 1.0, 0.0
    c = 1.0 / (1.0 - r)
    if x > 1.0 - r:  # symmetric: P(x) = 1 - P(1 - x)
        p, dp = trapezoid_step(1.0 - x, r)
        return 1.0 - p, dp
    if x < r:
        u = x / r
        integral = u**4 * (2.5 - 3.0 * u + u * u)  # int_0^u S, S the quintic smooth step
        return c * r * integral, c * smooth_step(u)[0]
    return c * (0.5 * r + (x - r)), c


def trapezoid_steps(x: Array, r: float = RAMP) -> tuple[Array, Array]:
    """:func:`trapezoid_step` at every element of ``x`` (the same arithmetic; ``r <= 1/2``)."""
    x = np.asarray(x, dtype=float)
    c = 1.0 / (1.0 - r)
    flip = x > 1.0 - r  # symmetric: P(x) = 1 - P(1 - x)
    y = np.where(flip, 1.0 - x, x)
    u = np.clip(y / r, 0.0, 1.0)
    integral = u**4 * (2.5 - 3.0 * u + u * u)  # int_0^u S, S the quintic smooth step
    ramp = y < r
    p = np.where(ramp, c * r * integral, c * (0.5 * r + (y - r)))
    dp = np.where(ramp, c * smooth_steps(u)[0], c)
    p = np.where(flip, 1.0 - p, p)
    p = np.where(x <= 0.0, 0.0, np.where(x >= 1.0, 1.0, p))
    dp = np.where((x <= 0.0) | (x >= 1.0), 0.0, dp)
    return p, dp


@dataclass(frozen=True)
class AbsorbProfile:
    """The dough's planned twist from contact to rest (module docstring).

    Attributes:
        v_c_world: the dough's world linear velocity at contact (3,) [m/s].
        w_c_body: its body angular velocity at contact (3,) [rad/s].
        t_contact: contact time on the scenario clock [s].
        close_time: ``T_c`` [s]. translation_time: ``T_v`` [s] > 0. spin_time: ``T_w`` [s] > 0.
        tilt_share: the tilt stop's duration in spin periods [-] (:attr:`tilt_time`).
        tilt_ramp: the tilt stop's ramp share ``r`` of :func:`trapezoid_step` [-].
        tilt_turn: the share of the spin's angle by which the tilt rates turn back in the
            body while they stop [-] (0: held in the body, turning with the spin in the
            world; 1: held in the world, which needs twice the body-held gyroscopic torque).
    """

    v_c_world: Array
    w_c_body: Array
    t_contact: float
    close_time: float
    translation_time: float
    spin_time: float
    tilt_share: float = 0.25
    tilt_turn: float = 0.0
    tilt_ramp: float = RAMP

    @property
    def rest_time(self) -> float:
        """Time after contact at which the dough is at rest on the plan [s]."""
        return self.close_time + max(self.translation_time, self.spin_time)

    @property
    def tilt_time(self) -> float:
        """Time from contact in which the tilt rates stop [s]: ``tilt_share`` spin periods.

        A matched catch hands over the dough's tilt rates (body x, y). Held in the body
        frame they turn with the spin at ``w_z`` in the world, and the wrist swings at the
        spin's frequency; stopped fast they need a tilting torque the fingers' normal forces
        may not give. :func:`plan_absorb` searches the share (and ``tilt_turn``) between the
        two. Without spin, the translation's time.
        """
        w_z = abs(float(self.w_c_body[2]))
        if w_z == 0.0:
            return self.translation_time
        return min(self.translation_time, self.tilt_share * 2.0 * math.pi / w_z)

    def twist(self, t: float, R_so: Array) -> tuple[Array, Array]:
        """The :data:`~tosscatch.planning.toss.joint_motion.TwistFunction` of the profile
        (:meth:`samples` at one time)."""
        V, Vdot = self.samples(np.array([t])).body(np.asarray(R_so)[None])
        return V[0], Vdot[0]

    def samples(self, t: Array) -> TwistSamples:
        """The profile's time-dependent parts at every time of ``t`` (N,) [s] (a
        :class:`~tosscatch.planning.toss.joint_motion.SampledTwist`, body angular part; the
        tilt turns back in the body by a share of the spin's angle)."""
        t = np.asarray(t, dtype=float)
        tau = t - self.t_contact - self.close_time
        p_v, dp_v = trapezoid_steps(tau / self.translation_time)
        p_w, dp_w = trapezoid_steps(tau / self.spin_time)
        v_c, w_c = self.v_c_world, self.w_c_body
        v = v_c * (1.0 - p_v)[:, None]
        a = -v_c * dp_v[:, None] / self.translation_time
        w = w_c * (1.0 - p_w)[:, None]
        w_dot = -w_c * dp_w[:, None] / self.spin_time
        T_t = self.tilt_time  # the tilt rates stop first, from contact
        p_t, dp_t = trapezoid_steps((t - self.t_contact) / T_t, self.tilt_ramp)
        angle = self.tilt_turn * w_c[2] * (t - self.t_contact)
        c, sn = np.cos(angle), np.sin(angle)
        b = np.stack((c * w_c[0] + sn * w_c[1], -sn * w_c[0] + c * w_c[1]), axis=1)
        db = -self.tilt_turn * w_c[2] * np.stack((-b[:, 1], b[:, 0]), axis=1)
        w[:, :2] = b * (1.0 - p_t)[:, None]
        w_dot[:, :2] = db * (1.0 - p_t)[:, None] - b * dp_t[:, None] / T_t
        return TwistSamples(v_world=v, a_world=a, w=w, w_dot=w_dot, angular_world=False)


def spin_duration_bound(
    dough: Dough,
    grasp: Grasp,
    profile: AbsorbProfile,
    R_c: Array,
    gravity: float,
    mu: float,
    gamma: float,
) -> float:
    """The ``T_w`` [s] at which the fingers' friction torque at ``mu`` stops the spin even at
    the least normal force (module docstring); ``mu`` is the planning coefficient (the
    fingers' over the safety factor), ``R_c`` the dough's orientation at contact; ``inf``
    when no normal force is left."""
    _, I_z = dough.principal_inertia(profile.t_contact)
    rho = float(np.min(np.linalg.norm(grasp.g_oc[:, :2, 3], axis=1)))
    n = R_c[:, 2]
    # the translation's deceleration along the normal: -(n . v_c) P'/T_v, least at P' = 1/(1-r)
    a_n = -float(n @ profile.v_c_world) / ((1.0 - RAMP) * profile.translation_time)
    N_min = dough.mass * (gravity * float(n[2]) + min(0.0, a_n))
    if N_min <= 0.0:
        return math.inf
    peak = I_z * abs(float(profile.w_c_body[2])) / (1.0 - RAMP)  # [N m s]
    return peak / ((mu * rho + gamma) * N_min)


@dataclass(frozen=True)
class AbsorbPlan:
    """A planned absorb (:func:`plan_absorb`).

    Attributes:
        status: ``ok`` (friction within ``mu_limit`` and torques within their limits at the
            searched samples) or ``infeasible`` (no spin-down up to
            :data:`MAX_DECELERATION_TIME` keeps them: the longest is kept).
        profile: the searched :class:`AbsorbProfile`.
        spin_time_bound: the closed-form ``T_w`` of :func:`spin_duration_bound` [s].
        mu_planned: the exact friction requirement of the planned wrenches on the searched
            samples [-]; mu_limit: the coefficient they were planned to, ``mu / s`` [-].
        evaluations: candidate motions the search resolved.
        speed_usage_tilt: the chosen tilt stop's peak joint-speed usage on its window's
            samples [-] (the search aims at :data:`SPEED_SHARE`; nan: not searched).
    """

    status: str
    profile: AbsorbProfile
    spin_time_bound: float
    mu_planned: float
    mu_limit: float
    evaluations: int
    speed_usage_tilt: float = math.nan


def _samples(profile: AbsorbProfile) -> Array:
    """Sample times of a candidate: the closing and the deceleration, each finely enough."""
    t0 = profile.t_contact
    close = np.linspace(0.0, profile.close_time, 5)[:-1] if profile.close_time > 0 else np.zeros(0)
    decel = profile.close_time + np.linspace(0.0, profile.rest_time - profile.close_time,
                                             SEARCH_SAMPLES + 1)  # fmt: skip
    return np.asarray(t0 + np.concatenate((close, decel)), dtype=float)


def friction_order(F_o: Array, grasp: Grasp) -> NDArray[np.intp]:
    """Samples by an estimate of their friction demand, worst first (the cost, not the result)."""
    rho = float(np.mean(np.linalg.norm(grasp.g_oc[:, :2, 3], axis=1)))
    demand = np.hypot(F_o[:, 0], F_o[:, 1]) + np.abs(F_o[:, 5]) / rho
    return np.argsort(-demand / np.maximum(F_o[:, 2], 1e-9)).astype(np.intp)


def motion_of(
    robot: Robot, q_c: Array, grasp: Grasp, dough: Dough, profile: AbsorbProfile, t: Array,
    gravity: float,
) -> JointMotion:  # fmt: skip
    """The resolved joint motion of ``profile`` on ``t`` from the contact pose ``q_c``."""
    return resolve_motion(robot, q_c, grasp.g_to, profile, t, dough=dough, gravity=gravity)


def checks_hold(
    robot: Robot, motion: JointMotion, grasp: Grasp, mu_limit: float, gamma: float,
    min_normal: float,
) -> tuple[bool, float]:  # fmt: skip
    """``(feasible, mu_required)`` of a candidate's samples: friction within ``mu_limit``,
    torques within their limits (module docstring)."""
    if not (np.all(np.isfinite(motion.qdot)) and np.all(np.isfinite(motion.tau))):
        return False, math.inf
    if limit_usage(robot, motion.t, motion.q, motion.qdot, motion.tau).peak()["torque"] > 1.0:
        return False, math.nan
    order = friction_order(motion.F_o, grasp)
    req = screened_min_friction(grasp, motion.F_o, gamma, min_normal, order)
    return bool(req.status == "ok" and req.mu <= mu_limit), float(req.mu)


def plan_absorb(
    robot: Robot,
    dough: Dough,
    grasp: Grasp,
    q_c: Array,
    first: AbsorbProfile,
    *,
    gravity: float,
    mu_limit: float,
    gamma: float,
    min_normal: float,
) -> AbsorbPlan:
    """Search the tilt stop (:func:`search_tilt`), then the spin-down's duration ``T_w``
    (module docstring) from ``first`` (whose ``translation_time`` is kept and whose
    ``spin_time`` is the lower bound)."""
    checks = (mu_limit, gamma, min_normal)
    first, speed, tilt_count = search_tilt(robot, dough, grasp, q_c, first, gravity, checks)
    plan = _plan_spin(robot, dough, grasp, q_c, first, gravity, checks)
    return AbsorbPlan(plan.status, plan.profile, plan.spin_time_bound, plan.mu_planned,
                      plan.mu_limit, plan.evaluations + tilt_count, speed)  # fmt: skip


def tilt_window(profile: AbsorbProfile) -> Array:
    """Uniform samples from contact over the tilt stop and the closing, where it acts."""
    end = max(profile.tilt_time, profile.close_time)
    return np.asarray(profile.t_contact + np.linspace(0.0, end, TILT_SAMPLES + 1), dtype=float)


def search_tilt(
    robot: Robot, dough: Dough, grasp: Grasp, q_c: Array, first: AbsorbProfile,
    gravity: float, checks: tuple[float, float, float],
) -> tuple[AbsorbProfile, float, int]:  # fmt: skip
    """``(profile, speed usage, evaluations)``: the tilt stop (:data:`TILT_SHARES` x
    :data:`TILT_TURNS`) whose window (:func:`tilt_window`) keeps friction within ``mu / s``
    and the torques within their limits at the least peak joint-speed usage, the first
    within :data:`SPEED_SHARE` in the order of the grid (shortest turn, then stop);
    ``first`` unchanged when none is feasible or there is no spin."""
    if float(first.w_c_body[2]) == 0.0 or not np.any(first.w_c_body[:2]):
        return first, math.nan, 0
    best: tuple[float, AbsorbProfile] | None = None
    count = 0
    weight_share = TILT_NORMAL_SHARE * dough.mass * gravity / len(grasp.g_oc)
    checks = (checks[0], checks[1], max(checks[2], weight_share))
    for turn in TILT_TURNS:
        for share in TILT_SHARES:
            p = replace(first, tilt_share=share, tilt_turn=turn, tilt_ramp=TILT_RAMP)
            motion = motion_of(robot, q_c, grasp, dough, p, tilt_window(p), gravity)
            count += 1
            if not checks_hold(robot, motion, grasp, *checks)[0]:
                continue
            speed = limit_usage(robot, motion.t, motion.q, motion.qdot, motion.tau).peak()
            if best is None or speed["velocity"] < best[0]:
                best = (speed["velocity"], p)
            if best[0] <= SPEED_SHARE:
                return best[1], best[0], count
    if best is None:
        return first, math.nan, count
    return best[1], best[0], count


def _plan_spin(
    robot: Robot, dough: Dough, grasp: Grasp, q_c: Array, first: AbsorbProfile,
    gravity: float, checks: tuple[float, float, float],
) -> AbsorbPlan:  # fmt: skip
    """The spin-down search of :func:`plan_absorb` (its tilt stop fixed)."""
    mu_limit, gamma, min_normal = checks
    R_c = (robot.fk(q_c) @ grasp.g_to)[:3, :3]
    bound = spin_duration_bound(dough, grasp, first, R_c, gravity, mu_limit, gamma)
    lower = max(first.spin_time, first.translation_time)
    count = [0]
    found: dict[float, tuple[bool, float]] = {}

    def feasible(T_w: float) -> bool:
        if T_w not in found:
            count[0] += 1
            p = _with_spin(first, T_w)
            motion = motion_of(robot, q_c, grasp, dough, p, _samples(p), gravity)
            found[T_w] = checks_hold(robot, motion, grasp, mu_limit, gamma, min_normal)
        return found[T_w][0]

    hi = min(max(lower, bound if math.isfinite(bound) else lower), MAX_DECELERATION_TIME)
    lo = lower
    while not feasible(hi):
        if hi >= MAX_DECELERATION_TIME:
            return _plan("infeasible", first, hi, bound, found[hi][1], mu_limit, count[0])
        lo, hi = hi, min(hi * _GROW, MAX_DECELERATION_TIME)
    if lo == lower and hi > lower:  # feasible at the bound: is a shorter one feasible?
        lo = max(lower, hi / 1.5)
        if feasible(lo):
            return _plan("ok", first, lo, bound, found[lo][1], mu_limit, count[0])
    while hi - lo > _RTOL * hi and hi > lower:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return _plan("ok", first, hi, bound, found[hi][1], mu_limit, count[0])


def _with_spin(p: AbsorbProfile, T_w: float) -> AbsorbProfile:
    return replace(p, spin_time=T_w)


def _plan(
    status: str, first: AbsorbProfile, T_w: float, bound: float, mu: float, mu_limit: float,
    evaluations: int,
) -> AbsorbPlan:  # fmt: skip
    return AbsorbPlan(status, _with_spin(first, T_w), bound, mu, mu_limit, evaluations)
