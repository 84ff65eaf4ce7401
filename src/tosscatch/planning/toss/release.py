"""Release and separation: the hand brakes away from the dough, and how far it stays below it.

At the release time ``T_r`` the fingers stop pushing and start to open. For the dough to leave
the hand, the hand must fall behind the free-flying dough: along the dough's normal ``n`` its
acceleration must be below ``-g`` (the dough's own). The brake does this with a margin:
from the release the hand's (dough-frame) world linear velocity and body angular velocity
fall linearly to zero,

    v(t) = v_r (1 - s / T_b),  w_world(t) = w_dough,world(t) (1 - s / T_b),
    s = t - T_r in [0, T_b],   T_b = (v_r . n) / ((1 + margin) g),

so the hand's acceleration along ``n`` is ``-(1 + margin) g`` throughout the brake and the
gap along the normal opens as ``margin g s^2 / 2``. The hand's rotation follows the free
dough's (torque-free, :func:`~tosscatch.bodies.flight.predict`), scaled down to rest: a
spinning dough with a tilt rate wobbles (its axis cones about the angular momentum at about
``I_zz w_z / I_xx``, twice the spin for a disc), and a hand that kept its own axis would see
the rim dip towards a fingertip faster than the margin opens the gap.

The default margin is 0.5 (assumed: a 50 % excess over gravity leaves 4.9 m/s^2 for errors in
the executed hand acceleration, and the brake stays within the torque limits that carried the
launch; the planned toss's torques are checked on the brake's samples). It also sets how soon
the hand is clear of the dough for the catch (:mod:`tosscatch.scenarios.pizza.separation`):
with 0.2 the default run's separation took 75 ms of its 0.2 s flight, and a catch window that
leaves room for the landing (``catch.landing_hold_sigma``) then needed 1.12 times the wrist
roll's speed limit to match the dough in what was left; with 0.5 it takes 48 ms and seeds 0-9
are caught. The torques jump at the release (the
load vanishes and the acceleration changes sign): a step of torque, within the limits.

The fingers open over :data:`FINGER_OPENING_TIME` (assumed: 0.02 s, a few millimetres of
finger travel for a high-speed hand; Namiki et al., *Development of a high-speed
multifingered hand system*, ICRA 2003, close 180 degrees in 0.1 s). The brake lasts at least
that long (it is stretched if needed), and the fingertips are kept at their contact points
while they open: a conservative choice, since opening moves them out of the dough's path.

Clearance (:func:`~tosscatch.grasp.hand_clearance`): the palm centre (the tool origin) and
the fingertips, against the dough flying ballistically from its release state
(:func:`~tosscatch.bodies.flight.predict_many`), at every brake sample after the release.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tosscatch._validate import Array
from tosscatch.bodies.dough import Dough, DoughState
from tosscatch.bodies.flight import predict_many
from tosscatch.grasp import Grasp, hand_clearance
from tosscatch.planning.toss.joint_motion import TwistSamples

__all__ = [
    "BRAKE_MARGIN",
    "FINGER_OPENING_TIME",
    "BrakeProfile",
    "Release",
    "release_clearance",
]

BRAKE_MARGIN = 0.5
"""Default excess of the hand's braking acceleration over gravity, fraction of g [-]."""
FINGER_OPENING_TIME = 0.02
"""Default time the fingers take to open [s] (module docstring)."""


@dataclass(frozen=True)
class Release:
    """How the dough leaves the hand.

    Attributes:
        hand_normal_acceleration: the hand's largest (least negative) acceleration along the
            dough's release normal during the brake [m/s^2], recomputed from the joint
            samples (``J qddot + Jdot qdot``); below ``-(1 + margin) g`` means clean.
        finger_opening_time: [s].
        min_clearance_after_release: smallest clearance of the palm and fingertips below the
            dough's lower face over the brake samples after the release [m] (> 0: clear).
        clearance_at_fingers_open: the clearance when the fingers have opened [m].
        brake_duration: ``T_b`` [s]. margin: the brake's margin over gravity [-].
    """

    hand_normal_acceleration: float
    finger_opening_time: float
    min_clearance_after_release: float
    clearance_at_fingers_open: float
    brake_duration: float
    margin: float

    def to_dict(self) -> dict[str, float]:
        """JSON-ready."""
        return {
            "hand_normal_acceleration": self.hand_normal_acceleration,
            "finger_opening_time": self.finger_opening_time,
            "min_clearance_after_release": self.min_clearance_after_release,
            "clearance_at_fingers_open": self.clearance_at_fingers_open,
            "brake_duration": self.brake_duration,
            "margin": self.margin,
        }


@dataclass(frozen=True, eq=False)
class BrakeProfile:
    """The hand's (dough-frame) twist after the release (module docstring).

    Attributes:
        release: the dough's free-flight state at the release.
        dough: the dough (its inertia for the torque-free rotation).
        gravity: [m/s^2]. duration: ``T_b`` [s].
    """

    release: DoughState
    dough: Dough
    gravity: float
    duration: float

    @classmethod
    def build(
        cls, release: DoughState, dough: Dough, gravity: float, margin: float, min_duration: float
    ) -> BrakeProfile:
        """The brake from the release (``T_b`` at least ``min_duration``)."""
        v_n = float(release.v @ release.R[:, 2])
        T_b = max(v_n / ((1.0 + margin) * gravity), min_duration)
        return cls(release, dough, gravity, T_b)

    def __call__(self, t: float, R_so: Array) -> tuple[Array, Array]:
        """Body twist and its rate at ``t`` (a :data:`~.joint_motion.TwistFunction`:
        :meth:`samples` at one time)."""
        V, Vdot = self.samples(np.array([t])).body(np.asarray(R_so)[None])
        return V[0], Vdot[0]

    def samples(self, t: Array) -> TwistSamples:
        """The brake's twist at every time of ``t`` (N,) [s] (a
        :class:`~.joint_motion.SampledTwist`; the angular part is the world's): the hand's
        rotation follows the free dough's, scaled down to rest over ``T_b``."""
        t = np.asarray(t, dtype=float)
        rel = self.release
        s = (t - rel.t) / self.duration
        left = (1.0 - np.maximum(s, 0.0))[:, None]
        free = predict_many(self.dough, rel, np.maximum(t - rel.t, 0.0), self.gravity)
        I = self.dough.inertia(0.0)
        w_d = free.omega
        w_d_dot = np.linalg.solve(I, -np.cross(w_d, w_d @ I.T).T).T  # Euler, torque-free
        w_world = np.einsum("nij,nj->ni", free.R, w_d)
        w_world_dot = np.einsum("nij,nj->ni", free.R, w_d_dot)
        moving = (s < 1.0)[:, None]  # at rest from the brake's end
        v = np.where(moving, rel.v * left, 0.0)
        a = np.where(moving, -rel.v / self.duration, 0.0)
        w = np.where(moving, w_world * left, 0.0)
        w_dot = np.where(moving, w_world_dot * left - w_world / self.duration, 0.0)
        return TwistSamples(v_world=v, a_world=a, w=w, w_dot=w_dot, angular_world=True)


def release_clearance(
    grasp: Grasp,
    dough: Dough,
    release: DoughState,
    t: Array,
    g_st: Array,
    gravity: float,
) -> Array:
    """Clearance per sample (N,) [m] of the palm and fingertips at tool poses ``g_st``
    (N, 4, 4) at times ``t`` (N,) after ``release`` (module docstring)."""
    flight = predict_many(dough, release, np.asarray(t) - release.t, gravity)
    T_dough = np.tile(np.eye(4), (len(t), 1, 1))
    T_dough[:, :3, :3] = flight.R
    T_dough[:, :3, 3] = flight.p
    tips_tool = np.einsum("ab,kb->ka", grasp.g_to, grasp.g_oc[:, :, 3])  # (k, 4)
    hand_tool = np.vstack((tips_tool, [0.0, 0.0, 0.0, 1.0]))  # fingertips, palm centre
    points = np.einsum("nab,pb->npa", g_st, hand_tool)[..., :3]
    r = np.full(len(t), float(dough.radius))  # type: ignore[arg-type]
    h = np.full(len(t), float(dough.thickness))  # type: ignore[arg-type]
    return hand_clearance(T_dough, r, h, points).per_sample
