"""The joint torques an arm needs to follow a catch plan (the catch window's ``torque`` edge).

The plan gives the tool's pose, body twist ``V(t)`` and its rate ``V'(t)`` on ``[0, t_f]``
(:meth:`CatchPlan.sample_many`). The joint motion that follows it is the toss's resolved
rates (:func:`tosscatch.planning.toss.joint_motion.resolve_motion`): the weighted
minimum-norm rates ``qdot = J# V`` with ``W = diag(1 / qdot_max^2)``, their exact derivative
``qddot``, ``q`` integrated by RK4 from the arm's configuration at ``t = 0``, and the torques
by RNEA. The hand is empty (the dough is in flight), so no load is added. The torque usage is
``max_t max_i |tau_i(t)| / tau_max,i`` over uniform samples at most ``step`` apart. The plan
is sampled once on the joint samples and their midpoints; each RK4 time reads the nearest of
those samples (:class:`_PlanTable`, a :class:`~tosscatch.planning.toss.SampledTwist`, so the
motion is integrated by the compiled kernels on the arm's chain).

This is the joint motion of a resolved-rate tracker of the plan, not of the catch controller
itself (:mod:`tosscatch.control.catch`, whose null-space ascent moves the redundant joints
otherwise): for a 6-joint arm the two coincide; for 7 the usage is that of one stated
redundancy resolution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.planning.catch.plan import CatchPlan, PlanSamples
from tosscatch.planning.toss.joint_motion import JointMotion, TwistSamples, resolve_motion
from tosscatch.robots import Robot

__all__ = ["PlanTorques", "plan_torques"]

_EYE4 = np.eye(4)


@dataclass(frozen=True)
class PlanTorques:
    """The joint motion of a plan and its torque usage.

    Attributes:
        motion: the joint samples (``t``, ``q``, ``qdot``, ``qddot``, ``tau``, ...).
        usage: ``max |tau_i| / tau_max,i`` [-] over the samples (0 without finite limits).
        joint: the joint index of that maximum. t_peak: its time [s] on the plan's clock.
    """

    motion: JointMotion
    usage: float
    joint: int
    t_peak: float


@dataclass(frozen=True)
class _PlanTable:
    """The plan's twist at the RK4's times, each read at the nearest of ``grid`` (the plan
    at ``t_f (0, 1, ..., M - 1) / (M - 1)``): world linear, body angular parts."""

    grid: PlanSamples
    t_f: float

    def samples(self, t: Array) -> TwistSamples:
        """The table at times ``t`` (N,) [s] (rounded to the nearest grid time, half to even)."""
        g, last = self.grid, len(self.grid.t) - 1
        j = np.clip(np.rint(t / self.t_f * last).astype(np.int64), 0, last)
        return TwistSamples(
            g.v_world[j], g.a_world[j], g.omega_body[j], g.omega_dot_body[j], angular_world=False
        )


def plan_torques(robot: Robot, plan: CatchPlan, q0: Array, step: float = 0.005) -> PlanTorques:
    """The torques of ``robot`` following ``plan`` from ``q0`` (n,) [rad] at ``t = 0``
    (module docstring), sampled at most ``step`` [s] apart on ``[0, t_f]``."""
    n_samples = max(2, math.ceil(plan.t_f / step) + 1)
    t = np.linspace(0.0, plan.t_f, n_samples)
    t_half = np.linspace(0.0, plan.t_f, 2 * n_samples - 1)  # RK4's midpoints too
    table = _PlanTable(plan.sample_many(t_half), plan.t_f)
    motion = resolve_motion(robot, q0, _EYE4, table, t, dough=None, gravity=0.0)
    limits = np.asarray(robot.torque_limits, dtype=float)
    ratio = np.abs(motion.tau) / limits  # inf limits: 0
    k, i = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return PlanTorques(motion, float(ratio[k, i]), int(i), float(t[k]))
