"""The brake after the release, executed on the bare arm (the planned toss's last part).

At the release the dough leaves the hand, so the arm carries no load: the brake
(:class:`~tosscatch.planning.toss.plan.TossPlan`'s ``brake``, the hand falling behind the
dough at ``-(1 + margin) g`` along its normal) is tracked by computed torque on the arm alone,

    tau = RNEA(q, qdot, qddot_plan + K_p (q_plan - q) + K_v (qdot_plan - qdot)),

at the control rate (zero-order hold, RK4 on the arm, :func:`~tosscatch.sim.arm.step_rk4`),
starting from the tracked toss's state at the release (not the plan's). The gains (assumed:
``K_p = 400 1/s^2``, ``K_v = 40 1/s``, critically damped at 20 rad/s, the null-space gains of
:func:`~tosscatch.planning.toss.track_plan`) pull the arm back onto the plan within the
brake's tenth of a second. Measured on the default run and runs 0, 5 and 10 of
``examples/campaign_robustness.toml``: the tracked release is within 7e-5 rad and 3e-3 rad/s
of the plan's, so the gains' pull towards the plan is at most 0.015 m/s^2 along the normal at
the first tick (the margin leaves 1.96 m/s^2), and the executed clearance stays within
0.15 mm of the planned brake's own; it is 0.41-0.75 um at the first tick on runs 0-19, never
inside. (The planned brake's fingertips open the gap slower than ``margin g t^2 / 2``,
0.25 of 0.39 mm at 20 ms on the default run, while its palm's gap grows by 0.398 mm: the
hand's z-axis turns 0.14 degrees away from the dough's normal by then, 0.58 by 50 ms, its
rotation being scaled down to rest, :mod:`~tosscatch.planning.toss.release`.)

Everything reported is recomputed from the executed samples: the hand's acceleration along
the dough's release normal (finite differences of the tool velocity at the dough's centre),
the limits (:func:`~tosscatch.robots.limit_usage`) and the clearance of the palm and
fingertips below the dough flying from its tracked release state
(:func:`~tosscatch.planning.toss.release.release_clearance`; the fingertips are kept at their
contact points while they open, the conservative choice of :mod:`tosscatch.planning.toss`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.bodies.dough import Dough, DoughState
from tosscatch.grasp import Grasp
from tosscatch.planning.toss import TossPlan
from tosscatch.planning.toss.release import release_clearance
from tosscatch.robots import LimitUsage, Robot, limit_usage
from tosscatch.sim.arm import step_rk4

__all__ = ["BRAKE_GAINS", "ExecutedBrake", "execute_brake"]

BRAKE_GAINS = (400.0, 40.0)
"""``(K_p [1/s^2], K_v [1/s])`` of the brake's computed torque (module docstring)."""


@dataclass(frozen=True)
class ExecutedBrake:
    """The brake as executed, at the control ticks (the release first).

    Attributes:
        t: times (N,) [s, toss clock]. q, qdot, tau: (N, n) [rad, rad/s, N m].
        g_st: tool poses (N, 4, 4).
        hand_normal_acceleration: the largest (least negative) acceleration of the hand at
            the dough's centre along the dough's release normal over the brake [m/s^2].
        clearance: per tick after the release (N - 1,) [m]; min_clearance: its minimum.
        limit_usage: per-joint peak usage over the brake's ticks.
    """

    t: Array
    q: Array
    qdot: Array
    tau: Array
    g_st: Array
    hand_normal_acceleration: float
    clearance: Array
    min_clearance: float
    limit_usage: LimitUsage


def _track(robot: Robot, plan: TossPlan, q: Array, qd: Array) -> dict[str, Array]:
    """Computed torque along ``plan.brake`` from ``(q, qd)`` at the plan's rate."""
    B = plan.brake
    kp, kv = BRAKE_GAINS
    rows: dict[str, list[Array]] = {"q": [q], "qdot": [qd], "tau": []}
    for i in range(len(B.t) - 1):
        dt = float(B.t[i + 1] - B.t[i])
        qdd = B.qddot[i] + kp * (B.q[i] - q) + kv * (B.qdot[i] - qd)
        tau = robot.inverse_dynamics(q, qd, qdd)
        q, qd = step_rk4(robot, q, qd, tau, dt)
        rows["tau"].append(tau)
        rows["q"].append(q)
        rows["qdot"].append(qd)
    rows["tau"].append(rows["tau"][-1] if rows["tau"] else np.zeros_like(q))
    return {k: np.array(val) for k, val in rows.items()}


def execute_brake(
    robot: Robot, plan: TossPlan, grasp: Grasp, dough: Dough, release: DoughState,
    q_release: Array, qdot_release: Array, gravity: float,
) -> ExecutedBrake:  # fmt: skip
    """Track ``plan.brake`` on the bare arm from the tracked release (module docstring).

    Args:
        robot: the arm. plan: the toss plan (its ``brake`` samples, uniform in time).
        grasp: the grasp (the hand's points). dough: the dough in flight (constant shape).
        release: the dough's tracked state at the release (toss clock).
        q_release, qdot_release: the arm at the release (n,).
        gravity: [m/s^2].
    """
    rows = _track(robot, plan, np.asarray(q_release, float), np.asarray(qdot_release, float))
    t = release.t + (plan.brake.t - plan.brake.t[0])
    g_st = np.array([robot.fk(q) for q in rows["q"]])
    g_so = g_st @ grasp.g_to  # where a dough still held would be: the hand at its centre
    p = g_so[:, :3, 3]
    dt = np.diff(t)
    v = np.diff(p, axis=0) / dt[:, None]
    a = np.diff(v, axis=0) / (0.5 * (dt[1:] + dt[:-1]))[:, None]
    n = release.R[:, 2]
    acc = float(np.max(a @ n)) if len(a) else float("nan")
    clearance = release_clearance(grasp, dough, release, t[1:], g_st[1:], gravity)
    return ExecutedBrake(
        t=t, q=rows["q"], qdot=rows["qdot"], tau=rows["tau"], g_st=g_st,
        hand_normal_acceleration=acc, clearance=clearance,
        min_clearance=float(np.min(clearance)) if len(clearance) else float("nan"),
        limit_usage=limit_usage(robot, t, rows["q"], rows["qdot"], rows["tau"]),
    )  # fmt: skip
