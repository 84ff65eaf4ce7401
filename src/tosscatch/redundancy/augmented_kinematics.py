"""Augmented kinematics of a planar 2R arm with a virtual prismatic joint (Schill Sec. II-A).

The two actuated revolute joints ``q1, q2`` [rad] move links of lengths ``l1, l2`` in the
vertical ``x1``-``x2`` plane (``q1`` from the horizontal ``x1`` axis, ``q2`` relative to link 1,
counter-clockwise positive). A flat end-effector (paddle) is rigidly attached at the end of
link 2; the contact point on it is modelled by a massless virtual prismatic joint ``q3`` [m]
measured from the paddle base along the paddle. The paddle direction makes the fixed angle
``psi`` with link 2 (``psi = 0``: the paddle continues link 2, which is how Schill S1 "adds the
length of the virtual joint to l2"; this direction is an interpretation, the paper does not
state it). With ``e(theta) = [cos theta, sin theta]``:

    f(q) = l1 e(q1) + l2 e(q1 + q2) + q3 e(q1 + q2 + psi)

and the Jacobian ``J = df/dq`` (2 x 3) has the columns

    J[:, 0] = l1 e'(q1) + l2 e'(q12) + q3 e'(q12 + psi),
    J[:, 1] = l2 e'(q12) + q3 e'(q12 + psi),
    J[:, 2] = e(q12 + psi),            with e'(theta) = [-sin theta, cos theta].

Every function is vectorised over leading axes of ``q``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RedundancyError

__all__ = ["AugmentedPlanarArm"]


@dataclass(frozen=True)
class AugmentedPlanarArm:
    """Kinematics of the planar 2R arm plus one virtual prismatic joint along the paddle.

    Attributes:
        l1: length of link 1 [m] (> 0).
        l2: length of link 2 up to the paddle base [m] (> 0).
        virtual_joint_angle: angle ``psi`` between link 2 and the paddle [rad].
        elbow: ``-1`` for the overarm branch (``q2 <= 0``: elbow on the counter-clockwise side
            of the base-to-contact line, above it for a contact point up and to the right of
            the base), ``+1`` for the other branch.
    """

    l1: float
    l2: float
    virtual_joint_angle: float = 0.0
    elbow: int = -1

    def __post_init__(self) -> None:
        object.__setattr__(self, "l1", v.positive(self.l1, "l1", RedundancyError))
        object.__setattr__(self, "l2", v.positive(self.l2, "l2", RedundancyError))
        psi = v.in_range(
            self.virtual_joint_angle, -math.pi, math.pi, "virtual_joint_angle", RedundancyError
        )
        object.__setattr__(self, "virtual_joint_angle", psi)
        if self.elbow not in (-1, 1):
            raise RedundancyError("elbow", f"must be -1 (overarm) or +1, got {self.elbow!r}")

    def position(self, q: Array) -> Array:
        """Contact point ``f(q)`` [m], shape ``q.shape[:-1] + (2,)``; ``q = [q1, q2, q3]``."""
        q = np.asarray(q, dtype=float)
        a1 = q[..., 0]
        a12 = a1 + q[..., 1]
        a3 = a12 + self.virtual_joint_angle
        q3 = q[..., 2]
        x1 = self.l1 * np.cos(a1) + self.l2 * np.cos(a12) + q3 * np.cos(a3)
        x2 = self.l1 * np.sin(a1) + self.l2 * np.sin(a12) + q3 * np.sin(a3)
        return np.stack([x1, x2], axis=-1)

    def jacobian(self, q: Array) -> Array:
        """Jacobian ``J = df/dq`` [m/rad, m/rad, 1], shape ``q.shape[:-1] + (2, 3)``."""
        q = np.asarray(q, dtype=float)
        a1 = q[..., 0]
        a12 = a1 + q[..., 1]
        a3 = a12 + self.virtual_joint_angle
        q3 = q[..., 2]
        s1, c1 = np.sin(a1), np.cos(a1)
        s12, c12 = np.sin(a12), np.cos(a12)
        s3, c3 = np.sin(a3), np.cos(a3)
        J = np.empty((*q.shape[:-1], 2, 3))
        J[..., 0, 1] = -self.l2 * s12 - q3 * s3
        J[..., 1, 1] = self.l2 * c12 + q3 * c3
        J[..., 0, 0] = -self.l1 * s1 + J[..., 0, 1]
        J[..., 1, 0] = self.l1 * c1 + J[..., 1, 1]
        J[..., 0, 2] = c3
        J[..., 1, 2] = s3
        return J

    def points(self, q: Array, q3_max: float) -> Array:
        """Drawing points [m]: base, elbow, paddle base, paddle end (length ``q3_max``), contact.

        Returns:
            Shape ``q.shape[:-1] + (5, 2)``.
        """
        q = np.asarray(q, dtype=float)
        a1 = q[..., 0]
        a12 = a1 + q[..., 1]
        a3 = a12 + self.virtual_joint_angle
        base = np.zeros((*q.shape[:-1], 2))
        elbow = self.l1 * np.stack([np.cos(a1), np.sin(a1)], axis=-1)
        paddle_base = elbow + self.l2 * np.stack([np.cos(a12), np.sin(a12)], axis=-1)
        e3 = np.stack([np.cos(a3), np.sin(a3)], axis=-1)
        paddle_end = paddle_base + q3_max * e3
        contact = paddle_base + q[..., 2:3] * e3
        return np.stack([base, elbow, paddle_base, paddle_end, contact], axis=-2)

    def reach(self, q3: float) -> tuple[float, float]:
        """Smallest and largest distance [m] of the contact point from the base at fixed ``q3``."""
        L = self._distal_length(q3)
        return float(abs(self.l1 - L)), float(self.l1 + L)

    def _distal_length(self, q3: Array | float) -> Array:
        psi = self.virtual_joint_angle
        bx = self.l2 + np.asarray(q3, dtype=float) * math.cos(psi)
        by = np.asarray(q3, dtype=float) * math.sin(psi)
        return np.asarray(np.hypot(bx, by))

    def inverse(self, x: Array, q3: Array | float) -> Array:
        """Closed-form inverse kinematics of the actuated joints at a fixed ``q3``.

        The elbow-to-contact vector in the link-2 frame is ``b = [l2 + q3 cos psi, q3 sin psi]``
        with length ``L`` and angle ``delta``; the standard 2R solution with links ``l1, L``
        and the branch ``elbow`` gives ``q1`` and ``q2 + delta``.

        Args:
            x: contact points [m], shape (..., 2).
            q3: virtual joint value(s) [m], broadcastable to ``x.shape[:-1]``.

        Returns:
            ``q = [q1, q2, q3]``, shape (..., 3). Entries are NaN where ``x`` is out of reach
            (use :meth:`reach` to check before when an exception is wanted).
        """
        x = np.asarray(x, dtype=float)
        q3 = np.broadcast_to(np.asarray(q3, dtype=float), x.shape[:-1])
        psi = self.virtual_joint_angle
        bx = self.l2 + q3 * math.cos(psi)
        by = q3 * math.sin(psi)
        L = np.hypot(bx, by)
        delta = np.arctan2(by, bx)
        r2 = np.sum(x**2, axis=-1)
        cos_b = (r2 - self.l1**2 - L**2) / (2.0 * self.l1 * L)
        with np.errstate(invalid="ignore"):
            beta = self.elbow * np.arccos(np.where(np.abs(cos_b) <= 1.0, cos_b, np.nan))
        q1 = np.arctan2(x[..., 1], x[..., 0]) - np.arctan2(
            L * np.sin(beta), self.l1 + L * np.cos(beta)
        )
        return np.stack([q1, beta - delta, q3], axis=-1)
