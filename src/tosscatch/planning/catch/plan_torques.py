"""The joint torques an arm needs to follow a catch plan (the catch window's ``torque`` edge).

The plan gives the tool's pose, body twist ``V(t)`` and its rate ``V'(t)`` on ``[0, t_f]``
(:meth:`CatchPlan.sample_many`). The joint motion that follows it is the toss's resolved
rates (:func:`tosscatch.planning.toss.joint_motion.resolve_motion`): the weighted
minimum-norm rates ``qdot = J# V`` with ``W = diag(1 / qdot_max^2)``, their exact derivative
``qddot``, ``q`` integrated by RK4 from the arm's configuration at ``t = 0``, and the torques
by RNEA. The hand is empty (the dough is in flight), so no load is added. The torque usage is
``max_t max_i |tau_i(t)| / tau_max,i`` over uniform samples at most ``step`` apart.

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
from tosscatch.lie.fast import cross
from tosscatch.planning.catch.plan import CatchPlan
from tosscatch.planning.toss.joint_motion import JointMotion, resolve_motion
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


def plan_torques(robot: Robot, plan: CatchPlan, q0: Array, step: float = 0.005) -> PlanTorques:
    """The torques of ``robot`` following ``plan`` from ``q0`` (n,) [rad] at ``t = 0``
    (module docstring), sampled at most ``step`` [s] apart on ``[0, t_f]``."""
    n_samples = max(2, math.ceil(plan.t_f / step) + 1)
    t = np.linspace(0.0, plan.t_f, n_samples)
    t_half = np.linspace(0.0, plan.t_f, 2 * n_samples - 1)  # RK4's midpoints too
    s = plan.sample_many(t_half)

    def twist(time: float, R: Array) -> tuple[Array, Array]:
        """The plan's body twist at the arm's own rotation ``R`` (the linear part is planned
        in the world frame), read at the nearest sample (RK4 asks only for ``t_half``)."""
        j = min(max(round(time / plan.t_f * (len(t_half) - 1)), 0), len(t_half) - 1)
        v, a, w, dw = s.v_world[j], s.a_world[j], s.omega_body[j], s.omega_dot_body[j]
        v_body = R.T @ v
        V, dV = np.empty(6), np.empty(6)
        V[:3], V[3:] = v_body, w
        dV[:3], dV[3:] = R.T @ a - cross(w, v_body), dw
        return V, dV

    motion = resolve_motion(robot, q0, _EYE4, twist, t, dough=None, gravity=0.0)
    limits = np.asarray(robot.torque_limits, dtype=float)
    ratio = np.abs(motion.tau) / limits  # inf limits: 0
    k, i = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return PlanTorques(motion, float(ratio[k, i]), int(i), float(t[k]))
