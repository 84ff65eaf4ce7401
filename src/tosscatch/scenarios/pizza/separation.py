"""The hand's separation from a dough it has just released (before the first catch plan).

A planned toss brakes the hand at ``-(1 + brake_margin) g`` along the dough's normal right
after the release (:mod:`tosscatch.planning.toss.release`); relative to the ballistic dough
the hand then falls away at ``brake_margin g``. The flight phase keeps that brake, as a
reference for the catching controller, until the hand is the approach margin below the
dough,

    s = sqrt(2 margin / (brake_margin g))                 [s]   (0.071 s for 5 mm at 0.2),

and the first catch plan starts from the brake's state at ``t_r + s``, so that its approach
check (:mod:`tosscatch.planning.catch.approach`) can hold the margin from its first sample
on. The brake's pose is ``p0 + v0 tau + a tau^2 / 2`` with the orientation spinning on at the
release's body angular velocity (the dough's: the hand let go of it spinning).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tosscatch._validate import Array
from tosscatch.control.catch import CatchReference
from tosscatch.lie import fast
from tosscatch.planning import ToolState

__all__ = ["SeparationBrake", "separation_time"]


def separation_time(margin: float, gravity: float, brake_margin: float) -> float:
    """``sqrt(2 margin / (brake_margin g))`` [s] (module docstring)."""
    return math.sqrt(2.0 * margin / (brake_margin * gravity))


@dataclass(frozen=True)
class SeparationBrake:
    """The hand's constant-acceleration brake from the release (module docstring).

    Attributes:
        start: the tool at the release (world position, velocity, acceleration; body spin).
        t_release: the release time [s]. duration: ``s`` [s].
    """

    start: ToolState
    t_release: float
    duration: float

    @staticmethod
    def of(
        tool: ToolState, normal: Array, t_release: float, gravity: float, brake_margin: float,
        margin: float,
    ) -> SeparationBrake:  # fmt: skip
        """The brake along the dough's release ``normal`` (3,) from ``tool``."""
        a = -(1.0 + brake_margin) * gravity * np.asarray(normal, dtype=float)
        start = ToolState(tool.p, tool.v, a, tool.R, tool.omega, np.zeros(3))
        return SeparationBrake(start, t_release, separation_time(margin, gravity, brake_margin))

    def _pose(self, tau: float) -> tuple[Array, Array, Array]:
        s = self.start
        p = s.p + s.v * tau + 0.5 * s.a * tau * tau
        R = s.R @ np.asarray(pin.exp3(s.omega * tau))
        return p, s.v + s.a * tau, R

    def reference(self, t: float) -> CatchReference:
        """The controller's reference at scenario time ``t`` [s] (pose, body twist, its rate)."""
        p, v, R = self._pose(t - self.t_release)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        w = self.start.omega
        v_body = R.T @ v
        dv_body = R.T @ self.start.a - fast.cross(w, v_body)  # d(R^T v)/dt
        return CatchReference(T, np.concatenate((v_body, w)), np.concatenate((dv_body, [0, 0, 0])))

    def end_state(self) -> ToolState:
        """The tool at the brake's end, the first catch plan's initial state."""
        p, v, R = self._pose(self.duration)
        s = self.start
        return ToolState(p, v, s.a, R, s.omega, np.zeros(3))
