"""The dough's planned twist: a yaw spin-up, then a launch to the release twist, then a brake.

Phases on the toss clock (``t = 0`` at rest in the grasp):

- **spin-up** ``[0, T_s]``: the dough spins up about its normal, ``w_z = w_f S(t / T_s)``,
  at rest otherwise (the fingers hold the weight while they apply the yaw torque);
- **launch** ``[T_s, T_r]``, ``T_r = T_s + T_l``: the remaining body angular velocity
  ``w_xy = w_xy,f S(tau)`` and the world linear velocity ``v = v_f S(tau)``,
  ``tau = (t - T_s) / T_l``, with ``v_f = R(T_r) v_f,body`` so that the body twist at ``T_r``
  is the release twist exactly.

``S(x) = 10 x^3 - 15 x^4 + 6 x^5`` (the quintic smooth step: zero rate and acceleration at
both ends, peak rate ``15/8``), so the twist, its rate and hence the torques are continuous
inside the toss. The yaw comes first because its torque must pass through friction at the
fingertips: while the hand holds the dough at rest each finger's normal force is only its
share of ``m g`` and the launch has no yaw torque to add (pizza makers spin the dough, then
throw it).

The body rotation ``R(t)`` that the launch needs for ``v_f`` is integrated from the body
angular velocity with the fourth-order Magnus step (two Gauss points), which is exact for the
spin-up (commuting rotations) and converges as ``h^4`` in the launch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tosscatch._validate import Array
from tosscatch.planning.toss._kernels import magnus_rotation
from tosscatch.planning.toss.joint_motion import TwistSamples

__all__ = ["TwistProfile", "smooth_step", "smooth_steps"]


def smooth_step(x: float) -> tuple[float, float, float]:
    """``S, S', S''`` of the quintic smooth step at ``x`` (clamped to ``[0, 1]``)."""
    if x <= 0.0:
        return 0.0, 0.0, 0.0
    if x >= 1.0:
        return 1.0, 0.0, 0.0
    x2 = x * x
    return (
        x2 * x * (10.0 - 15.0 * x + 6.0 * x2),
        30.0 * x2 * (1.0 - 2.0 * x + x2),
        60.0 * x * (1.0 - 3.0 * x + 2.0 * x2),
    )


def smooth_steps(x: Array) -> tuple[Array, Array, Array]:
    """:func:`smooth_step` at every element of ``x`` (the same arithmetic)."""
    x = np.asarray(x, dtype=float)
    inside = (x > 0.0) & (x < 1.0)
    u = np.where(inside, x, 0.0)
    u2 = u * u
    s = np.where(x >= 1.0, 1.0, u2 * u * (10.0 - 15.0 * u + 6.0 * u2))
    ds = np.where(inside, 30.0 * u2 * (1.0 - 2.0 * u + u2), 0.0)
    dds = np.where(inside, 60.0 * u * (1.0 - 3.0 * u + 2.0 * u2), 0.0)
    return s, ds, dds


@dataclass(frozen=True)
class TwistProfile:
    """The planned body angular velocity and world linear velocity of the dough.

    Attributes:
        V_release: body release twist ``[v; w]`` (6,) [m/s, rad/s].
        R0: the dough's orientation at rest (3, 3), body to world.
        spin_duration: ``T_s`` [s] > 0. launch_duration: ``T_l`` [s] > 0.
        v_final_world: ``R(T_r) v_f,body`` (3,) [m/s] (see :meth:`build`).
    """

    V_release: Array
    R0: Array
    spin_duration: float
    launch_duration: float
    v_final_world: Array

    @property
    def release_time(self) -> float:
        """``T_r = T_s + T_l`` [s]."""
        return self.spin_duration + self.launch_duration

    @classmethod
    def build(
        cls, V_release: Array, R0: Array, spin_duration: float, launch_duration: float
    ) -> TwistProfile:
        """The profile, with ``R(T_r)`` from the Magnus integration of the angular part."""
        draft = cls(V_release, R0, spin_duration, launch_duration, np.zeros(3))
        R_release = draft.rotation_at_release()
        return cls(V_release, R0, spin_duration, launch_duration, R_release @ V_release[:3])

    def angular(self, t: float) -> tuple[Array, Array]:
        """Body angular velocity and its rate (3,), (3,) [rad/s, rad/s^2] at ``t``."""
        w_f = self.V_release[3:]
        s, ds, _ = smooth_step(t / self.spin_duration)
        a, da, _ = smooth_step((t - self.spin_duration) / self.launch_duration)
        w = np.array([w_f[0] * a, w_f[1] * a, w_f[2] * s])
        w_dot = np.array(
            [
                w_f[0] * da / self.launch_duration,
                w_f[1] * da / self.launch_duration,
                w_f[2] * ds / self.spin_duration,
            ]
        )
        return w, w_dot

    def linear_world(self, t: float) -> tuple[Array, Array, Array]:
        """World linear velocity, acceleration and jerk (3,) each at ``t`` [m/s, /s^2, /s^3]."""
        T_l = self.launch_duration
        a, da, dda = smooth_step((t - self.spin_duration) / T_l)
        v = self.v_final_world
        return v * a, v * (da / T_l), v * (dda / T_l**2)

    def samples(self, t: Array) -> TwistSamples:
        """:meth:`angular` and :meth:`linear_world` at every time of ``t`` (N,) [s] (a
        :class:`~.joint_motion.SampledTwist`; the angular part is the body's)."""
        t = np.asarray(t, dtype=float)
        T_s, T_l, w_f = self.spin_duration, self.launch_duration, self.V_release[3:]
        s, ds, _ = smooth_steps(t / T_s)
        a, da, _ = smooth_steps((t - T_s) / T_l)
        w = np.stack((w_f[0] * a, w_f[1] * a, w_f[2] * s), axis=1)
        w_dot = np.stack((w_f[0] * da / T_l, w_f[1] * da / T_l, w_f[2] * ds / T_s), axis=1)
        v = self.v_final_world
        return TwistSamples(
            v_world=a[:, None] * v, a_world=(da / T_l)[:, None] * v, w=w, w_dot=w_dot,
            angular_world=False,
        )  # fmt: skip

    def rotation_at_release(self, steps: int = 400) -> Array:
        """``R(T_r)`` (3, 3): spin-up in closed form, launch by fourth-order Magnus steps
        (two Gauss points per step; :func:`~._kernels.magnus_rotation`)."""
        # spin-up: w = [0, 0, w_z(t)], commuting, so R = R0 Rz(int w_z) with int S = 1/2
        yaw = 0.5 * float(self.V_release[5]) * self.spin_duration
        R = self.R0 @ np.asarray(pin.exp3(np.array([0.0, 0.0, yaw])))
        w_f = np.ascontiguousarray(self.V_release[3:], dtype=float)
        T_s, T_l = float(self.spin_duration), float(self.launch_duration)  # one signature
        return np.asarray(magnus_rotation(R, w_f, T_s, T_l, int(steps)))
