"""Time series for Satici Fig. 2a's new panels: limit usage and friction use per sample.

- :func:`limit_usage_over_time`: per sample the largest ratio over the joints of each kind
  (position, velocity, torque), the same ratios as :func:`~tosscatch.robots.limit_usage`
  (whose per-joint peaks are the maxima of these series over time);
- :func:`friction_use_over_time`: per sample the largest tangential-to-normal ratio of the
  finger forces of :func:`~tosscatch.grasp.distribute_wrench`, divided by mu. That
  distribution is one choice of forces, so this is an upper bound on the exact use
  (``mu_required / mu`` is the exact peak; per-sample exact values would cost a bisection of
  conic solves at every sample).
"""

from __future__ import annotations

import numpy as np

from tosscatch._validate import Array
from tosscatch.grasp import Grasp, distribute_wrench
from tosscatch.robots import Robot

__all__ = ["friction_use_over_time", "limit_usage_over_time"]


def limit_usage_over_time(robot: Robot, q: Array, qdot: Array, tau: Array) -> dict[str, Array]:
    """``{"position", "velocity", "torque"}``: (N,) largest ratio over the joints [-]."""
    lower, upper = robot.joint_limits
    bounded = np.isfinite(lower) & np.isfinite(upper)
    centre = np.where(
        bounded, 0.5 * (np.where(bounded, lower, 0.0) + np.where(bounded, upper, 0.0)), 0.0
    )
    half = np.where(
        bounded, 0.5 * (np.where(bounded, upper, 0.0) - np.where(bounded, lower, 0.0)), np.inf
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        position = np.where(half > 0.0, np.abs(np.asarray(q) - centre) / half, 0.0)
    return {
        "position": np.max(position, axis=1),
        "velocity": np.max(np.abs(np.asarray(qdot)) / robot.velocity_limits, axis=1),
        "torque": np.max(np.abs(np.asarray(tau)) / robot.torque_limits, axis=1),
    }


def friction_use_over_time(grasp: Grasp, F_o: Array, mu: float, gamma: float) -> Array:
    """(N,) ``max_i |f_t,i| / (mu f_n,i)`` of the distributed finger forces (inf: a finger
    would pull)."""
    return np.array(
        [float(np.max(distribute_wrench(grasp, f, mu, gamma).tangential_ratio)) / mu for f in F_o]
    )
