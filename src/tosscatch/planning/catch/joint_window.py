"""The catch window from the arm's joints (instead of a reach ball).

A catch time ``T`` is admissible when the arm reaches the catch pose there: the catch point
``g(T)`` with the tool's z-axis along the dough's normal ``n(T)`` and, in ``matched`` mode,
the end twist (the dough point's velocity ``g'(T)``, the dough's spin about ``n``, no tilt
rate; ``stop`` mode: at rest), by :func:`tosscatch.robots.joint_reach.pose_reach`: within the
position limits (inverse kinematics), a stated distance from singularity (``sigma_min``) and
the velocity limits (at most ``usage_max`` of them, for the tracking's transient).
With a finite ``torque_usage_max``, ``T`` is admissible only when the arm can also follow the
plan to that catch within the torque limits: the fixed-time plan at ``T`` from the tool's
state now (the planner's own :func:`~tosscatch.planning.catch.plan._solve`) followed by
resolved rates from the arm's configuration now (:func:`arm_now`), its torques by inverse
dynamics (:func:`~tosscatch.planning.catch.plan_torques.plan_torques`), at most
``torque_usage_max`` of the limits (edge ``"torque"``). A ``T`` whose fixed-time plan fails
is inadmissible there: its torques are unknown, and the planner, which solves the same
fixed-time problem at the ``T`` it picks, would fail on it too (Talos' window at h_d 0.02 m
held two such holes, 1-9 ms and 66-68 ms after the brake, and the plans picked there failed
with ``solver_failed``). :func:`joint_windows` returns the window with and without the torque
edge (the caller's fallback when the torques leave no catch time).
With a landing after t_f (``hold`` > 0, :mod:`tosscatch.scenarios.pizza.landing`: the hand
follows the dough for that long before it touches), ``T`` is admissible only when the pose at
``T + hold`` is reached too (the same matched pose on the predicted path), so the window leaves
room for the landing.

The window's edges come from sampling the predicted catch-point path every ``step`` seconds
over ``span`` seconds from the dough's descent (each IK warm-started from the previous
sample's solution, so the samples stay on one solution branch), then bisecting each change
of admissibility to ``tol`` seconds. A window narrower than ``step`` between two samples is
missed; the test against a brute-force scan on a finer grid bounds that. The torques are
judged afterwards, inside each interval of that window (sampled every ``step`` seconds and at
least ``_TORQUE_SAMPLES`` times, then bisected to ``tol``): a plan is solved per judged time,
the pose edges are those without the torques, and a window whose torques never bind is the
window without them, edge for edge.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.planning.catch.flight import CatchTarget
from tosscatch.planning.catch.plan import _solve
from tosscatch.planning.catch.plan_torques import plan_torques
from tosscatch.planning.catch.problem import CatchProblem, ReachWindow
from tosscatch.robots import Robot, inverse_kinematics
from tosscatch.robots.joint_reach import PoseReach, ReachArrays, pose_reach

__all__ = ["JointReach", "JointWindows", "arm_now", "joint_window", "joint_windows"]

_ZERO6 = np.zeros(6)  # the twist of the first, twist-free pose check (read only)
_TORQUE_SAMPLES = 8
"""Least number of judged catch times per pose interval (a pose window narrower than ``step``
is still sampled across)."""


@dataclass(frozen=True)
class JointReach:
    """How the catch window is judged from the joints (the keys ``catch.reach_*``).

    Attributes:
        sigma_min: least smallest singular value of the body Jacobian [-] at the catch pose.
        usage_max: most velocity-limit usage of the end twist's joint velocity [-].
        step: sampling step [s] of the catch-point path. span: sampled length [s].
        tol: bisection tolerance [s] of the edges.
        torque_usage_max: most torque-limit usage [-] of the plan to the catch (inf: not
            judged). torque_step: the plan's joint samples at most this far apart [s].
        hold: the time [s] after ``T`` for which the pose must stay reachable (a landing),
            or a function of ``T`` [s] giving it (a landing whose length depends on the
            estimate's uncertainty at ``T``).
    """

    sigma_min: float = 0.1
    usage_max: float = 0.9
    hold: float | Callable[[float], float] = 0.0
    step: float = 0.01
    span: float = 0.6
    tol: float = 1e-4
    torque_usage_max: float = 1.0
    torque_step: float = 0.005

    def hold_at(self, T: float) -> float:
        """The hold [s] after the catch time ``T`` [s]."""
        return float(self.hold(T)) if callable(self.hold) else float(self.hold)


def _check(
    robot: Robot, problem: CatchProblem, T: float, q_seed: Array, reach: JointReach,
    arrays: ReachArrays | None = None,
) -> PoseReach:  # fmt: skip
    """The catch pose at ``T`` and, with a ``hold``, at ``T + hold`` (module docstring), IK
    from ``q_seed``; the result at ``T`` unless the later pose fails. ``arrays``: the
    robot's, gathered once per window (None: at each pose)."""
    out = _check_at(robot, problem, T, q_seed, reach, arrays)
    hold = reach.hold_at(T) if out.ok else 0.0
    if hold <= 0.0:
        return out
    later = _check_at(robot, problem, T + hold, out.q, reach, arrays)
    return (
        out
        if later.ok
        else PoseReach(False, later.constraint, out.q, later.sigma_min, later.velocity_usage)
    )


def _check_at(
    robot: Robot, problem: CatchProblem, T: float, q_seed: Array, reach: JointReach,
    arrays: ReachArrays | None = None,
) -> PoseReach:  # fmt: skip
    """The catch pose at ``T`` (module docstring), IK from ``q_seed``."""
    f = problem.flight
    p, z = problem.catch_point(T), f.normal(T)
    first = pose_reach(robot, p, z, _ZERO6, q_seed, 0.0, arrays=arrays)  # where the tool would be
    if not first.ok:
        return first
    R_tool = robot.fk(first.q)[:3, :3]
    V = np.zeros(6)
    if problem.mode == "matched":
        V[:3] = R_tool.T @ problem.catch_velocity(T)
        V[5] = problem.end_spin(T)
    out = pose_reach(robot, p, z, V, first.q, reach.sigma_min, arrays=arrays)
    if out.ok and out.velocity_usage > reach.usage_max:
        return PoseReach(False, "joint_velocity", out.q, out.sigma_min, out.velocity_usage)
    return out


@dataclass(frozen=True)
class JointWindows:
    """The catch window of :func:`joint_windows` with and without its torque edge.

    Attributes:
        window: the admissible catch times (every check of the module docstring).
        pose: the same without the torques (position and speed limits, manipulability,
            the hold); ``window`` when the torques are not judged.
    """

    window: ReachWindow
    pose: ReachWindow

    @property
    def torque_binds(self) -> bool:
        """Whether the torques leave no catch time of a non-empty pose window."""
        return bool(self.pose.intervals) and not self.window.intervals


def joint_window(
    robot: Robot, problem: CatchProblem, q_seed: Array, reach: JointReach | None = None
) -> ReachWindow:
    """The admissible catch times of ``problem`` from ``robot``'s joints, IK from ``q_seed``
    (the arm now), as a :class:`ReachWindow` on the problem's clock (module docstring)."""
    return joint_windows(robot, problem, q_seed, reach).window


def joint_windows(
    robot: Robot, problem: CatchProblem, q_seed: Array, reach: JointReach | None = None
) -> JointWindows:
    """:func:`joint_window` and the window without its torque edge, from one sampling."""
    reach = JointReach() if reach is None else reach
    target = problem.flight.catch_target(problem.l_h)
    vz, gam = float(target.v0[2]), target.gravity
    lo = max(problem.t_min, vz / gam) if gam > 0.0 else problem.t_min
    hi = min(problem.t_max, lo + reach.span)
    times = np.arange(lo, hi + 0.5 * reach.step, reach.step)
    q = np.asarray(q_seed, dtype=float)
    arrays = ReachArrays.of(robot)
    samples: list[tuple[float, PoseReach]] = []
    for T in times.tolist():
        r = _check(robot, problem, T, q, reach, arrays)
        if r.constraint != "joint_limits":
            q = r.q  # keep to the branch
        samples.append((T, r))
    pose = _edges(robot, problem, samples, reach, arrays)
    if not pose.intervals or not _judges_torque(robot, reach):
        return JointWindows(pose, pose)
    q_now = arm_now(robot, problem, q_seed)
    return JointWindows(_torque_cut(robot, problem, pose, q_now, reach), pose)


def _edges(
    robot: Robot, problem: CatchProblem, samples: list[tuple[float, PoseReach]],
    reach: JointReach, arrays: ReachArrays,
) -> ReachWindow:  # fmt: skip
    intervals: list[tuple[float, float]] = []
    lower: list[str] = []
    upper: list[str] = []
    start: float | None = None
    for i, (T, r) in enumerate(samples):
        prev = samples[i - 1] if i else None
        if r.ok and start is None:
            if prev is None:
                start, why = T, "descends"
            else:
                start, why = _bisect(robot, problem, prev, (T, r), reach, arrays)
            lower.append(why)
        if not r.ok and start is not None and prev is not None:
            end, why = _bisect(robot, problem, (T, r), prev, reach, arrays)
            intervals.append((start, end))
            upper.append(why)
            start = None
    if start is not None:
        intervals.append((start, samples[-1][0]))
        upper.append("span")
    return ReachWindow(tuple(intervals), tuple(lower), tuple(upper))


def _bisect(
    robot: Robot, problem: CatchProblem, bad: tuple[float, PoseReach],
    good: tuple[float, PoseReach], reach: JointReach, arrays: ReachArrays,
) -> tuple[float, str]:  # fmt: skip
    """The admissible edge between an inadmissible and an admissible sample, and the
    constraint that holds it (the inadmissible side's)."""
    (t_bad, r_bad), (t_good, r_good) = bad, good
    n = max(1, math.ceil(math.log2(abs(t_good - t_bad) / reach.tol)))
    for _ in range(n):
        t_mid = 0.5 * (t_bad + t_good)
        r_mid = _check(robot, problem, t_mid, r_good.q, reach, arrays)
        if r_mid.ok:
            t_good, r_good = t_mid, r_mid
        else:
            t_bad, r_bad = t_mid, r_mid
    return t_good, r_bad.constraint


def _judges_torque(robot: Robot, reach: JointReach) -> bool:
    finite = bool(np.any(np.isfinite(robot.torque_limits)))
    return finite and math.isfinite(reach.torque_usage_max)


def arm_now(robot: Robot, problem: CatchProblem, q_seed: Array) -> Array:
    """The configuration (n,) [rad] that places the tool at the problem's pose now: ``q_seed``
    when it does (to 1e-9 m and rad), else inverse kinematics from it (the arm moved since)."""
    q = np.asarray(q_seed, dtype=float)
    T_now = np.eye(4)
    T_now[:3, :3], T_now[:3, 3] = problem.tool.R, problem.tool.p
    if np.max(np.abs(robot.fk(q) - T_now)) < 1e-9:  # rotation and position entries alike
        return q
    ik = inverse_kinematics(robot, T_now, q, tol_position=1e-9, tol_rotation=1e-9)
    return ik.q


def _torque_usage(
    robot: Robot, problem: CatchProblem, T: float, q_now: Array, reach: JointReach
) -> float:
    """The torque usage [-] of the fixed-time plan to the catch at ``T`` (nan: no plan)."""
    return _usage_of(robot, *_plain(problem), T, q_now, reach)


def _plain(problem: CatchProblem) -> tuple[CatchProblem, CatchTarget]:
    """``problem`` without its window and approach (the fixed-time plans'), its target."""
    plain = dataclasses.replace(problem, reach=None, approach=None)
    return plain, plain.flight.catch_target(plain.l_h)


def _usage_of(
    robot: Robot, plain: CatchProblem, target: CatchTarget, T: float, q_now: Array,
    reach: JointReach,
) -> float:  # fmt: skip
    """:func:`_torque_usage` from :func:`_plain`'s ``(plain, target)``, made once per cut."""
    plan = _solve(plain, target, None, 0.0, (T, "fixed"))
    if not plan.ok:
        return math.nan
    return plan_torques(robot, plan, q_now, reach.torque_step).usage


def _torque_cut(
    robot: Robot, problem: CatchProblem, window: ReachWindow, q_now: Array, reach: JointReach
) -> ReachWindow:
    """The parts of ``window`` whose plans stay within the torque limits (module docstring)."""

    plain, target = _plain(problem)  # one for every plan

    def ok(T: float) -> bool:  # a failed plan (nan) is inadmissible (module docstring)
        return _usage_of(robot, plain, target, T, q_now, reach) <= reach.torque_usage_max

    intervals: list[tuple[float, float]] = []
    lower: list[str] = []
    upper: list[str] = []
    for (lo, hi), why_lo, why_hi in zip(window.intervals, window.lower, window.upper, strict=True):
        times = np.linspace(lo, hi, max(_TORQUE_SAMPLES, math.ceil((hi - lo) / reach.step) + 1))
        good = [ok(T) for T in times.tolist()]
        start: float | None = lo if good[0] else None
        why = why_lo
        for i in range(1, len(times)):
            if good[i] and not good[i - 1]:
                start, why = _torque_edge(ok, times[i - 1], times[i], reach.tol), "torque"
            elif good[i - 1] and not good[i] and start is not None:
                intervals.append((start, _torque_edge(ok, times[i], times[i - 1], reach.tol)))
                lower.append(why)
                upper.append("torque")
                start = None
        if start is not None:
            intervals.append((start, hi))
            lower.append(why)
            upper.append(why_hi)
    return ReachWindow(tuple(intervals), tuple(lower), tuple(upper))


def _torque_edge(ok: Callable[[float], bool], t_bad: float, t_good: float, tol: float) -> float:
    """The admissible end of the torque's change between ``t_bad`` and ``t_good`` [s]."""
    for _ in range(max(1, math.ceil(math.log2(abs(t_good - t_bad) / tol)))):
        t_mid = 0.5 * (t_bad + t_good)
        if ok(t_mid):
            t_good = t_mid
        else:
            t_bad = t_mid
    return float(t_good)
