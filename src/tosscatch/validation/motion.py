"""The tool's recorded motion, interpolated between its control-rate samples.

Replaying 1 kHz samples as steps makes MuJoCo's contact forces spike at every sample (the
hand's velocity jumps). :class:`ToolMotion` is a C1 interpolant instead: on each interval
``[t_k, t_k+1]`` of length ``h``, with ``s = (t - t_k) / h``,

- position: the cubic Hermite curve through ``p_k``, ``p_k+1`` with the recorded velocities
  ``p_dot = R v`` (world);
- orientation: ``R(t) = R_k exp(phi(s))`` with ``phi`` the cubic Hermite curve in the
  tangent space at ``R_k``: ``phi(0) = 0``, ``phi(1) = log(R_k^T R_k+1)``,
  ``phi'(0) = h w_k``, ``phi'(1) = h J_r(phi(1))^-1 w_k+1``. Because
  ``d/dt (R_k exp(phi)) = R_k exp(phi) hat(J_r(phi) phi_dot)`` (``J_r`` the right Jacobian
  of SO(3)), the body angular velocity is ``w = J_r(phi) phi_dot``: it equals the recorded
  one at both ends of the interval and is continuous across samples.

Before the first sample the tool rests at its first pose; after the last it is held still at
its last pose (zero twist): the run's record ends at the catch time, and the hand is taken
as stopped from then on.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tosscatch._validate import Array
from tosscatch.errors import ValidationError
from tosscatch.lie import (
    exp_so3,
    inverse_se3,
    log_se3,
    log_so3,
    right_jacobian_inv_so3,
    right_jacobian_so3,
)

__all__ = ["ToolMotion", "body_twists_from_poses"]


@dataclass(frozen=True)
class ToolMotion:
    """A C1 interpolant of sampled poses and body twists (module docstring).

    Attributes:
        t: sample times (N,) [s], strictly increasing.
        T_world_tool: poses (N, 4, 4).
        V_body: body twists ``[v; w]`` (N, 6) [m/s, rad/s].
    """

    t: Array
    T_world_tool: Array
    V_body: Array
    _phi1: Array = field(init=False, repr=False)  # log(R_k^T R_k+1) per interval [rad]
    _w_end: Array = field(init=False, repr=False)  # J_r(phi1)^-1 w_k+1 [rad/s]
    _pdot: Array = field(init=False, repr=False)  # world velocities of the samples [m/s]

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        n = t.size
        if n < 1 or np.any(np.diff(t) <= 0.0) or not np.all(np.isfinite(t)):
            raise ValidationError("t", "must be a finite, strictly increasing series")
        if np.shape(self.T_world_tool) != (n, 4, 4) or np.shape(self.V_body) != (n, 6):
            raise ValidationError(
                "T_world_tool", f"needs shapes ({n}, 4, 4) and V_body ({n}, 6) beside t"
            )
        T = np.asarray(self.T_world_tool, dtype=float)
        V = np.asarray(self.V_body, dtype=float)
        R = T[:, :3, :3]
        phi1 = np.array([log_so3(R[k].T @ R[k + 1]) for k in range(n - 1)]).reshape(-1, 3)
        w_end = np.array(
            [right_jacobian_inv_so3(phi1[k]) @ V[k + 1, 3:] for k in range(n - 1)]
        ).reshape(-1, 3)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "T_world_tool", T)
        object.__setattr__(self, "V_body", V)
        object.__setattr__(self, "_phi1", phi1)
        object.__setattr__(self, "_w_end", w_end)
        object.__setattr__(self, "_pdot", np.einsum("nij,nj->ni", R, V[:, :3]))

    def at(self, time: float) -> tuple[Array, Array]:
        """Pose (4, 4) and body twist ``[v; w]`` (6,) [m/s, rad/s] at ``time`` [s]."""
        t = self.t
        if time <= t[0] or t.size == 1:
            k = 0 if time <= t[0] else t.size - 1
            return self.T_world_tool[k].copy(), np.zeros(6)
        if time >= t[-1]:
            return self.T_world_tool[-1].copy(), np.zeros(6)
        k = int(np.searchsorted(t, time, side="right")) - 1
        h = float(t[k + 1] - t[k])
        s = (time - float(t[k])) / h
        s2, s3 = s * s, s * s * s
        h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
        d00, d10, d01, d11 = 6 * s2 - 6 * s, 3 * s2 - 4 * s + 1, -6 * s2 + 6 * s, 3 * s2 - 2 * s
        p0, p1 = self.T_world_tool[k, :3, 3], self.T_world_tool[k + 1, :3, 3]
        v0, v1 = self._pdot[k], self._pdot[k + 1]
        p = h00 * p0 + h10 * h * v0 + h01 * p1 + h11 * h * v1
        p_dot = (d00 * p0 + d10 * h * v0 + d01 * p1 + d11 * h * v1) / h
        m0 = h * self.V_body[k, 3:]
        m1 = h * self._w_end[k]
        phi1 = self._phi1[k]
        phi = h10 * m0 + h01 * phi1 + h11 * m1
        phi_dot = (d10 * m0 + d01 * phi1 + d11 * m1) / h
        R = self.T_world_tool[k, :3, :3] @ exp_so3(phi)
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = p
        V = np.empty(6)
        V[:3] = R.T @ p_dot
        V[3:] = right_jacobian_so3(phi) @ phi_dot
        return T, V


def body_twists_from_poses(t: Array, T_world_tool: Array) -> Array:
    """Body twists ``[v; w]`` (N, 6) of sampled poses by central differences on SE(3).

    ``V_k = log(T_(k-1)^-1 T_(k+1)) / (t_(k+1) - t_(k-1))`` (one-sided at the ends): exact for
    a constant body twist, second order otherwise (the samples are the run's control ticks).
    """
    t = np.asarray(t, dtype=float)
    T = np.asarray(T_world_tool, dtype=float)
    n = t.size
    if n < 2:
        return np.zeros((n, 6))
    lo = np.concatenate(([0], np.arange(n - 2), [n - 2]))
    hi = np.concatenate(([1], np.arange(2, n), [n - 1]))
    V = np.empty((n, 6))
    for k in range(n):
        V[k] = log_se3(inverse_se3(T[lo[k]]) @ T[hi[k]]) / (t[hi[k]] - t[lo[k]])
    return V
